"""How well a driven speed trace follows its schedule: the EPA speed band (40 CFR 86.115).

At each time the driven speed must lie within [lowest schedule speed within t +/- 1 s - 2 mph,
highest schedule speed within t +/- 1 s + 2 mph]. See docs/drive-quality.md.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from evcli import units

EPA_TOLERANCE_MPS = units.mph_to_mps(2.0)
EPA_WINDOW_S = 1.0


def epa_band_mps(schedule_speed_mps: np.ndarray, time_step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) EPA speed band on a uniform grid of the schedule  [m/s], shape like the input."""
    half = max(round(EPA_WINDOW_S / time_step_s), 0)
    padded = np.pad(schedule_speed_mps, half, mode="edge")
    windows = sliding_window_view(padded, 2 * half + 1)
    lower = np.maximum(windows.min(axis=1) - EPA_TOLERANCE_MPS, 0.0)
    upper = windows.max(axis=1) + EPA_TOLERANCE_MPS
    return lower, upper


def longest_run(mask: np.ndarray) -> np.ndarray:
    """Length of the longest run of True down axis 0 of a (T, N) bool array  [samples], shape (N,)."""
    mask = np.asarray(mask, dtype=bool)
    best = np.zeros(mask.shape[1:], dtype=int)
    run = np.zeros(mask.shape[1:], dtype=int)
    if mask.shape[0] == 0 or not mask.any():
        return best
    # run length at each row: cumulative count minus the count at the last False
    counts = np.cumsum(mask, axis=0)
    last_false = np.maximum.accumulate(np.where(mask, 0, counts), axis=0)
    run = counts - last_false
    return run.max(axis=0)


def epa_band_outside(speed_mps: np.ndarray, schedule_speed_mps: np.ndarray, time_step_s: float) -> np.ndarray:
    """Where a driven trace (T, N) lies outside the EPA band of its schedule (T,): bool (T, N)."""
    lower, upper = epa_band_mps(schedule_speed_mps, time_step_s)
    return (speed_mps < lower[:, None]) | (speed_mps > upper[:, None])
