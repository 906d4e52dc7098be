"""A run's trace: one row per grid row (row 0 the initial state, row k the state at the end of
step k with every force and power over step k), cut at the last row driven. Energies are
therefore sum(power) * dt over rows 1 on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcli.engine.records import TRACE_COLUMNS
from evcli.inputs.cycles import CycleGrid

__all__ = ["TRACE_COLUMNS", "Trace"]


@dataclass(frozen=True)
class Trace:
    """The rows of N vehicles, shape (N, steps + 1, len(TRACE_COLUMNS)), and how many of them
    each vehicle drove (all of them unless its battery reached its SOC floor)."""

    method: str
    grid: CycleGrid
    rows: np.ndarray
    driven_rows: np.ndarray  # (N,) ints

    @property
    def count(self) -> int:
        return int(self.rows.shape[0])

    def vehicle(self, index: int) -> dict[str, np.ndarray]:
        """All TRACE_COLUMNS of one vehicle, each of shape (driven rows,), in trace order."""
        driven = self.rows[index, : int(self.driven_rows[index])]
        return {name: np.ascontiguousarray(driven[:, i]) for i, name in enumerate(TRACE_COLUMNS)}
