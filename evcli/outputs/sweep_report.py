"""A sweep's files: sweep.csv (a row per variant), sweep.md (spread, best and worst, sensitivity
over the valid results), sweep.json, the figures, and each variant's trace when kept."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from tabulate import tabulate

from evcli import __version__
from evcli.engine.validity import REASONS, invalid_because
from evcli.inputs.resources import printable
from evcli.outputs.folders import SWEEP_SCHEMA, write_files
from evcli.outputs.run_report import trace_csv
from evcli.studies.sweep import J2951_COLUMNS, KEY_METRICS, SweepChunk, SweepPlan, SweepResults, SweepVariants


def write_sweep(
    staging: Path,
    plan: SweepPlan,
    variants: SweepVariants,
    chunks: Iterable[SweepChunk],
    plots: bool = True,
    progress: Callable[[int], None] = lambda done: None,
) -> dict[str, dict[str, np.ndarray]]:
    """Write a sweep into ``staging`` as its chunks arrive (each kept trace at once, into
    traces/, and its rows of sweep.csv formatted), then sweep.csv, sweep.md, sweep.json and the
    figures. Returns the results."""
    gathered, table = SweepResults(plan, variants), SweepCsv(variants)
    for chunk in _each_while_the_next_runs(chunks):
        if chunk.traces is not None:
            folder = staging / "traces"
            folder.mkdir(exist_ok=True)
            for variant, trace in zip(chunk.variants, chunk.traces, strict=True):
                (folder / f"{chunk.method}-{variant}.csv").write_text(trace_csv(trace))
        gathered.add(chunk)
        table.add(chunk.method, chunk.variants, chunk.summary)
        progress(1)
    results = gathered.by_method()
    figures = {}
    if plots and variants.valid.any():
        from evcli.outputs.figures import sweep_figures  # matplotlib: only a sweep that draws pays for it

        figures = sweep_figures(variants.table, variants.valid, results)
    write_files(
        staging,
        {
            **figures,
            "sweep.csv": table.text(),
            "sweep.md": sweep_markdown(plan, variants, results, list(figures)),
            "sweep.json": json.dumps(_sweep_meta(plan, variants), indent=2) + "\n",
        },
    )
    return results


def _sweep_meta(plan: SweepPlan, variants: SweepVariants) -> dict:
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
        "variants": variants.count,
        "valid": int(variants.valid.sum()),
    }


def _each_while_the_next_runs(chunks: Iterable[SweepChunk]) -> Iterator[SweepChunk]:
    """The chunks of a sweep, each handed over while the next one simulates in a thread of its
    own: the kernel releases the GIL, so writing one chunk's results (formatting its rows of
    sweep.csv, its traces) overlaps the next chunk's engine call."""
    source = iter(chunks)
    with ThreadPoolExecutor(max_workers=1) as pool:
        pending = pool.submit(next, source, None)
        while (chunk := pending.result()) is not None:
            pending = pool.submit(next, source, None)
            yield chunk


class SweepCsv:
    """sweep.csv, one row per variant: index, validity, varied values, every metric (blank where
    undefined), and the reason of a variant the spec refused. Each chunk's metrics are formatted
    as it arrives (:meth:`add`), the rows put together by :meth:`text`."""

    def __init__(self, variants: SweepVariants):
        self._variants = variants
        self._metrics: dict[str, list[str]] = {}  # per method, its metric names
        self._cells: dict[str, list[str]] = {}  # per method, a line of metric cells per variant

    def add(self, method: str, index: np.ndarray, metrics: dict[str, np.ndarray]) -> None:
        """The metrics of some variants (``index``) with one method."""
        if method not in self._metrics:
            self._metrics[method] = list(metrics)
            self._cells[method] = ["," * (len(metrics) - 1)] * self._variants.count
        lines = _csv_numbers(np.column_stack([metrics[k] for k in self._metrics[method]])).splitlines()
        cells = self._cells[method]
        for i, line in zip(index.tolist(), lines, strict=True):
            cells[i] = line

    def text(self) -> str:
        table, valid = self._variants.table, self._variants.valid
        header = ["variant", "valid", *table, *(f"{m}.{k}" for m, names in self._metrics.items() for k in names)]
        firsts = np.column_stack([np.arange(len(valid)), valid.astype(int), *table.values()])
        problem = {i: _csv_cell(r) for i, r in self._variants.problems}
        methods = list(self._cells.values())
        out = io.StringIO()
        csv.writer(out, lineterminator="\n").writerow([*header, "problem"])
        for i, line in enumerate(_csv_numbers(firsts, integer_columns=2).splitlines()):
            out.write(",".join([line, *(cells[i] for cells in methods), problem.get(i, "")]) + "\n")
        return out.getvalue()


def _csv_numbers(numbers: np.ndarray, integer_columns: int = 0) -> str:
    """Rows of numbers as CSV lines: the first ``integer_columns`` as integers, the rest to 10
    significant digits (rounding below 5e-11 relative; a sweep of 100,000 variants writes 5
    million numbers, and each digit costs formatting time), NaN (undefined) as a blank cell."""
    body = io.StringIO()
    fmt = ["%d"] * integer_columns + ["%.10g"] * (numbers.shape[1] - integer_columns)
    np.savetxt(body, numbers, fmt=fmt, delimiter=",")
    return body.getvalue().replace("nan", "")  # %g writes no other text with "nan" in it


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


def sweep_markdown(plan: SweepPlan, variants: SweepVariants, results: dict, figures=()) -> str:
    table, valid, problems = variants.table, variants.valid, variants.problems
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
        for key in [*KEY_METRICS, *(k for k in J2951_COLUMNS if k in r)]:  # J2951: forward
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
