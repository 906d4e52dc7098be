"""evsim from Python: load a vehicle and a cycle, simulate, read the results as numbers or as
pandas DataFrames (pandas is imported only when a DataFrame is asked for).

    >>> import evcli
    >>> spec = evcli.load_spec("focus")
    >>> result = evcli.simulate(spec.with_values({"body.mass_kg": 1800}), evcli.load_cycle("udds"))
    >>> round(result.summary("backward")["distance_km"], 2)
    11.99

Every problem with an input is an ``evcli.EvsimError`` with a one-line message, as on the command
line.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evcli.engine.simulation import DEFAULT_EXECUTOR, METHODS
from evcli.errors import ConfigError, CycleError
from evcli.inputs.cycles import DriveCycle, resolve_cycle
from evcli.inputs.resources import config_path
from evcli.inputs.spec import VehicleSpec
from evcli.inputs.spec import load_spec as _load_spec_file
from evcli.studies.run import RunOutcome, run_vehicles

__all__ = ["Result", "config_path", "load_cycle", "load_spec", "read_sweep", "simulate", "sweep"]


def load_spec(name_or_path: str | Path) -> VehicleSpec:
    """A vehicle spec from a YAML path or a bundled config's name, validated."""
    return _load_spec_file(config_path(name_or_path))


def load_cycle(
    name_or_path: str | Path | None = None,
    *,
    time_s=None,
    speed_mps=None,
    grade_frac=None,
    name: str = "custom",
) -> DriveCycle:
    """A drive cycle: a bundled one by name (``udds``, ``wltp``, ...), a CSV by path, or arrays
    of time [s], speed [m/s] and, optionally, grade [rise/run]."""
    if name_or_path is not None:
        return resolve_cycle(str(name_or_path))
    if time_s is None or speed_mps is None:
        raise CycleError("load_cycle: give a cycle name or path, or time_s and speed_mps")
    time = np.asarray(time_s, dtype=float)
    speed = np.asarray(speed_mps, dtype=float)
    grade = np.zeros_like(time) if grade_frac is None else np.asarray(grade_frac, dtype=float)
    if not (time.ndim == speed.ndim == grade.ndim == 1 and len(time) == len(speed) == len(grade) >= 2):
        raise CycleError("load_cycle: time_s, speed_mps and grade_frac must be 1-D and of one length (>= 2)")
    if not (np.all(np.isfinite(time)) and np.all(np.isfinite(speed)) and np.all(np.isfinite(grade))):
        raise CycleError("load_cycle: every time, speed and grade must be a finite number")
    if np.any(np.diff(time) <= 0) or np.any(speed < 0):
        raise CycleError("load_cycle: time_s must increase and speed_mps must be >= 0")
    return DriveCycle(name, time, speed, grade)


@dataclass
class Result:
    """One vehicle over one cycle: the figures of each method, its traces, and whether it is a
    valid cycle result (``problems`` says why not)."""

    outcome: RunOutcome

    @property
    def methods(self) -> list[str]:
        return list(self.outcome.results)

    @property
    def valid(self) -> bool:
        return self.outcome.valid

    @property
    def problems(self) -> list[str]:
        return list(self.outcome.problems)

    def summary(self, method: str) -> dict[str, float]:
        """Every summary figure of ``method``, the unit in each name."""
        return self.outcome.summary(method)

    def trace(self, method: str) -> dict[str, np.ndarray]:
        """The trace columns of ``method``, one value per grid row, the unit in each name."""
        return self.outcome.trace(method)

    def to_pandas(self):
        """The summary as a DataFrame: one row per method, one column per figure."""
        import pandas as pd

        return pd.DataFrame({m: self.summary(m) for m in self.methods}).T.rename_axis("method")

    def trace_to_pandas(self, method: str):
        """The trace of ``method`` as a DataFrame, indexed by time [s]."""
        import pandas as pd

        return pd.DataFrame(self.trace(method)).set_index("time_s")


def simulate(
    specs: VehicleSpec | Sequence[VehicleSpec],
    cycle: DriveCycle | str,
    method: str = "both",
    executor: str = DEFAULT_EXECUTOR,
) -> Result | list[Result]:
    """Simulate one vehicle (a Result) or several together (a list, in order) over ``cycle``
    with ``method`` ('backward', 'forward' or 'both')."""
    methods = METHODS if method == "both" else (method,)
    if any(m not in METHODS for m in methods):
        raise ConfigError(f"method: expected backward, forward or both (got {method!r})")
    drive_cycle = cycle if isinstance(cycle, DriveCycle) else load_cycle(cycle)
    many = not isinstance(specs, VehicleSpec)
    spec_list = list(specs) if many else [specs]
    labels = [spec.name for spec in spec_list]
    results = [Result(o) for o in run_vehicles(spec_list, labels, drive_cycle, methods, executor)]
    return results if many else results[0]


def sweep(
    spec: VehicleSpec | str | Path,
    cycle: DriveCycle | str,
    vary: Sequence[str],
    out: str | Path,
    *,
    method: str = "both",
    samples: int | None = None,
    seed: int = 0,
    executor: str = "local",
    scheduler: str | None = None,
    workers: int | None = None,
    chunk: int | None = None,
    table_format: str = "auto",
    force: bool = False,
) -> Path:
    """Run a sweep into the folder ``out`` as ``evsim sweep`` does (its table, sweep.md and
    sweep.json; no figures, no traces) and return the folder; :func:`read_sweep` reads its table.
    ``vary`` are ``PATH=start:stop:count`` or ``PATH=a,b,c``; ``executor`` is "local" (this
    machine), "dask" (a Dask cluster: ``scheduler`` its address, or a LocalCluster of
    ``workers`` processes) or "numpy"; ``chunk`` variants a part; ``table_format`` "auto",
    "csv" or "parquet"."""
    from evcli.outputs.folders import staged_folder
    from evcli.outputs.sweep_report import table_format_for, write_sweep
    from evcli.studies.dispatch import dispatch_for
    from evcli.studies.sweep import make_plan, sweep_parts, sweep_variants, variant_count

    methods = METHODS if method == "both" else (method,)
    if any(m not in METHODS for m in methods):
        raise ConfigError(f"method: expected backward, forward or both (got {method!r})")
    vehicle = spec if isinstance(spec, VehicleSpec) else load_spec(spec)
    label = spec.name if isinstance(spec, VehicleSpec) else str(spec)
    plan = make_plan(label, vehicle, cycle, list(vary), methods, samples, seed)
    chosen = table_format_for(table_format, variant_count(plan))
    with (
        dispatch_for(executor, scheduler, workers) as (engine, dispatch),
        staged_folder(Path(out), force) as (staging, _),
    ):
        variants = sweep_variants(plan)
        parts = sweep_parts(plan, variants, False, engine, chunk, dispatch)
        write_sweep(staging, plan, variants, parts, plots=False, table_format=chosen)
    return Path(out)


def read_sweep(folder: str | Path):
    """A sweep's table (``sweep.csv`` or ``sweep.parquet`` in the folder ``evsim sweep`` wrote) as
    a DataFrame: one row per variant, indexed by ``variant``, its varied values and every figure
    of each method, the unit in each name (the Parquet file needs pyarrow)."""
    import pandas as pd

    folder = Path(folder)
    if (folder / "sweep.parquet").is_file():
        try:
            return pd.read_parquet(folder / "sweep.parquet").set_index("variant")
        except ImportError:
            hint = "pip install -e '.[parquet]'"
            raise ConfigError(f"{folder}/sweep.parquet: reading it needs pyarrow: {hint}") from None
    path = folder / "sweep.csv"
    if not path.is_file():
        raise ConfigError(f"{folder}: no sweep.csv or sweep.parquet here (is it a folder written by evsim sweep?)")
    return pd.read_csv(path, index_col="variant")
