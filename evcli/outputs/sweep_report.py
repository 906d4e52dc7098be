"""A sweep's files: its table, sweep.csv or sweep.parquet (a row per variant, written part by
part as the results arrive), sweep.md (spread, best and worst, sensitivity over the valid
results, gathered in the same pass), sweep.json, the figures, and each variant's trace when
kept. Memory holds a part or two and the statistics, never the whole table."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tabulate import tabulate

from evcli import __version__
from evcli.engine.validity import REASONS, invalid_because
from evcli.errors import SweepError
from evcli.inputs.resources import printable
from evcli.outputs.folders import SWEEP_SCHEMA, write_files
from evcli.outputs.run_report import csv_numbers, trace_csv
from evcli.studies.sweep import J2951_COLUMNS, KEY_METRICS, SweepPart, SweepPlan, SweepVariants


def write_sweep(
    staging: Path,
    plan: SweepPlan,
    variants: SweepVariants,
    parts: Iterable[SweepPart],
    plots: bool = True,
    progress: Callable[[int], None] = lambda done: None,
    table_format: str = "csv",
) -> SweepStatistics:
    """Write a sweep into ``staging`` as its parts arrive, in order: each part's rows of the table
    (``table_format`` "csv": sweep.csv, or "parquet": sweep.parquet), its kept traces into
    traces/, and its figures into the statistics; then sweep.md, sweep.json and the figures.
    Memory holds a part or two, the statistics and their sample: not the table. Returns the
    statistics."""
    statistics = SweepStatistics(plan, variants)
    with open_table(staging, variants, table_format) as table:
        for part in _each_while_the_next_runs(parts):
            if part.traces is not None:
                folder = staging / "traces"
                folder.mkdir(exist_ok=True)
                for method, traces in part.traces.items():
                    for variant, trace in traces.items():
                        (folder / f"{method}-{variant}.csv").write_text(trace_csv(trace))
            table.add(part)
            statistics.add(part)
            progress(1)
    figures = {}
    if plots and statistics.sample_size:
        from evcli.outputs.figures import sweep_figures  # matplotlib: only a sweep that draws pays for it

        figures = sweep_figures(*statistics.sample(), total_valid=int(variants.valid.sum()))
    write_files(
        staging,
        {
            **figures,
            "sweep.md": sweep_markdown(plan, variants, statistics, list(figures), table.name),
            "sweep.json": json.dumps(_sweep_meta(plan, variants, table.name), indent=2) + "\n",
        },
    )
    return statistics


def _sweep_meta(plan: SweepPlan, variants: SweepVariants, table_name: str) -> dict:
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
        "table": table_name,
    }


def _each_while_the_next_runs(parts: Iterable[SweepPart]) -> Iterator[SweepPart]:
    """The parts of a sweep, each handed over while the next one simulates in a thread of its
    own: the kernel releases the GIL (and a cluster's wait does not hold it), so writing one
    part's results (formatting its rows, its traces) overlaps the next part's simulation."""
    source = iter(parts)
    with ThreadPoolExecutor(max_workers=1) as pool:
        pending = pool.submit(next, source, None)
        while (part := pending.result()) is not None:
            pending = pool.submit(next, source, None)
            yield part


PARQUET_FROM_VARIANTS = 100_000  # --format auto: sweep.csv below this many variants, sweep.parquet from it
TABLE_FORMATS = ("csv", "parquet")
PARQUET_INSTALL_HINT = "pip install -e '.[parquet]' (pyarrow), or --format csv"


def table_format_for(requested: str, variant_count: int) -> str:
    """The table a sweep writes: ``requested`` csv or parquet, or for "auto" csv below
    PARQUET_FROM_VARIANTS variants and parquet from it; parquet needs pyarrow (a SweepError
    saying how to get it, before anything runs)."""
    chosen = requested if requested != "auto" else ("parquet" if variant_count >= PARQUET_FROM_VARIANTS else "csv")
    if chosen == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            why = "" if requested == "parquet" else f" (auto, for {variant_count:,} variants)"
            raise SweepError(
                f"--format parquet{why} needs pyarrow, which is not installed: {PARQUET_INSTALL_HINT}"
            ) from None
    return chosen


class SweepTable:
    """The sweep's table, one row per variant in order: index, validity of its config, varied
    values, every metric of each method (blank where undefined) and the reason of a variant the
    spec refused; written part by part as the parts arrive. The metric columns are known from
    the first part with a simulated variant; parts before it (none of their variants valid) wait
    for it. Subclasses write the rows: :class:`CsvTable`, :class:`ParquetTable`."""

    name = ""

    def __init__(self, staging: Path, variants: SweepVariants):
        self._staging = staging
        self._variants = variants
        self._problems = dict(variants.problems)
        self._metrics: dict[str, list[str]] | None = None  # per method, its metric names
        self._waiting: list[SweepPart] = []

    def add(self, part: SweepPart) -> None:
        if self._metrics is None:
            if not part.summaries:
                self._waiting.append(part)
                return
            self._metrics = {method: list(summary) for method, summary in part.summaries.items()}
            self.start(self.columns())
            for waiting in self._waiting:
                self.write(waiting)
            self._waiting = []
        self.write(part)

    def finish(self) -> None:
        if self._metrics is None:  # no variant was simulated: the table has no metric columns
            self._metrics = {}
            self.start(self.columns())
            for waiting in self._waiting:
                self.write(waiting)
        self.end()

    def columns(self) -> list[str]:
        return ["variant", "valid", *self._variants.table,
                *(f"{m}.{k}" for m, names in self._metrics.items() for k in names), "problem"]  # fmt: skip

    def numbers(self, part: SweepPart) -> np.ndarray:
        """The part's numeric columns (every column but the problem), a row a variant."""
        index = part.variants
        blank = np.full(part.count, np.nan)
        metrics = [part.summaries[m][k] if m in part.summaries else blank
                   for m, names in self._metrics.items() for k in names]  # fmt: skip
        varied = [values[index] for values in self._variants.table.values()]
        return np.column_stack([index, self._variants.valid[index].astype(int), *varied, *metrics])

    def problems(self, part: SweepPart) -> list[str | None]:
        return [self._problems.get(int(i)) for i in part.variants]

    def start(self, columns: list[str]) -> None:
        raise NotImplementedError

    def write(self, part: SweepPart) -> None:
        raise NotImplementedError

    def end(self) -> None:
        raise NotImplementedError

    def abandon(self) -> None:
        """Close what was opened, unfinished (the staging folder goes whole)."""
        raise NotImplementedError


class CsvTable(SweepTable):
    """sweep.csv: numbers to 10 significant digits, a blank for NaN, the reason quoted where it
    needs to be."""

    name = "sweep.csv"

    def start(self, columns: list[str]) -> None:
        self._file = open(self._staging / self.name, "w", encoding="utf-8", newline="\n")  # noqa: SIM115
        csv.writer(self._file, lineterminator="\n").writerow(columns)

    def write(self, part: SweepPart) -> None:
        lines = _csv_numbers(self.numbers(part), integer_columns=2).splitlines()
        self._file.write("".join(f"{line},{_csv_cell(p) if p else ''}\n"
                                 for line, p in zip(lines, self.problems(part), strict=True)))  # fmt: skip

    def end(self) -> None:
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()

    def abandon(self) -> None:
        if getattr(self, "_file", None) is not None and not self._file.closed:
            self._file.close()


class ParquetTable(SweepTable):
    """sweep.parquet (pyarrow): a row group a part; ``variant`` and ``valid`` integers, the values
    and metrics float64 in full (NaN where undefined), ``problem`` a string (null where none)."""

    name = "sweep.parquet"

    def start(self, columns: list[str]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        types = [pa.int64(), pa.int64(), *[pa.float64()] * (len(columns) - 3), pa.string()]
        self._schema = pa.schema(list(zip(columns, types, strict=True)))
        self._writer = pq.ParquetWriter(self._staging / self.name, self._schema)

    def write(self, part: SweepPart) -> None:
        import pyarrow as pa

        numbers = self.numbers(part)
        arrays = [pa.array(numbers[:, 0].astype(np.int64)), pa.array(numbers[:, 1].astype(np.int64)),
                  *(pa.array(numbers[:, j]) for j in range(2, numbers.shape[1])),
                  pa.array(self.problems(part), type=pa.string())]  # fmt: skip
        self._writer.write_table(pa.Table.from_arrays(arrays, schema=self._schema))

    def end(self) -> None:
        self._writer.close()

    def abandon(self) -> None:
        if getattr(self, "_writer", None) is not None:
            self._writer.close()


@contextmanager
def open_table(staging: Path, variants: SweepVariants, table_format: str) -> Iterator[SweepTable]:
    """The sweep's table in ``staging``, finished when the block ends (closed, unfinished, if it
    raises: the staging folder is then removed whole)."""
    table = {"csv": CsvTable, "parquet": ParquetTable}[table_format](staging, variants)
    try:
        yield table
    except BaseException:
        table.abandon()
        raise
    table.finish()


def _csv_numbers(numbers: np.ndarray, integer_columns: int = 0) -> str:
    """Rows of numbers as CSV lines: the first ``integer_columns`` as integers, the rest to 10
    significant digits (rounding below 5e-11 relative; a sweep of 100,000 variants writes 5
    million numbers, and each digit costs formatting time), NaN (undefined) as a blank cell."""
    return csv_numbers(numbers, ["%d"] * integer_columns + ["%.10g"] * (numbers.shape[1] - integer_columns))


def _csv_cell(text: str) -> str:
    """``text`` as one CSV cell, quoted where it needs to be."""
    cell = io.StringIO()
    csv.writer(cell, lineterminator="").writerow([text])
    return cell.getvalue()


SAMPLE_SIZE = 100_000  # variants whose figures are kept for the median and the figures
SENSITIVITY_OF = ("consumption_kwh_per_100km", "range_km")


@dataclass
class _Moments:
    """Count, means and co-moments of (x, y) pairs, merged part by part (the pairwise update of
    Chan, Golub and LeVeque: the figures of the whole, to rounding, whatever the parts' sizes,
    and the same numbers every time the parts come in the same order), with x's range."""

    n: int = 0
    mean_x: float = 0.0
    mean_y: float = 0.0
    cxx: float = 0.0
    cxy: float = 0.0
    cyy: float = 0.0
    min_x: float = math.inf
    max_x: float = -math.inf

    def add(self, x: np.ndarray, y: np.ndarray) -> None:
        if not len(x):
            return
        n_b, mx_b, my_b = len(x), float(np.mean(x)), float(np.mean(y))
        dx_b, dy_b = x - mx_b, y - my_b
        n = self.n + n_b
        dx, dy = mx_b - self.mean_x, my_b - self.mean_y
        share = self.n * n_b / n
        self.cxx += float(dx_b @ dx_b) + dx * dx * share
        self.cxy += float(dx_b @ dy_b) + dx * dy * share
        self.cyy += float(dy_b @ dy_b) + dy * dy * share
        self.mean_x += dx * n_b / n
        self.mean_y += dy * n_b / n
        self.n = n
        self.min_x, self.max_x = min(self.min_x, float(x.min())), max(self.max_x, float(x.max()))

    @property
    def std_y(self) -> float:
        return math.sqrt(self.cyy / self.n) if self.n else float("nan")

    def sensitivity(self) -> tuple[float, float]:
        """(slope dy/dx of the least-squares line, elasticity at the means: slope * mean x / mean
        y); NaN for fewer than two points or an x that does not vary."""
        if self.n < 2 or self.max_x == self.min_x:
            return float("nan"), float("nan")
        slope = self.cxy / self.cxx
        if abs(slope * (self.max_x - self.min_x)) <= 1e-12 * abs(self.mean_y):  # no effect: what is left is rounding
            slope = 0.0
        return slope, slope * self.mean_x / self.mean_y if self.mean_y else float("nan")


class SweepStatistics:
    """What sweep.md and the figures say of a sweep, gathered in one pass over its parts in
    order, without the table: per method, how many variants were simulated and why results are
    not valid; over every valid result, each key metric's count, min, max and standard deviation,
    the best and worst consumption, and each varied value's least-squares sensitivity of
    consumption and range (from merged co-moments); and every figure of a sample of at most
    SAMPLE_SIZE variants with a valid config (every one of a smaller sweep, a seeded draw of a
    larger one), which the median and the figures come from."""

    def __init__(self, plan: SweepPlan, variants: SweepVariants):
        self._variants = variants
        self.methods = list(plan.methods)
        sample = np.flatnonzero(variants.valid)
        if len(sample) > SAMPLE_SIZE:
            sample = np.sort(np.random.default_rng(0).choice(sample, SAMPLE_SIZE, replace=False))
        self.sample_index = sample
        self._in_sample = np.zeros(variants.count, dtype=bool)
        self._in_sample[sample] = True
        self.simulated = dict.fromkeys(self.methods, 0)
        self.valid_results = dict.fromkeys(self.methods, 0)
        self.reasons: dict[str, dict[str, int]] = {m: dict.fromkeys(REASONS, 0) for m in self.methods}
        self.metrics: dict[str, dict[str, _Moments]] = {m: {} for m in self.methods}
        self.extremes: dict[str, list] = {m: [None, None] for m in self.methods}  # (consumption, variant, range)
        self.slopes: dict[str, dict[tuple[str, str], _Moments]] = {m: {} for m in self.methods}
        self._sampled: dict[str, list[dict[str, np.ndarray]]] = {m: [] for m in self.methods}

    @property
    def sample_size(self) -> int:
        return len(self.sample_index)

    def has_results(self, method: str) -> bool:
        """Whether any variant was simulated with ``method``."""
        return self.simulated[method] > 0

    def add(self, part: SweepPart) -> None:
        index = part.variants
        configured = self._variants.valid[index]
        for method, summary in part.summaries.items():
            simulated = {key: values[configured] for key, values in summary.items()}
            self.simulated[method] += int(configured.sum())
            self.valid_results[method] += int(np.sum(simulated["valid"] == 1.0))
            for name, mask in invalid_because(method, simulated).items():
                self.reasons[method][name] += int(np.sum(mask))
            usable = configured & (summary["valid"] == 1.0)
            for key in [*KEY_METRICS, *(k for k in J2951_COLUMNS if k in summary)]:
                values = summary[key][usable]
                values = values[np.isfinite(values)]
                self.metrics[method].setdefault(key, _Moments()).add(values, values)  # x = y: range, spread
            consumption = summary["consumption_kwh_per_100km"][usable]
            self._add_extremes(method, index[usable], consumption, summary["range_km"][usable])
            for path, values in self._variants.table.items():
                x = values[index][usable]
                for key in SENSITIVITY_OF:
                    y = summary[key][usable]
                    ok = np.isfinite(y)
                    self.slopes[method].setdefault((path, key), _Moments()).add(x[ok], y[ok])
            in_sample = self._in_sample[index]
            self._sampled[method].append({key: values[in_sample] for key, values in summary.items()})

    def _add_extremes(self, method: str, index: np.ndarray, consumption: np.ndarray, range_km: np.ndarray) -> None:
        """The lowest and the highest consumption so far (the first variant of equals)."""
        finite = np.isfinite(consumption)
        index, consumption, range_km = index[finite], consumption[finite], range_km[finite]
        if not len(index):
            return
        best, worst = self.extremes[method]
        low, high = int(np.argmin(consumption)), int(np.argmax(consumption))
        if best is None or consumption[low] < best[0]:
            self.extremes[method][0] = (float(consumption[low]), int(index[low]), float(range_km[low]))
        if worst is None or consumption[high] > worst[0]:
            self.extremes[method][1] = (float(consumption[high]), int(index[high]), float(range_km[high]))

    def sample_of(self, method: str) -> dict[str, np.ndarray]:
        """Every figure of ``method`` for the sampled variants, in the order of ``sample_index``
        (the parts' pieces put together once, when first asked for after the last part)."""
        parts = self._sampled[method]
        if len(parts) > 1:
            self._sampled[method] = parts = [{key: np.concatenate([p[key] for p in parts]) for key in parts[0]}]
        return parts[0] if parts else {}

    def median(self, method: str, key: str) -> float:
        """The median of ``key`` over the sample's valid results."""
        sample = self.sample_of(method)
        values = sample[key][(sample["valid"] == 1.0) & np.isfinite(sample[key])]
        return float(np.median(values)) if len(values) else float("nan")

    def sample(self) -> tuple[dict, np.ndarray, dict]:
        """(varied values, valid config, per method every figure) of the sampled variants: what
        the figures are drawn from."""
        table = {path: values[self.sample_index] for path, values in self._variants.table.items()}
        results = {m: self.sample_of(m) for m in self.methods if self.has_results(m)}
        return table, np.ones(self.sample_size, dtype=bool), results


def _fmt(value: float, digits: int = 4) -> str:
    return "n/a" if not np.isfinite(value) else f"{value:.{digits}g}"


def _exclusions(method: str, statistics: SweepStatistics) -> str:
    """'N of M simulated variants are valid results; k reached the SOC floor, ...'."""
    left_out = [f"{count} {REASONS[name]}" for name, count in statistics.reasons[method].items() if count]
    text = (f"{statistics.valid_results[method]} of {statistics.simulated[method]} simulated variants are valid "
            f"{method} results")  # fmt: skip
    return text + (f"; left out of the statistics and figures: {', '.join(left_out)}." if left_out else ".")


def sweep_markdown(plan: SweepPlan, variants: SweepVariants, statistics: SweepStatistics, figures=(),
                   table_name: str = "sweep.csv") -> str:  # fmt: skip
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
    if statistics.sample_size < int(valid.sum()):
        lines += [
            f"The medians and the figures are those of a seeded sample of {statistics.sample_size:,} of the "
            f"{int(valid.sum()):,} variants with a valid config; every other figure is over all of them "
            f"(every variant's figures: {table_name}).",
            "",
        ]
    for method in plan.methods:
        if not statistics.has_results(method):  # no variant had a valid config: nothing was simulated
            lines += [f"No {method} variant was simulated: every one has an invalid config (below).", ""]
            continue
        lines += [_exclusions(method, statistics), ""]
        rows = []
        for key, moments in statistics.metrics[method].items():
            if moments.n:
                rows.append([key, _fmt(moments.min_x), _fmt(statistics.median(method, key)), _fmt(moments.max_x),
                             _fmt(moments.std_y)])  # fmt: skip
        lines += [
            f"## {method}: spread over the valid results",
            "",
            tabulate(rows, headers=["metric", "min", "median", "max", "std"], tablefmt="github", disable_numparse=True),
            "",
        ]
        best, worst = statistics.extremes[method]
        picks = [(label, pick) for label, pick in (("best", best), ("worst", worst)) if pick]
        if picks:
            rows = [
                [label, i, *(f"{table[p][i]:g}" for p in table), _fmt(consumption), _fmt(range_km)]
                for label, (consumption, i, range_km) in picks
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
            s_c, e_c = statistics.slopes[method][(path, "consumption_kwh_per_100km")].sensitivity()
            s_r, e_r = statistics.slopes[method][(path, "range_km")].sensitivity()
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
            lines.append(f"- ... and {len(problems) - 50} more (all in {table_name})")
        lines.append("")
    if figures:
        from evcli.outputs.figures import axis_label

        for name, path in zip(figures, table, strict=True):  # one figure a varied parameter, in its order
            lines += [f"![Consumption and range against {axis_label(path)}]({name})", ""]
    return "\n".join(lines)
