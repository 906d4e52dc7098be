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

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evcli.engine.simulation import DEFAULT_EXECUTOR, METHODS
from evcli.errors import ConfigError, CycleError, OutputError, SweepError
from evcli.inputs.cycles import DriveCycle, cycle_from_columns, resolve_cycle
from evcli.inputs.resources import config_path, short_repr
from evcli.inputs.spec import VehicleSpec
from evcli.inputs.spec import load_spec as _load_spec_file
from evcli.studies.run import RunOutcome, run_vehicles

__all__ = [
    "Result",
    "config_path",
    "fit",
    "import_track",
    "label",
    "load_cycle",
    "load_drive",
    "load_spec",
    "range_test",
    "read_sweep",
    "simulate",
    "sweep",
]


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
        if not isinstance(name_or_path, str | Path):
            raise CycleError(f"load_cycle: {short_repr(name_or_path)}: expected a cycle's name or a CSV's path")
        return resolve_cycle(str(name_or_path))
    if time_s is None or speed_mps is None:
        raise CycleError("load_cycle: give a cycle name or path, or time_s and speed_mps")
    arrays = {"time_s": time_s, "speed_mps": speed_mps, "grade_frac": grade_frac if grade_frac is not None else 0.0}
    columns = {}
    for column, values in arrays.items():
        try:
            columns[column] = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise CycleError(f"load_cycle: {column}: expected numbers (got {short_repr(values)})") from None
    columns["grade_frac"] = np.broadcast_to(columns["grade_frac"], columns["time_s"].shape).copy()
    shapes = {c: v.shape for c, v in columns.items()}
    if not (all(len(shape) == 1 for shape in shapes.values()) and len(set(shapes.values())) == 1):
        raise CycleError(f"load_cycle: time_s, speed_mps and grade_frac must be 1-D and of one length (got {shapes})")
    return cycle_from_columns(name, columns["time_s"], columns["speed_mps"], columns["grade_frac"])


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
        """Every summary figure of ``method``, the unit in each name; over a measured drive also
        ``measured_terminal_energy_kwh``, ``measured_difference_kwh`` and ``_pct`` (this method's
        against the measurement), ``measured_soc_drop_pct`` and ``measured_voltage_rms_error_v``."""
        figures = dict(self.outcome.summary(self._simulated(method)))
        comparison = self.outcome.measured
        if comparison is not None:
            figures["measured_terminal_energy_kwh"] = comparison.measured_kwh
            figures["measured_difference_kwh"] = comparison.difference_kwh(method)
            figures["measured_difference_pct"] = comparison.difference_pct(method)
            figures["measured_soc_drop_pct"] = comparison.soc_drop_pct.get("measured", float("nan"))
            figures["measured_voltage_rms_error_v"] = comparison.voltage_rms_error_v.get(method, float("nan"))
        return figures

    def trace(self, method: str) -> dict[str, np.ndarray]:
        """The trace columns of ``method``, one value per grid row, the unit in each name."""
        return self.outcome.trace(self._simulated(method))

    def _simulated(self, method) -> str:
        if method not in self.outcome.results:
            simulated = ", ".join(self.methods)
            raise ConfigError(f"method {method!r}: not simulated in this result (simulated: {simulated})")
        return method

    @property
    def measured(self):
        """A measured drive beside the simulation (a cycle from :func:`load_drive`): a DataFrame
        of the terminal energy [kWh] by speed band (standstill, below 50, 50-90, above 90 km/h)
        and in all, measured and each method's, with the time [s] and distance [km] in each;
        None for a cycle that carries no measurement. ``summary_of_measured()`` has the rest."""
        comparison = self.outcome.measured
        if comparison is None:
            return None
        import pandas as pd

        table = pd.DataFrame(comparison.bands).set_index("band")
        table.loc["whole drive"] = table.sum()
        return table

    def summary_of_measured(self) -> dict | None:
        """summary.json's ``measured`` section: the terminal energy measured and simulated, the
        differences, the SOC drops and the voltage errors (None without a measurement)."""
        comparison = self.outcome.measured
        return None if comparison is None else comparison.document()

    def to_pandas(self):
        """The summary as a DataFrame: one row per method, one column per figure."""
        import pandas as pd

        return pd.DataFrame({m: self.summary(m) for m in self.methods}).T.rename_axis("method")

    def trace_to_pandas(self, method: str):
        """The trace of ``method`` as a DataFrame, indexed by time [s]."""
        import pandas as pd

        return pd.DataFrame(self.trace(method)).set_index("time_s")

    def plot(self, name: str):
        """One of the run's figures, as ``evsim run`` draws it, a matplotlib Figure (``speed``,
        ``pedals``, ``soc``, ``voltage``, ``current``, ``speed_power``, ``energy``,
        ``motor_map``; ``temperatures`` with a temperature model, ``measured_energy`` and
        ``measured_power`` over a measured drive). In a notebook it shows itself."""
        from evcli.outputs.figures import run_figure_objects

        figures = run_figure_objects(self.outcome)
        file = name if name.endswith(".png") else f"{name}.png"
        if file not in figures:
            names = ", ".join(n.removesuffix(".png") for n in figures)
            raise OutputError(f"plot {name!r}: not a figure of this run (its figures: {names})")
        return figures[file]

    def figures(self, folder: str | Path, force: bool = False) -> list[Path]:
        """Every figure of the run written as PNG into the folder ``folder``, the PNGs ``evsim
        run`` writes, byte for byte; returns their paths. The folder appears whole, as a run's
        does; one that exists with anything in it (figures written before included: a folder of
        figures carries no mark that evsim wrote it) is refused unless ``force``."""
        from evcli.outputs.figures import run_figures
        from evcli.outputs.folders import write_folder

        target = Path(folder)
        pngs = run_figures(self.outcome)
        write_folder(target, pngs, force=force)
        return [target / name for name in pngs]


def label(spec: VehicleSpec | str | Path, method: str = "both", executor: str = DEFAULT_EXECUTOR) -> dict:
    """The label's figures as ``evsim label`` writes them into label.json's ``methods``: method
    -> section (``city``, ``highway``, ``combined``, ``wltp``) -> figure (Wh/mi, kWh/100 km,
    MPGe, range, from the battery and from the wall, unadjusted and adjusted) -> value, with
    ``valid`` in each section."""
    from evcli.outputs.label_report import label_document
    from evcli.studies.label import label_of

    vehicle = _spec(spec)
    return label_document(label_of(vehicle, vehicle.name, _methods(method), executor))["methods"]


def range_test(
    spec: VehicleSpec | str | Path,
    cycle: DriveCycle | str | Sequence[DriveCycle | str] = "udds",
    method: str = "both",
    full: bool = False,
    executor: str = DEFAULT_EXECUTOR,
) -> dict:
    """The range test of ``evsim range``: ``cycle`` (or a sequence of cycles, repeated as one)
    driven again and again until the vehicle can go no further, from the initial SOC (or
    ``full``: the top of the window); range.json's ``methods``: method -> range [km, mi], the
    repetitions, the energy used, why the drive ended, each repetition's figures."""
    from evcli.outputs.range_report import range_document
    from evcli.studies.range import fully_charged
    from evcli.studies.range import range_test as drive_to_empty

    vehicle = _spec(spec)
    many = not isinstance(cycle, DriveCycle | str)
    cycles = [_cycle(c) for c in (_sequence("cycle", cycle, "a cycle or a list of cycles") if many else [cycle])]
    outcome = drive_to_empty(fully_charged(vehicle) if full else vehicle, vehicle.name, cycles, _methods(method),
                             executor)  # fmt: skip
    return range_document(outcome)["methods"]


def import_track(path: str | Path, smooth_m: float | None = None, smooth_s: float | None = None) -> DriveCycle:
    """A GPS track (GPX, a CSV of positions) or a vehicle log as the cycle ``evsim cycles import``
    writes for it, number for number (speed, heights; a log's auxiliary loads and measured
    channels); ``smooth_m`` and ``smooth_s`` as the command's ``--smooth-m`` and ``--smooth-s``
    (default: theirs). What the import noticed is in ``cycle.notes``."""
    from evcli.inputs import drive_logs, tracks

    return drive_logs.drive_cycle_of(Path(path), tracks.SMOOTH_M if smooth_m is None else smooth_m,
                                     0.0 if smooth_s is None else smooth_s)  # fmt: skip


def load_drive(path: str | Path) -> DriveCycle:
    """A logged drive (a vehicle log as ``evsim cycles import`` reads it, with its defaults) as
    the cycle that command writes, its measurements in ``cycle.measured``; ``simulate`` over it
    gives ``Result.measured``."""
    from evcli.inputs.drive_logs import drive_cycle_of

    return drive_cycle_of(Path(path))


def fit(
    spec,
    free,
    drives=(),
    validate=(),
    targets=(),
    method: str = "backward",
    folds: int | None = None,
    objective: str = "energy",
):
    """Calibrate ``spec`` (``evsim fit``): ``free`` maps each spec path the fit may move to its
    bounds (``(low, high)``, or None for the field's own); ``drives`` and ``validate`` are
    measured drives (paths of logs or of imported cycles, or cycles from :func:`load_drive`);
    ``targets`` published figures (dicts of cycle, method, quantity, value, optional weight);
    ``objective`` "energy" (a drive's terminal energy) or "bands" (its energy in each speed band).
    Returns a ``studies.fit.FitResult``: ``.spec`` the fitted spec, ``.to_pandas()`` the
    parameters, ``.errors_pct(set, when)`` and ``.rms_pct(set, when)`` how well."""
    from evcli.studies import fit as fitting

    spec = _spec(spec)
    if not isinstance(free, Mapping):
        raise ConfigError(f"free: {short_repr(free)}: expected a mapping of spec paths to (low, high) or None")
    parameters = [fitting.parse_free(path if bounds is None else f"{path}={bounds[0]}:{bounds[1]}", spec)
                  for path, bounds in free.items()]  # fmt: skip
    training = fitting.drive_targets(_drives(drives), method, objective)
    training += fitting.published_targets(list(targets), _cycle, "targets")
    result = fitting.fit(spec, parameters, training, fitting.drive_targets(_drives(validate), method, objective))
    if folds is not None:
        result.folds = fitting.cross_validate(spec, parameters, training, folds)
    return result


def _drives(drives) -> list[DriveCycle]:
    from evcli.inputs.drive_logs import drives_in

    cycles = [d for d in drives if isinstance(d, DriveCycle)]
    paths = [Path(d) for d in drives if not isinstance(d, DriveCycle)]
    return cycles + [load_drive(path) for path in drives_in(paths)[0]]


def simulate(
    specs: VehicleSpec | Sequence[VehicleSpec],
    cycle: DriveCycle | str,
    method: str = "both",
    executor: str = DEFAULT_EXECUTOR,
    same_step: bool = False,
) -> Result | list[Result]:
    """Simulate one vehicle (a Result) or several together (a list, in order) over ``cycle``
    with ``method`` ('backward', 'forward' or 'both'); ``same_step``: backward at the forward
    step too (``evsim run --same-step``), its trace row for row with forward's."""
    methods = _methods(method)
    drive_cycle = _cycle(cycle)
    many = specs is None or not isinstance(specs, VehicleSpec | str | Path)
    expected = "a vehicle spec, a config's name or path, or a list of them"
    spec_list = [_spec(s) for s in (_sequence("specs", specs, expected) if many else [specs])]
    if not spec_list:
        raise ConfigError("specs: expected a vehicle spec, a config's name or path, or a list of them (got none)")
    labels = [spec.name for spec in spec_list]
    results = [Result(o) for o in run_vehicles(spec_list, labels, drive_cycle, methods, executor, same_step)]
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
    executor: str = "compiled",
    scheduler: str | None = None,
    workers: int | None = None,
    chunk: int | None = None,
    table_format: str = "auto",
    force: bool = False,
) -> Path:
    """Run a sweep into the folder ``out`` as ``evsim sweep`` does (its table, sweep.md and
    sweep.json; no figures, no traces) and return the folder; :func:`read_sweep` reads its table.
    ``vary`` are ``PATH=start:stop:count`` or ``PATH=a,b,c``; ``executor`` is "compiled"
    (this machine, numba's kernels), "numpy" (the reference) or "dask" (a Dask cluster:
    ``scheduler`` its address, or a LocalCluster of ``workers`` processes); ``chunk`` variants a
    part; ``table_format`` "auto", "csv" or "parquet"."""
    from evcli.outputs.folders import staged_folder
    from evcli.outputs.sweep_report import TABLE_FORMATS, table_format_for, write_sweep
    from evcli.studies.dispatch import dispatch_for
    from evcli.studies.sweep import check_whole_number, make_plan, sweep_parts, sweep_variants, variant_count

    methods = _methods(method)
    vehicle = _spec(spec)
    label = spec.name if isinstance(spec, VehicleSpec) else str(spec)
    if not isinstance(out, str | Path):
        raise OutputError(f"out {out!r}: expected the sweep folder's path")
    check_whole_number("samples", samples, 1)
    check_whole_number("chunk", chunk, 1)
    if table_format not in ("auto", *TABLE_FORMATS):
        raise SweepError(f"table_format {table_format!r}: expected one of auto, {', '.join(TABLE_FORMATS)}")
    plan = make_plan(label, vehicle, _cycle(cycle), [str(v) for v in _sequence("vary", vary)], methods, samples, seed)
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

    if not isinstance(folder, str | Path):
        raise SweepError(f"read_sweep: {folder!r}: expected the path of a folder written by evsim sweep")
    folder = Path(folder)
    if (folder / "sweep.parquet").is_file():
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            hint = "pip install -e '.[parquet]'"
            raise ConfigError(f"{folder}/sweep.parquet: reading it needs pyarrow: {hint}") from None
        path, read = folder / "sweep.parquet", pd.read_parquet
    elif (folder / "sweep.csv").is_file():
        path, read = folder / "sweep.csv", pd.read_csv
    else:
        raise ConfigError(f"{folder}: no sweep.csv or sweep.parquet here (is it a folder written by evsim sweep?)")
    try:
        return read(path).set_index("variant")
    except Exception as exc:  # pandas's and pyarrow's errors of a table that is not evsim's, a line each
        first = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__
        raise SweepError(f"{path}: not a sweep table evsim wrote ({type(exc).__name__}: {first})") from None


def _methods(method) -> tuple[str, ...]:
    if method != "both" and method not in METHODS:
        raise ConfigError(f"method: expected backward, forward or both (got {method!r})")
    return METHODS if method == "both" else (method,)


def _spec(spec) -> VehicleSpec:
    """A spec as given, or loaded from a config's name or path."""
    if isinstance(spec, VehicleSpec):
        return spec
    if isinstance(spec, str | Path):
        return load_spec(spec)
    raise ConfigError(f"spec {short_repr(spec)}: expected a VehicleSpec (evcli.load_spec) or a config's name or path")


def _cycle(cycle) -> DriveCycle:
    if isinstance(cycle, DriveCycle):
        return cycle
    if isinstance(cycle, str | Path):
        return load_cycle(cycle)
    raise CycleError(f"cycle {short_repr(cycle)}: expected a DriveCycle (evcli.load_cycle) or a cycle's name or path")


def _sequence(what: str, values, expected: str = "a list") -> list:
    if isinstance(values, str | bytes) or not isinstance(values, Sequence):
        raise ConfigError(f"{what} {short_repr(values)}: expected {expected}")
    return list(values)
