"""``evsim diff``: compare two sets of results metric by metric, with tolerances.

Either side may be a run folder (its summary.json), a batch folder (its batch.json) or one of
those files. Two single runs are compared with each other whatever their names; otherwise runs
are matched by <config file stem>/<cycle>. A metric is beyond tolerance when
|new - old| > atol + rtol * |old|; a metric missing (None: not defined) on exactly one side is
beyond tolerance too.
"""

from __future__ import annotations

import difflib
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from tabulate import tabulate

from evcli.errors import DiffInputError, OutputError
from evcli.inputs.resources import printable, read_input
from evcli.outputs.folders import BATCH_SCHEMA, RUN_SCHEMA, SWEEP_SCHEMA, read_result_file

MAX_SWEEP_TABLE_BYTES = 2**31  # a sweep.csv of ten million variants


@dataclass(frozen=True)
class RunRecord:
    key: str
    document: dict

    @property
    def methods(self) -> dict[str, dict]:
        return self.document["methods"]


@dataclass(frozen=True)
class ResultSet:
    source: str
    runs: dict[str, RunRecord]
    single: bool


@dataclass
class Change:
    run: str
    method: str
    metric: str
    old: float | None
    new: float | None
    beyond: bool

    @property
    def absolute(self) -> float | None:
        return None if self.old is None or self.new is None else self.new - self.old

    @property
    def relative_pct(self) -> float | None:
        if self.absolute is None or self.old == 0 or absolute_only(self.metric):
            return None
        return self.absolute / abs(self.old) * 100.0


def absolute_only(metric: str) -> bool:
    """Whether a metric is rounding-level by nature (a residual): compared by absolute tolerance
    only, and never shown as a percentage change."""
    return "residual" in metric


@dataclass
class DiffResult:
    a: ResultSet
    b: ResultSet
    changes: list[Change] = field(default_factory=list)
    only_a: list[str] = field(default_factory=list)
    only_b: list[str] = field(default_factory=list)
    # a metric one side's summaries have and the other's lack (an evsim that added or dropped a
    # figure): metric -> the results ("run (method)") it is missing from
    metrics_only_a: dict[str, list[str]] = field(default_factory=dict)
    metrics_only_b: dict[str, list[str]] = field(default_factory=dict)
    provenance: dict[str, list[str]] = field(default_factory=dict)
    inputs: dict[str, list[tuple[str, object, object]]] = field(default_factory=dict)  # run -> (field, old, new)

    @property
    def beyond(self) -> list[Change]:
        return [c for c in self.changes if c.beyond]

    @property
    def failed(self) -> bool:
        return bool(self.beyond or self.only_a or self.only_b or self.metrics_only_a or self.metrics_only_b)


def _json_integer(text: str) -> int | float:
    """A JSON integer of a summary: an int, or a float where it has more digits than any figure
    evsim writes (a 4,000-digit integer becomes inf, which the comparison then reports)."""
    return int(text) if len(text) <= 18 else float(text)


def _read_json(path: Path) -> dict:
    try:
        text = read_result_file(path)
        data = json.loads(text, parse_int=_json_integer)
    except OutputError as exc:
        raise DiffInputError(str(exc)) from None
    except UnicodeDecodeError as exc:
        raise DiffInputError(f"{path}: cannot read ({exc})") from None
    except ValueError as exc:
        raise DiffInputError(f"{path}: not valid JSON ({exc})") from None
    except RecursionError:
        raise DiffInputError(f"{path}: not an evsim summary (JSON nested too deep)") from None
    if not isinstance(data, dict):
        raise DiffInputError(f"{path}: not an evsim summary (expected a JSON object)")
    return data


def _load_sweep(folder: Path) -> ResultSet:
    """A sweep folder as one run per variant (``variant N``): its figures by method from sweep.csv,
    its varied values as its inputs, the plan's hashes as its provenance."""
    import csv

    meta = _read_json(folder / "sweep.json")
    if meta.get("schema") != SWEEP_SCHEMA:
        raise DiffInputError(f"{folder / 'sweep.json'}: not an evsim sweep (no schema {SWEEP_SCHEMA})")
    try:
        rows = list(csv.DictReader(io.StringIO(read_input(folder / "sweep.csv", MAX_SWEEP_TABLE_BYTES, "sweep table",
                                                          DiffInputError).decode("utf-8"))))  # fmt: skip
    except (UnicodeDecodeError, csv.Error) as exc:
        raise DiffInputError(f"{folder / 'sweep.csv'}: cannot read ({exc})") from None
    varied = list(meta.get("vary", {}))
    runs = {}
    for row in rows:
        methods: dict[str, dict] = {}
        for column, cell in row.items():
            method, _, metric = column.partition(".")
            if method in meta.get("methods", []) and metric:
                methods.setdefault(method, {})[metric] = float(cell) if cell not in ("", None) else None
        document = {
            "vehicle": {"config": meta.get("config", ""), "config_sha256": meta.get("config_sha256")},
            "cycle": {"name": meta.get("cycle", ""), "sha256": meta.get("cycle_sha256")},
            "evsim_version": meta.get("evsim_version"),
            "inputs": {path: float(row[path]) for path in varied},
            "methods": methods,
        }
        key = f"variant {row['variant']}"
        runs[key] = RunRecord(key, document)
    return ResultSet(str(folder), runs, single=False)


def _run_key(document: dict) -> str:
    """A run's name in a diff, config/cycle (control characters escaped: it is printed)."""
    return printable(f"{Path(document['vehicle']['config']).stem}/{document['cycle']['name']}")


def load_results(path_arg: str) -> ResultSet:
    """Read a run folder, a batch folder, or a summary.json / batch.json file."""
    path = Path(path_arg)
    if path.is_dir() and (path / "sweep.json").is_file():
        return _load_sweep(path)
    if path.is_dir():
        for name in ("batch.json", "summary.json"):
            if (path / name).is_file():
                path = path / name
                break
        else:
            raise DiffInputError(f"{path_arg}: holds no evsim results (no summary.json, batch.json or sweep.json)")
    elif not path.exists():
        raise DiffInputError(f"{path_arg}: not found")
    data = _read_json(path)
    schema = data.get("schema")
    if schema == RUN_SCHEMA:
        documents, single = [data], True
    elif schema == BATCH_SCHEMA:
        documents, single = data.get("runs", []), False
    elif isinstance(schema, str) and schema.startswith(("evsim.run/", "evsim.batch/")):
        raise DiffInputError(f"{path}: schema {schema} is not one this evsim reads ({RUN_SCHEMA}, {BATCH_SCHEMA})")
    else:
        raise DiffInputError(f"{path}: not an evsim summary (no schema {RUN_SCHEMA} or {BATCH_SCHEMA})")
    try:
        runs = {_run_key(d): RunRecord(_run_key(d), d) for d in documents}
        for record in runs.values():
            _check_document(path, record)
    except (KeyError, TypeError, AttributeError) as exc:
        raise DiffInputError(f"{path}: malformed evsim summary (missing or wrong {exc})") from None
    return ResultSet(str(path_arg), runs, single)


def _check_document(path: Path, record: RunRecord) -> None:
    """Every part of a summary the diff reads is there and of its type: each method a mapping of
    metric names to numbers (or null)."""
    document = record.document
    for part in ("vehicle", "cycle"):
        if not isinstance(document.get(part), dict):
            raise DiffInputError(f"{path}: {record.key}: malformed evsim summary ('{part}' missing)")
    if not isinstance(document["vehicle"].get("config_sha256"), str | None) or "sha256" not in document["cycle"]:
        raise DiffInputError(f"{path}: {record.key}: malformed evsim summary (a hash is missing)")
    if not isinstance(document.get("inputs", {}), dict):
        raise DiffInputError(f"{path}: {record.key}: malformed evsim summary ('inputs' is not a mapping)")
    methods = document.get("methods")
    if not isinstance(methods, dict) or not methods:
        raise DiffInputError(f"{path}: {record.key}: malformed evsim summary ('methods' missing)")
    for method, metrics in methods.items():
        if not isinstance(metrics, dict):
            raise DiffInputError(f"{path}: {record.key} ({printable(method)}): malformed evsim summary (not a mapping)")
        for metric, value in metrics.items():
            if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
                raise DiffInputError(
                    f"{path}: {record.key} ({printable(method)}): {printable(metric)}: expected a number or null "
                    f"(got {value!r:.40})"
                )


def _defined(value) -> bool:
    return value is not None and math.isfinite(value)


def _undefined(value) -> bool:
    """Not defined: null, or NaN (an infinity is a value, if an absurd one)."""
    return value is None or math.isnan(value)


def _beyond(metric: str, old, new, rtol: float, atol: float) -> bool:
    """Whether a change is beyond tolerance. Only pairs that differ come here (equal ones, NaN
    beside NaN included, are no change): one that is not a finite number on both sides always is."""
    if not (_defined(old) and _defined(new)):
        return True
    return abs(new - old) > atol + (0.0 if absolute_only(metric) else rtol * abs(old))


def json_number(value):
    """A figure for JSON: NaN and infinities (not JSON) as null."""
    return value if _defined(value) else None


def _input_changes(a: dict, b: dict) -> list[tuple[str, object, object]]:
    """The resolved config fields that differ between two runs (older results carry none)."""
    old, new = a.get("inputs"), b.get("inputs")
    if not old or not new:
        return []
    return [(path, old.get(path), new.get(path)) for path in {**old, **new} if old.get(path) != new.get(path)]


def _provenance(a: dict, b: dict) -> list[str]:
    notes = []
    if a["vehicle"]["config_sha256"] != b["vehicle"]["config_sha256"]:
        notes.append("config changed")
    if a["cycle"]["sha256"] != b["cycle"]["sha256"]:
        notes.append("cycle changed")
    if a.get("evsim_version") != b.get("evsim_version"):
        notes.append(f"evsim version changed ({a.get('evsim_version')} -> {b.get('evsim_version')})")
    return notes


def diff_results(a: ResultSet, b: ResultSet, rtol: float, atol: float, metrics: list[str] | None = None) -> DiffResult:
    """Compare two result sets; raises DiffInputError when their schemas do not match."""
    result = DiffResult(a, b)
    if a.single and b.single:
        (ka, ra), (kb, rb) = next(iter(a.runs.items())), next(iter(b.runs.items()))
        pairs = [(ka if ka == kb else f"{ka} vs {kb}", ra, rb)]
    else:
        pairs = [(k, a.runs[k], b.runs[k]) for k in a.runs if k in b.runs]
        result.only_a = [k for k in a.runs if k not in b.runs]
        result.only_b = [k for k in b.runs if k not in a.runs]
    known = set()
    for key, ra, rb in pairs:
        for method in sorted(set(ra.methods) | set(rb.methods)):
            if method not in ra.methods or method not in rb.methods:
                side = result.only_b if method not in ra.methods else result.only_a
                side.append(f"{key} ({method})")
                continue
            ma, mb = ra.methods[method], rb.methods[method]
            for metric in ma.keys() - mb.keys():
                result.metrics_only_a.setdefault(metric, []).append(f"{key} ({method})")
            for metric in mb.keys() - ma.keys():
                result.metrics_only_b.setdefault(metric, []).append(f"{key} ({method})")
            known |= set(ma) | set(mb)
            for metric in metrics or list(ma):
                if metric not in ma or metric not in mb:
                    continue
                old, new = ma[metric], mb[metric]
                if old == new or (_undefined(old) and _undefined(new)):
                    continue
                result.changes.append(Change(key, method, metric, old, new, _beyond(metric, old, new, rtol, atol)))
        notes = _provenance(ra.document, rb.document)
        if notes:
            result.provenance[key] = notes
        inputs = _input_changes(ra.document, rb.document)
        if inputs:
            result.inputs[key] = inputs
    for metric in metrics or []:
        if known and metric not in known:
            close = difflib.get_close_matches(metric, sorted(known), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise DiffInputError(f"--metric {metric}: no such metric{hint}")
    return result


def _number(value) -> str:
    return "n/a" if value is None else f"{value:.6g}"


def diff_markdown(result: DiffResult, rtol: float, atol: float) -> str:
    lines = [
        f"# evsim diff: {result.a.source} -> {result.b.source}",
        "",
        f"Tolerance: rtol {rtol:g}, atol {atol:g}.",
        "",
    ]
    for key, notes in result.provenance.items():
        lines.append(f"- {key}: {', '.join(notes)}")
    if result.provenance:
        lines.append("")
    if result.inputs:
        rows = [[key, f"`{path}`", old, new] for key, changes in result.inputs.items() for path, old, new in changes]
        lines += [
            "Inputs that differ:",
            "",
            tabulate(rows, headers=["run", "field", "old", "new"], tablefmt="github"),
            "",
        ]
    if result.changes:
        rows = [
            [
                c.run,
                c.method,
                c.metric,
                _number(c.old),
                _number(c.new),
                _number(c.absolute),
                "n/a" if c.relative_pct is None else f"{c.relative_pct:+.4g}",
                "BEYOND" if c.beyond else "",
            ]
            for c in result.changes
        ]
        headers = ["run", "method", "metric", "old", "new", "change", "change %", "tolerance"]
        lines += [tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True), ""]
    for label, runs in (("Only in " + result.a.source, result.only_a), ("Only in " + result.b.source, result.only_b)):
        if runs:
            lines += [f"{label}: {', '.join(runs)}", ""]
    for source, one_sided in ((result.a.source, result.metrics_only_a), (result.b.source, result.metrics_only_b)):
        if one_sided:
            listed = ", ".join(f"{metric} ({len(runs)} result{'s' if len(runs) != 1 else ''})"
                               for metric, runs in sorted(one_sided.items()))  # fmt: skip
            lines += [f"Metrics only in {source}: {listed}", ""]
    one_sided_metrics = len(result.metrics_only_a) + len(result.metrics_only_b)
    if not result.changes and not result.only_a and not result.only_b and not one_sided_metrics:
        lines.append("No changes.")
    else:
        lines.append(
            f"{len(result.changes)} metric{'s' if len(result.changes) != 1 else ''} changed, "
            f"{len(result.beyond)} beyond tolerance; {len(result.only_a) + len(result.only_b)} run(s) on one side only"
            + (f"; {one_sided_metrics} metric(s) on one side only (regenerate the older results)." if one_sided_metrics
               else ".")
        )  # fmt: skip
    return "\n".join(lines) + "\n"


def diff_json(result: DiffResult, rtol: float, atol: float) -> str:
    return (
        json.dumps(
            {
                "a": result.a.source,
                "b": result.b.source,
                "rtol": rtol,
                "atol": atol,
                "failed": result.failed,
                "provenance": result.provenance,
                "input_changes": {
                    key: [{"field": path, "old": old, "new": new} for path, old, new in changes]
                    for key, changes in result.inputs.items()
                },
                "only_a": result.only_a,
                "only_b": result.only_b,
                "metrics_only_a": result.metrics_only_a,
                "metrics_only_b": result.metrics_only_b,
                "changes": [
                    {
                        "run": c.run,
                        "method": c.method,
                        "metric": c.metric,
                        "old": json_number(c.old),
                        "new": json_number(c.new),
                        "change": json_number(c.absolute),
                        "change_pct": json_number(c.relative_pct),
                        "beyond_tolerance": c.beyond,
                    }
                    for c in result.changes
                ],
            },
            indent=2,
            allow_nan=False,
        )
        + "\n"
    )
