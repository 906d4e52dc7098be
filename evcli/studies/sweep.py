"""``evsim sweep``: many variants of one vehicle through the vectorised engines.

A sweep varies numeric spec fields by their dotted paths (as ``evsim validate`` prints them):
``PATH=start:stop:count`` (count points from start to stop, both included) or ``PATH=a,b,c``.
Several varied fields give their Cartesian product; ``samples`` draws that many Latin-hypercube
variants inside the ranges instead (a list is sampled among its values). Every variant is
validated like a config; invalid ones are listed with their index and values and not simulated.
Variants run in chunks through the batch dimension of the engines, so memory stays bounded and
only summaries are kept (full traces only when asked for).
"""

from __future__ import annotations

import difflib
import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ValidationError

from evcli.engine.assembly import driver_records, is_table, spec_columns, spec_kinds, vehicle_records
from evcli.engine.drive_quality import J2951_RATINGS
from evcli.engine.driver_stability import unstable_step_problems
from evcli.engine.simulation import DEFAULT_EXECUTOR, batch_j2951, cycle_grid, simulate
from evcli.engine.validity import is_valid
from evcli.errors import CycleError, SweepError
from evcli.inputs.cycles import DriveCycle, resolve_cycle
from evcli.inputs.resources import config_path, finite_number, printable, readable, short_repr
from evcli.inputs.spec import VehicleSpec, _format_error, flatten_spec, following_defaults, load_spec

MAX_SWEEP_VARIANTS = 10_000_000  # a limit on the work (and the table's memory) one sweep may ask for
# variants per engine call: bounds the memory (summaries only: a few hundred bytes a variant,
# and a forward chunk's speed traces for its J2951 ratings, at most SPEED_TRACE_BYTES)
CHUNK_VEHICLES = {"forward": 2_048, "backward": 20_480}
SPEED_TRACE_BYTES = 128 * 2**20
CHUNK_MULTIPLE = 64  # a chunk is whole blocks of the compiled kernel for either core
KEY_METRICS = [
    "net_battery_energy_kwh",
    "consumption_kwh_per_100km",
    "range_km",
    "final_soc_pct",
    "regen_efficiency_pct",
    "motor_loss_kwh",
    "transmission_loss_kwh",
    "battery_loss_kwh",
    "friction_brake_kwh",
    "speed_rms_error_kmh",
]
J2951_COLUMNS = [f"j2951_{key}" for key in J2951_RATINGS]  # forward only


@dataclass(frozen=True)
class Vary:
    """One varied field: its grid values, and the interval it is sampled in."""

    path: str
    values: np.ndarray
    is_range: bool

    @property
    def low(self) -> float:
        return float(self.values.min())

    @property
    def high(self) -> float:
        return float(self.values.max())


@dataclass(frozen=True)
class SweepPlan:
    config_label: str
    spec: VehicleSpec
    cycle: DriveCycle
    methods: tuple[str, ...]
    varies: list[Vary]
    samples: int | None
    seed: int


def _number(text: str, where: str) -> float:
    try:
        return finite_number(text)
    except ValueError as exc:
        raise SweepError(f"{where}: '{printable(text.strip())}' {exc}") from None


def parse_vary(text: str, spec: VehicleSpec, source: str = "--vary") -> Vary:
    """``PATH=start:stop:count`` or ``PATH=a,b,c``, checked against the spec's numeric fields;
    errors name ``source`` (the option, or a sweep file's vary)."""
    where = f"{source} {printable(text)}"  # one line, whatever the text holds
    path, sep, values_text = text.partition("=")
    path = path.strip()
    if not sep or not values_text.strip():
        raise SweepError(f"{where}: expected PATH=start:stop:count or PATH=a,b,c")
    columns = spec_columns([spec])
    if path not in columns:
        known = list(flatten_spec(spec))
        if path in known:
            raise SweepError(f"{where}: {path} is not a numeric field")
        close = difflib.get_close_matches(path, [p for p in columns if columns[p].dtype != bool], n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise SweepError(f"{where}: unknown field '{path}'{hint}")
    if columns[path].dtype == bool:
        raise SweepError(f"{where}: {path} is not a numeric field (it is true/false)")
    if is_table(columns[path]):
        raise SweepError(f"{where}: {path} is a table, not a number; a sweep varies numbers")
    if ":" in values_text:
        parts = values_text.split(":")
        if len(parts) != 3:
            raise SweepError(f"{where}: a range is start:stop:count")
        start, stop = _number(parts[0], where), _number(parts[1], where)
        try:
            count = int(parts[2])
        except ValueError:
            raise SweepError(f"{where}: count '{parts[2].strip()}' is not a whole number") from None
        if count < 1:
            raise SweepError(f"{where}: the range has no points (count {count}); give a count >= 1")
        if count > MAX_SWEEP_VARIANTS:
            raise SweepError(f"{where}: {count:,} points; a sweep has at most {MAX_SWEEP_VARIANTS:,} variants")
        values = np.linspace(start, stop, count)
        is_range = True
    else:
        values = np.array([_number(part, where) for part in values_text.split(",")])
        is_range = False
    vary = Vary(path, values, is_range)
    _check_each_value(vary, spec, where)
    return vary


def _section_model(spec: VehicleSpec, section: str) -> type[BaseModel]:
    """The model of a section of ``spec`` (its own kind, for a section with kinds)."""
    return type(getattr(spec, section))


def _check_each_value(vary: Vary, spec: VehicleSpec, where: str) -> None:
    """A value outside the field's own bounds is bad input (cross-field checks are per variant)."""
    section, field = vary.path.split(".", 1)
    base = spec.model_dump()[section]
    for value in np.unique(vary.values):
        try:
            _section_model(spec, section).model_validate({**base, field: float(value)})
        except ValidationError as exc:
            for error in exc.errors():
                if tuple(error["loc"]) == (field,):
                    message = _format_error("x", {**error, "loc": (section, field)}).split(": ", 2)[2]
                    raise SweepError(f"{where}: {vary.path}: {message}") from None


def variant_table(varies: list[Vary], samples: int | None, seed: int) -> dict[str, np.ndarray]:
    """The varied values of every variant: the Cartesian product, or a Latin hypercube sample."""
    if samples is None:
        grid = list(itertools.product(*(v.values for v in varies)))
        stacked = np.array(grid, dtype=float).reshape(len(grid), len(varies))
        return {v.path: stacked[:, i] for i, v in enumerate(varies)}
    rng = np.random.default_rng(seed)
    table = {}
    for vary in varies:
        strata = (rng.permutation(samples) + rng.random(samples)) / samples  # one sample in each of N strata
        if vary.is_range:
            table[vary.path] = vary.low + strata * (vary.high - vary.low)
        else:
            table[vary.path] = vary.values[np.minimum((strata * len(vary.values)).astype(int), len(vary.values) - 1)]
    return table


def validate_variants(spec: VehicleSpec, table: dict[str, np.ndarray]) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """(valid mask, [(variant index, first problem)]): each spec section a variant touches is
    validated once per distinct combination of its varied values."""
    count = len(next(iter(table.values())))
    valid = np.ones(count, dtype=bool)
    problems: dict[int, str] = {}
    base = spec.model_dump()
    sections: dict[str, list[str]] = {}
    for path in table:
        sections.setdefault(path.split(".", 1)[0], []).append(path)
    for section, paths in sections.items():
        stacked = np.column_stack([table[p] for p in paths])
        combos, inverse = np.unique(stacked, axis=0, return_inverse=True)
        inverse = np.asarray(inverse).reshape(-1)
        for c, combo in enumerate(combos):
            data = {**base[section], **{p.split(".", 1)[1]: float(x) for p, x in zip(paths, combo, strict=True)}}
            try:
                _section_model(spec, section).model_validate(data)
            except ValidationError as exc:
                error = exc.errors()[0]
                message = _format_error("x", {**error, "loc": (section, *error["loc"])}).split(": ", 1)[1]
                for index in np.flatnonzero(inverse == c):
                    valid[index] = False
                    problems.setdefault(int(index), message)
    return valid, sorted(problems.items())


def is_sweep(data) -> bool:
    """True if parsed YAML is a sweep (it has ``vary``) rather than a vehicle config."""
    return isinstance(data, dict) and "vary" in data


def check_sweep_file(path: Path, data) -> dict:
    """A sweep written as YAML: config, cycle, vary (path: spec), optional method, samples, seed."""
    allowed = {"config", "cycle", "vary", "method", "samples", "seed"}
    if not is_sweep(data):
        raise SweepError(f"{path}: a sweep file is a mapping with config, cycle and vary")
    unknown = sorted(set(data) - allowed)
    if unknown:
        close = difflib.get_close_matches(unknown[0], sorted(allowed), n=1)
        raise SweepError(f"{path}: {unknown[0]}: unknown key" + (f"; did you mean '{close[0]}'?" if close else ""))
    for key in ("config", "cycle"):
        if not isinstance(data.get(key), str):
            raise SweepError(f"{path}: {key}: required (a path or a bundled name)")
    if not isinstance(data["vary"], dict) or not data["vary"]:
        raise SweepError(f"{path}: vary: expected a mapping of field paths to start:stop:count or a list")
    config = Path(data["config"])
    if not config.is_absolute() and (path.parent / config).exists():
        data["config"] = str(path.parent / config)
    data["vary"] = [f"{k}={','.join(str(x) for x in v) if isinstance(v, list) else v}" for k, v in data["vary"].items()]
    return data


def check_samples_and_seed(samples, seed, where: str) -> None:
    """``samples`` None or a whole number >= 1, ``seed`` a whole number >= 0 (a boolean is neither)."""
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, int) or samples < 1):
        raise SweepError(f"{where}: samples: expected a whole number >= 1 (got {short_repr(samples)})")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"{where}: seed: expected a whole number >= 0 (got {short_repr(seed)})")


def make_plan(
    config_label: str,
    spec: VehicleSpec,
    cycle: str | DriveCycle,
    vary_texts: list[str],
    methods,
    samples,
    seed,
    source: str = "--vary",
) -> SweepPlan:
    """The plan of a sweep over ``cycle`` (a name, a path or a loaded cycle); ``source`` is where
    the varied fields were given (the --vary option, or a sweep file's vary), for the errors."""
    cycle = cycle if isinstance(cycle, DriveCycle) else resolve_cycle(cycle)
    if not vary_texts:
        raise SweepError("give at least one --vary PATH=SPEC")
    varies = [parse_vary(text, spec, source) for text in vary_texts]
    paths = [v.path for v in varies]
    if len(set(paths)) != len(paths):
        raise SweepError(f"{source} {sorted(p for p in paths if paths.count(p) > 1)[0]}: given twice")
    check_samples_and_seed(samples, seed, "--samples/--seed")
    count = _variant_count(varies, samples)
    if count > MAX_SWEEP_VARIANTS:
        raise SweepError(f"the sweep has {count:,} variants; a sweep has at most {MAX_SWEEP_VARIANTS:,}")
    return SweepPlan(readable(config_label), spec, cycle, tuple(methods), varies, samples, seed)


@dataclass(frozen=True)
class SweepVariants:
    """A sweep's variants: the value of each varied path per variant, which have a valid config,
    and why the others do not (variant index, reason)."""

    table: dict[str, np.ndarray]
    valid: np.ndarray
    problems: list[tuple[int, str]]

    @property
    def count(self) -> int:
        return len(self.valid)


@dataclass(frozen=True)
class SweepPart:
    """The results of a run of consecutive variants, ``first`` to ``first + count - 1``, with
    every method: per method, each summary figure per variant (NaN where a variant has an
    invalid config and was not simulated; ``valid`` among them, 1 a valid result), and each
    simulated variant's trace when kept (method -> variant index -> trace). A method none of
    the part's variants could be simulated with has no summary. A sweep's parts, in order, are
    its whole table."""

    first: int
    count: int
    summaries: dict[str, dict[str, np.ndarray]]
    traces: dict[str, dict[int, dict[str, np.ndarray]]] | None

    @property
    def variants(self) -> np.ndarray:
        return np.arange(self.first, self.first + self.count)


def sweep_variants(plan: SweepPlan) -> SweepVariants:
    """Every variant of the plan, validated like a config (and, for a forward sweep, its step
    against its driver's stability: ``engine.driver_stability``)."""
    table = variant_table(plan.varies, plan.samples, plan.seed)
    valid, problems = validate_variants(plan.spec, table)
    if "forward" in plan.methods:
        valid, problems = _check_driver_steps(plan.spec, table, valid, problems)
    return SweepVariants(table, valid, problems)


def _variant_columns(spec: VehicleSpec, base: dict, table: dict, index: np.ndarray) -> dict[str, np.ndarray]:
    """The dotted-path columns of the variants ``index``: the base spec's (``base``, its
    ``spec_columns``), with the varied ones, and the defaults that follow a varied field worked
    out again (the air density and the temperatures at the start the ambient's, the pack's
    resistance, minimum voltage and charge acceptance its voltage's and capacity's:
    ``inputs.spec.following_defaults``)."""
    columns = {k: np.repeat(v, len(index), axis=0) for k, v in base.items()}
    columns.update({p: table[p][index] for p in table})
    for path, sources, rule in following_defaults(spec):
        if any(source in table for source in sources) and path in columns:
            columns[path] = rule(*(columns[source] for source in sources))
    return columns


def _check_driver_steps(spec: VehicleSpec, table, valid: np.ndarray, problems: list) -> tuple[np.ndarray, list]:
    """The valid variants whose forward step their driver is not stable at, made invalid with the
    reason; assembled in chunks, as the engines take them."""
    good = np.flatnonzero(valid)
    if not good.size:
        return valid, problems
    base = spec_columns([spec])
    kinds = spec_kinds(spec)
    found = dict(problems)
    for first in range(0, len(good), CHUNK_VEHICLES["forward"]):
        index = good[first : first + CHUNK_VEHICLES["forward"]]
        columns = _variant_columns(spec, base, table, index)
        vehicle = vehicle_records(columns, kinds)
        driver = driver_records(columns, kinds, vehicle)
        for i, problem in zip(
            index, unstable_step_problems(vehicle, driver, columns["simulation.time_step_s"]), strict=True
        ):
            if problem is not None:
                valid[i] = False
                found.setdefault(int(i), problem)
    return valid, sorted(found.items())


def chunk_vehicles(plan: SweepPlan, method: str) -> int:
    """Variants per engine call of ``method``: CHUNK_VEHICLES, and for a forward sweep no more
    than SPEED_TRACE_BYTES of speed traces (a row a step, at the sweep's finest step) allow."""
    if method != "forward":
        return CHUNK_VEHICLES[method]
    steps = [plan.spec.simulation.time_step_s]
    steps += [float(v.values.min()) for v in plan.varies if v.path == "simulation.time_step_s"]
    rows = cycle_grid(method, plan.cycle, min(steps)).steps + 1
    fits = SPEED_TRACE_BYTES // (rows * 8) // CHUNK_MULTIPLE * CHUNK_MULTIPLE
    return int(min(CHUNK_VEHICLES[method], max(fits, CHUNK_MULTIPLE)))


def part_size(plan: SweepPlan) -> int:
    """Variants a part of the sweep has by default: the smallest chunk of its methods."""
    return min(chunk_vehicles(plan, method) for method in plan.methods)


def part_ranges(count: int, size: int) -> list[tuple[int, int]]:
    """(first variant, variants) of each part of a sweep of ``count`` variants, ``size`` a part."""
    return [(first, min(size, count - first)) for first in range(0, count, size)]


def simulate_part(plan: SweepPlan, first: int, table: dict[str, np.ndarray], valid: np.ndarray,
                  keep_traces: bool, executor: str = DEFAULT_EXECUTOR) -> SweepPart:  # fmt: skip
    """The part of the sweep that starts at variant ``first``: ``table`` holds its variants'
    varied values and ``valid`` which of them have a valid config; each of those is simulated
    with each method, a swept time step's values as separate engine calls. A forward summary
    carries each variant's SAE J2951 ratings (``J2951_COLUMNS``), from its speed trace, kept for
    the part alone. A plain function of its arguments: any process (a Dask worker) can run it."""
    count = len(valid)
    good = np.flatnonzero(valid)
    kinds = spec_kinds(plan.spec)
    columns = _variant_columns(plan.spec, spec_columns([plan.spec]), table, good)
    summaries: dict[str, dict[str, np.ndarray]] = {}
    traces: dict[str, dict[int, dict]] | None = {m: {} for m in plan.methods} if keep_traces else None
    for method in plan.methods if good.size else ():
        summary: dict[str, np.ndarray] = {}
        for dt in np.unique(columns["simulation.time_step_s"]):  # a swept step runs as separate loops
            mine = columns["simulation.time_step_s"] == dt
            sub = {k: v[mine] for k, v in columns.items()}
            vehicle = vehicle_records(sub, kinds)
            driver = driver_records(sub, kinds, vehicle)
            grid = cycle_grid(method, plan.cycle, float(dt))
            forward = method == "forward"
            result = simulate(method, vehicle, driver, grid, keep_traces, executor, keep_speeds=forward)
            figures = dict(result.summary)
            if forward:
                figures.update({f"j2951_{k}": v for k, v in batch_j2951(result, vehicle).items()})
            rows = good[mine]
            for key, values in figures.items():
                summary.setdefault(key, np.full(count, np.nan))[rows] = values
            if keep_traces:
                for j, row in enumerate(rows):
                    traces[method][first + int(row)] = result.trace_of(j)
        valid_result = is_valid(method, {k: v[good] for k, v in summary.items()})
        summary["valid"] = np.full(count, np.nan)  # 1 a valid result, 0 not
        summary["valid"][good] = valid_result
        summaries[method] = summary
    return SweepPart(first, count, summaries, traces)


def sweep_parts(plan: SweepPlan, variants: SweepVariants, keep_traces: bool, executor: str = DEFAULT_EXECUTOR,
                size: int | None = None, dispatch=None):  # fmt: skip
    """Every part of the sweep, in order (:func:`simulate_part`, ``size`` variants a part, by
    default :func:`part_size`), run by ``dispatch`` (``studies.dispatch``: in this process, part
    after part, by default; or on a Dask cluster): whoever writes them holds a few parts at a
    time."""
    from evcli.studies.dispatch import InProcess

    check_whole_number("--chunk", size, 1)
    dispatch = dispatch or InProcess()
    tasks = [
        (first, {p: v[first : first + n] for p, v in variants.table.items()}, variants.valid[first : first + n])
        for first, n in part_ranges(variants.count, size or part_size(plan))
    ]
    yield from dispatch.ordered(simulate_part, tasks, shared=plan, options=(keep_traces, executor))


def check_whole_number(option: str, value, least: int, most: int | None = None) -> None:
    """``value`` (None: the default) is a whole number from ``least`` to ``most``: the command
    line's bounds, asked of the Python API's arguments too (a SweepError naming the option)."""
    if value is None:
        return
    whole = isinstance(value, int) and not isinstance(value, bool)
    if not whole or value < least or (most is not None and value > most):
        span = f"from {least} to {most}" if most is not None else f"of at least {least}"
        raise SweepError(f"{option} {value!r}: expected a whole number {span}")


def variant_count(plan: SweepPlan) -> int:
    """How many variants a sweep has (valid or not)."""
    return _variant_count(plan.varies, plan.samples)


def _variant_count(varies: list[Vary], samples: int | None) -> int:
    return samples if samples is not None else math.prod(len(v.values) for v in varies)


def part_count(plan: SweepPlan, size: int | None = None) -> int:
    """How many parts a sweep has (for the progress bar)."""
    return -(-variant_count(plan) // (size or part_size(plan)))


def trace_size_estimate_mb(plan: SweepPlan, variants: int) -> float:
    """Rough size of --traces output  [MB]: rows x 33 columns x ~11 bytes per value."""
    rows = 0
    for method in plan.methods:
        rows += cycle_grid(method, plan.cycle, plan.spec.simulation.time_step_s).steps + 1
    return rows * 33 * 11 * variants / 1e6


def plan_from_file(path: Path, data, methods_default) -> SweepPlan:
    """The plan of a sweep file whose YAML ``data`` has been read already."""
    data = check_sweep_file(path, data)
    method = data.get("method", methods_default)
    methods = ("backward", "forward") if method == "both" else (method,)
    if any(m not in ("backward", "forward") for m in methods):
        raise SweepError(f"{path}: method: expected forward, backward or both (got {short_repr(method)})")
    samples = data.get("samples")
    seed = data.get("seed", 0)
    check_samples_and_seed(samples, seed, str(path))
    spec = load_spec(config_path(data["config"]))
    try:
        cycle = resolve_cycle(data["cycle"])
    except CycleError as exc:
        raise CycleError(f"{path}: cycle: {exc}") from None
    return make_plan(data["config"], spec, cycle, data["vary"], methods, samples, seed, f"{path}: vary:")
