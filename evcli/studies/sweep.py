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

import csv
import difflib
import io
import itertools
import json
import math
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ValidationError
from tabulate import tabulate

from evcli import __version__
from evcli.engine.assembly import driver_records, spec_columns, spec_kinds, vehicle_records
from evcli.engine.executors import kernel_is_compiled
from evcli.engine.simulation import DEFAULT_EXECUTOR, cycle_grid, simulate
from evcli.engine.validity import REASONS, invalid_because, is_valid
from evcli.errors import CycleError, EvsimError
from evcli.inputs.cycles import DriveCycle, finite_number, resolve_cycle
from evcli.inputs.resources import config_path, printable, readable, short_repr
from evcli.inputs.spec import VehicleSpec, _format_error, flatten_spec, load_spec
from evcli.outputs.folders import SWEEP_SCHEMA
from evcli.outputs.run_report import trace_csv

MAX_SWEEP_VARIANTS = 10_000_000  # a limit on the work (and the table's memory) one sweep may ask for
COMPILE_NOTICE = "compiling the simulation kernel (once after an install or an update: a few seconds)"
# variants per engine call: bounds the memory (summaries only: a few hundred bytes a variant)
CHUNK_VEHICLES = {"forward": 2_048, "backward": 20_480}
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


class SweepError(EvsimError):
    """A sweep that cannot be set up (bad --vary, bad sweep file)."""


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
        raise SweepError(f"{where}: '{text.strip()}' {exc}") from None


def parse_vary(text: str, spec: VehicleSpec, source: str = "--vary") -> Vary:
    """``PATH=start:stop:count`` or ``PATH=a,b,c``, checked against the spec's numeric fields;
    errors name ``source`` (the option, or a sweep file's vary)."""
    where = f"{source} {text}"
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
    count = samples if samples is not None else math.prod(len(v.values) for v in varies)
    if count > MAX_SWEEP_VARIANTS:
        raise SweepError(f"the sweep has {count:,} variants; a sweep has at most {MAX_SWEEP_VARIANTS:,}")
    return SweepPlan(readable(config_label), spec, cycle, tuple(methods), varies, samples, seed)


def run_sweep(
    plan: SweepPlan,
    staging: Path,
    keep_traces: bool,
    progress: Callable[[int], None] = lambda done: None,
    plots: bool = True,
    pool: ProcessPoolExecutor | None = None,
    notice: Callable[[str], None] = lambda text: None,
    executor: str = DEFAULT_EXECUTOR,
) -> dict:
    """Simulate every valid variant in chunks; write sweep.csv, sweep.md, sweep.json (and traces).
    With a ``pool`` (``drawing.drawing_pool``), the figures are drawn there and sweep.csv is
    formatted there and here at once. ``notice`` is told of a wait the user should know about."""
    table = variant_table(plan.varies, plan.samples, plan.seed)
    count = len(next(iter(table.values())))
    valid, problems = validate_variants(plan.spec, table)
    base = spec_columns([plan.spec])
    good = np.flatnonzero(valid)
    results: dict[str, dict[str, np.ndarray]] = {}
    kinds = spec_kinds(plan.spec)
    if keep_traces:
        (staging / "traces").mkdir()
    if len(good) and executor == "compiled" and not kernel_is_compiled():
        notice(COMPILE_NOTICE)
    for method in plan.methods:
        chunk = CHUNK_VEHICLES[method]
        parts: list[dict[str, np.ndarray]] = []
        for first in range(0, len(good), chunk):
            index = good[first : first + chunk]
            columns = {k: np.repeat(v, len(index)) for k, v in base.items()}
            columns.update({p: table[p][index] for p in table})
            steps = np.unique(columns["simulation.time_step_s"])
            summary: dict[str, np.ndarray] = {}
            for dt in steps:  # one loop per time step (a swept step runs as separate loops)
                mine = columns["simulation.time_step_s"] == dt
                sub = {k: v[mine] for k, v in columns.items()}
                vehicle, driver = vehicle_records(sub, kinds), driver_records(sub, kinds)
                grid = cycle_grid(method, plan.cycle, float(dt))
                result = simulate(method, vehicle, driver, grid, keep_traces, executor)
                figures = result.summary
                for key, values in figures.items():
                    summary.setdefault(key, np.full(len(index), np.nan))[mine] = values
                if keep_traces:
                    for j, variant in enumerate(index[mine]):
                        (staging / "traces" / f"{method}-{variant}.csv").write_text(trace_csv(result.trace_of(j)))
            parts.append(summary)
            progress(1)
        metrics = parts[0].keys() if parts else []
        results[method] = {
            key: _scatter(count, good, np.concatenate([p[key] for p in parts]) if parts else np.array([]))
            for key in metrics
        }
        if parts:  # the method's result validity (engine.validity): 1 valid, 0 not, blank not simulated
            simulated = {key: values[good] for key, values in results[method].items()}
            results[method]["valid"] = _scatter(count, good, is_valid(method, simulated).astype(float))
    figures = {}
    if plots and valid.any():
        from evcli.outputs.figures import sweep_figures

        figures = sweep_figures(table, valid, results, pool)
    files = {
        **figures,
        "sweep.csv": _sweep_csv(table, valid, problems, results, pool),
        "sweep.md": _sweep_markdown(plan, table, valid, problems, results, list(figures)),
        "sweep.json": json.dumps(_sweep_meta(plan, count, valid), indent=2) + "\n",
    }
    return {"files": files, "count": count, "valid": int(valid.sum()), "problems": problems}


def variant_count(plan: SweepPlan) -> int:
    """How many variants a sweep has (valid or not)."""
    if plan.samples is not None:
        return plan.samples
    return int(np.prod([len(v.values) for v in plan.varies]))


def chunk_count(plan: SweepPlan) -> int:
    """How many engine calls a sweep makes at most (for the progress bar)."""
    return sum(-(-variant_count(plan) // CHUNK_VEHICLES[m]) for m in plan.methods)


def _scatter(count: int, index: np.ndarray, values: np.ndarray) -> np.ndarray:
    out = np.full(count, np.nan)
    out[index] = values
    return out


def _sweep_meta(plan: SweepPlan, count: int, valid: np.ndarray) -> dict:
    return {
        "schema": SWEEP_SCHEMA,
        "evsim_version": __version__,
        "config": plan.config_label,
        "config_sha256": plan.spec.content_hash(),
        "cycle": plan.cycle.name,
        "cycle_sha256": plan.cycle.content_hash(),
        "methods": list(plan.methods),
        "vary": {v.path: [float(x) for x in v.values] for v in plan.varies},
        "samples": plan.samples,
        "seed": plan.seed if plan.samples is not None else None,
        "variants": count,
        "valid": int(valid.sum()),
    }


CSV_PIECES = 16  # sweep.csv is formatted in pieces, shared between this process and a pool's


def _sweep_csv(table, valid, problems, results, pool: ProcessPoolExecutor | None = None) -> str:
    """One row per variant: index, validity, varied values, every metric (blank where undefined).
    With a ``pool``, its process formats pieces from the first on and this one from the last
    back, until they meet: the rows are the same, in the same order, however the work was shared."""
    metric_names = [(m, k) for m, r in results.items() for k in r]
    header = ["variant", "valid", *table, *(f"{m}.{k}" for m, k in metric_names), "problem"]
    numbers = np.column_stack(
        [np.arange(len(valid)), valid.astype(int), *table.values(), *(results[m][k] for m, k in metric_names)]
    )
    reasons = dict(problems)
    bounds = np.linspace(0, len(numbers), CSV_PIECES + 1).astype(int)
    pieces = [
        (numbers[a:b], a, {i: r for i, r in reasons.items() if a <= i < b}) for a, b in itertools.pairwise(bounds)
    ]
    if pool is None:
        rows = [_csv_rows(*piece) for piece in pieces]
    else:
        queued = [pool.submit(_csv_rows, *piece) for piece in pieces]
        rows = [""] * len(pieces)
        for i in reversed(range(len(pieces))):  # a piece the pool has not started is formatted here
            rows[i] = _csv_rows(*pieces[i]) if queued[i].cancel() else queued[i].result()
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow(header)
    out.writelines(rows)
    return out.getvalue()


def _csv_rows(numbers: np.ndarray, first: int, reasons: dict[int, str]) -> str:
    """sweep.csv's rows for ``numbers``, whose first row is variant ``first``."""
    body = io.StringIO()
    # 10 significant digits: rounding below 5e-11 relative (a sweep of 100,000 variants writes
    # 5 million numbers, and each digit costs formatting time)
    np.savetxt(body, numbers, fmt=["%d", "%d", *["%.10g"] * (numbers.shape[1] - 2)], delimiter=",")
    lines = body.getvalue().replace(",nan", ",").splitlines()  # undefined: a blank cell
    problem = {i - first: _csv_cell(r) for i, r in reasons.items()}
    return "".join(f"{line},{problem.get(i, '')}\n" for i, line in enumerate(lines))


def _csv_cell(text: str) -> str:
    """``text`` as one CSV cell, quoted where it needs to be."""
    cell = io.StringIO()
    csv.writer(cell, lineterminator="").writerow([text])
    return cell.getvalue()


def _sensitivity(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(slope dy/dx of a least-squares line, elasticity at the means: slope * mean x / mean y)."""
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan"), float("nan")
    slope = float(np.polyfit(x, y, 1)[0])
    if abs(slope * np.ptp(x)) <= 1e-12 * abs(float(y.mean())):  # no effect: what is left is rounding
        slope = 0.0
    return slope, slope * float(x.mean()) / float(y.mean()) if y.mean() else float("nan")


def _fmt(value: float, digits: int = 4) -> str:
    return "n/a" if not np.isfinite(value) else f"{value:.{digits}g}"


def valid_results(valid: np.ndarray, results: dict) -> dict[str, np.ndarray]:
    """Per method, which variants have a valid config *and* a valid result (``engine.validity``)."""
    return {method: valid & (r["valid"] == 1.0) if "valid" in r else valid.copy() for method, r in results.items()}


def _exclusions(method: str, simulated: np.ndarray, r: dict) -> str:
    """'N of M simulated variants are valid results; k reached the SOC floor, ...'."""
    summary = {key: values[simulated] for key, values in r.items()}
    reasons = invalid_because(method, summary)
    valid_count = int(np.sum(r["valid"][simulated] == 1.0))
    left_out = [f"{int(mask.sum())} {REASONS[name]}" for name, mask in reasons.items() if mask.any()]
    text = f"{valid_count} of {int(simulated.sum())} simulated variants are valid {method} results"
    return text + (f"; left out of the statistics and figures: {', '.join(left_out)}." if left_out else ".")


def _sweep_markdown(plan, table, valid, problems, results, figures=()) -> str:
    count = len(valid)
    lines = [
        f"# evsim sweep: {plan.spec.name} on {printable(plan.cycle.name)}",
        "",
        f"evsim {__version__}; config `{plan.config_label}`; {count} variants "
        + ("(Cartesian product)" if plan.samples is None else f"(Latin hypercube, seed {plan.seed})")
        + f", {int(valid.sum())} with a valid config, simulated; methods: {', '.join(plan.methods)}.",
        "",
        "Varied: " + "; ".join(f"`{v.path}` in [{v.low:g}, {v.high:g}]" for v in plan.varies),
        "",
    ]
    for method, usable in valid_results(valid, results).items():
        r = results[method]
        if not r:  # no variant had a valid config: nothing was simulated
            lines += [f"No {method} variant was simulated: every one has an invalid config (below).", ""]
            continue
        lines += [_exclusions(method, valid, r), ""] if "valid" in r else []
        rows = []
        for key in KEY_METRICS:
            values = r[key][usable]
            values = values[np.isfinite(values)]
            if values.size:
                rows.append([key, _fmt(values.min()), _fmt(np.median(values)), _fmt(values.max()), _fmt(values.std())])
        lines += [
            f"## {method}: spread over the valid results",
            "",
            tabulate(rows, headers=["metric", "min", "median", "max", "std"], tablefmt="github", disable_numparse=True),
            "",
        ]
        consumption = r["consumption_kwh_per_100km"]
        order = [i for i in np.argsort(consumption) if usable[i] and np.isfinite(consumption[i])]
        if order:
            picks = [("best", order[0]), ("worst", order[-1])]
            rows = [
                [label, i, *(f"{table[p][i]:g}" for p in table), _fmt(consumption[i]), _fmt(r["range_km"][i])]
                for label, i in picks
            ]
            lines += [
                f"### {method}: best and worst consumption",
                "",
                tabulate(
                    rows,
                    headers=["", "variant", *table, "kWh/100 km", "range km"],
                    tablefmt="github",
                    disable_numparse=True,
                ),
                "",
            ]
        rows = []
        for path in table:
            s_c, e_c = _sensitivity(table[path][usable], consumption[usable])
            s_r, e_r = _sensitivity(table[path][usable], r["range_km"][usable])
            rows.append([path, _fmt(s_c), _fmt(e_c, 3), _fmt(s_r), _fmt(e_r, 3)])
        lines += [
            f"### {method}: sensitivity (least-squares slope; elasticity = % change per % change)",
            "",
            tabulate(
                rows,
                headers=["parameter", "d consumption / d x", "elasticity", "d range / d x", "elasticity"],
                tablefmt="github",
                disable_numparse=True,
            ),
            "",
        ]
    if problems:
        lines += ["## Invalid variants (not simulated)", ""]
        for index, reason in problems[:50]:
            values = ", ".join(f"{p}={table[p][index]:g}" for p in table)
            lines.append(f"- variant {index} ({values}): {reason}")
        if len(problems) > 50:
            lines.append(f"- ... and {len(problems) - 50} more (all in sweep.csv)")
        lines.append("")
    for name in figures:
        lines += [f"![Consumption and range]({name})", ""]
    return "\n".join(lines)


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
