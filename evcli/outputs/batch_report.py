"""A batch's files: each run's folder (what ``evsim run`` writes), written by a pool of worker
processes while the next runs simulate, and summary.md, summary.csv, batch.json (every run's
summary: the file ``evsim diff`` and the CI baseline read) and consumption.png."""

from __future__ import annotations

import csv
import io
import json
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

from tabulate import tabulate

from evcli import __version__, interrupts
from evcli.engine.drive_quality import J2951_RATINGS
from evcli.outputs.folders import BATCH_SCHEMA, write_files
from evcli.outputs.run_report import run_folder_files, summary_document
from evcli.studies.batch import PlannedRun
from evcli.studies.run import RunOutcome

# (summary key, column title, decimals) of summary.md
TABLE_COLUMNS = [
    ("distance_km", "km", 3),
    ("consumption_kwh_per_100km", "kWh/100 km", 3),
    ("soc_drop_pct", "SOC drop %", 3),
    ("regen_efficiency_pct", "regen eff. %", 1),
    ("motor_loss_kwh", "motor kWh", 4),
    ("inverter_loss_kwh", "inverter kWh", 4),
    ("transmission_loss_kwh", "gearbox kWh", 4),
    ("battery_loss_kwh", "battery kWh", 4),
    ("friction_brake_kwh", "friction kWh", 4),
    ("aux_energy_kwh", "aux kWh", 4),
]


def write_batch(
    staging: Path,
    plans: Sequence[PlannedRun],
    runs: Iterable[tuple[PlannedRun, RunOutcome]],
    plots: bool = True,
    jobs: int = 1,
    progress: Callable[[int], None] = lambda done: None,
) -> list[dict]:
    """Write each run's folder into ``staging`` (``jobs`` > 1: in that many worker processes,
    at most two runs a worker waiting, so memory stays bounded) and return the runs' summary
    documents in the order of ``plans``. The batch's own files are :func:`batch_files`'s."""
    written = _written_here(staging, runs, plots) if jobs <= 1 else _written_in_pool(staging, runs, plots, jobs)
    documents = []
    for document in written:
        documents.append(document)
        progress(1)
    order = {plan.folder: i for i, plan in enumerate(plans)}
    return sorted(documents, key=lambda d: order[d["folder"]])


def _written_here(staging: Path, runs, plots: bool) -> Iterator[dict]:
    for plan, outcome in runs:
        yield _write_run(staging, plan, outcome, plots)


def _written_in_pool(staging: Path, runs, plots: bool, jobs: int) -> Iterator[dict]:
    with ProcessPoolExecutor(max_workers=jobs, initializer=interrupts.worker_signals) as pool:
        pending: deque[Future] = deque()
        for plan, outcome in runs:
            if len(pending) >= 2 * jobs:
                yield pending.popleft().result()
            with interrupts.held():  # a submission may fork a worker: an interrupt waits for it
                pending.append(pool.submit(_write_run, staging, plan, outcome, plots))
        while pending:
            yield pending.popleft().result()


def _write_run(staging: Path, plan: PlannedRun, outcome: RunOutcome, plots: bool) -> dict:
    """One run's folder in ``staging``; its summary document, which batch.json holds."""
    folder = staging / plan.folder
    folder.mkdir()
    write_files(folder, run_folder_files(outcome, plots))
    return {"folder": plan.folder, **summary_document(outcome)}


def batch_files(documents: list[dict], plots: bool = True) -> dict[str, str | bytes]:
    """summary.md, summary.csv, batch.json and (``plots``) consumption.png of a batch; with logged
    drives among its cycles, measured.csv and (``plots``) measured_error.png too."""
    figures = {}
    measured = [d for d in documents if d.get("measured")]
    if plots:
        from evcli.outputs.figures import batch_figure, measured_error_figure

        figures["consumption.png"] = batch_figure(documents)
        if measured:
            figures["measured_error.png"] = measured_error_figure(measured_rows(measured))
    extra = {"measured.csv": _measured_csv(measured)} if measured else {}
    return {
        **figures,
        **extra,
        "summary.md": _summary_markdown(documents, list(figures)),
        "summary.csv": _summary_csv(documents),
        "batch.json": json.dumps({"schema": BATCH_SCHEMA, "evsim_version": __version__, "runs": documents}, indent=2)
        + "\n",
    }


def _fwd_bwd_pct(document: dict) -> float | None:
    methods = document["methods"]
    if "forward" not in methods or "backward" not in methods:
        return None
    back, fwd = methods["backward"]["net_battery_energy_kwh"], methods["forward"]["net_battery_energy_kwh"]
    return (fwd / back - 1.0) * 100.0 if back else None


def _rating_text(value) -> str:
    return "" if value is None else f"{value:+.2f}"


def summary_table(documents: list[dict]) -> str:
    """The batch's one table (markdown): a row per run and method."""
    headers = ["vehicle", "cycle", "method", *(title for _, title, _ in TABLE_COLUMNS), "fwd-bwd net %",
               "J2951 EER %", "J2951 IWR %", "valid"]  # fmt: skip
    rows = []
    for d in documents:
        difference = _fwd_bwd_pct(d)
        for method, m in d["methods"].items():
            cells = ["n/a" if m[key] is None else f"{m[key]:.{dec}f}" for key, _, dec in TABLE_COLUMNS]
            rows.append(
                [
                    d["vehicle"]["name"],
                    d["cycle"]["name"],
                    method,
                    *cells,
                    "n/a" if difference is None else f"{difference:+.2f}",
                    *(_rating_text(_j2951(d, method).get(k)) for k in ("eer_pct", "iwr_pct")),
                    "yes" if d["validity"][method]["valid"] else "no",
                ]
            )
    return tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True)


def _summary_markdown(documents: list[dict], figures: list[str] = ()) -> str:
    table = summary_table(documents)
    invalid = [f"- `{d['folder']}`: {p}" for d in documents for p in d["problems"]]
    lines = [
        f"# evsim batch: {len(documents)} runs",
        "",
        f"evsim {__version__}. Each run's folder has its report.md.",
        "",
        table,
        "",
    ]
    if invalid:
        lines += ["## Not valid cycle results", "", *invalid, ""]
    if "consumption.png" in figures:
        lines += ["![Consumption by vehicle and cycle](consumption.png)", ""]
    measured = [d for d in documents if d.get("measured")]
    if measured:
        lines += _measured_markdown(measured_rows(measured))
        if "measured_error.png" in figures:
            lines += [
                "![Simulated against measured terminal energy, by the drive's mean speed](measured_error.png)",
                "",
            ]
    return "\n".join(lines)


def drive_category(name: str) -> str:
    """A logged drive's category: its name without the trailing number (TU Munich's ``TripB05``:
    ``TripB``, the dataset's winter trips), or the name itself."""
    stripped = name.rstrip("0123456789").rstrip("-_ ")
    return stripped or name


# measured.csv's columns: (key of measured_rows, title in summary.md, decimals)
MEASURED_COLUMNS = [
    ("distance_km", "km", 2), ("mean_speed_kmh", "mean km/h", 1), ("ambient_c", "ambient C", 1),
    ("measured_kwh", "measured kWh", 3),
]  # fmt: skip


def measured_rows(documents: list[dict]) -> list[dict]:
    """A row per logged drive and config: distance, mean speed, ambient temperature, the measured
    terminal energy, and each method's with its error."""
    rows = []
    for d in documents:
        m = d["measured"]
        row = {"folder": d["folder"], "vehicle": d["vehicle"]["name"], "drive": d["cycle"]["name"],
               "category": drive_category(d["cycle"]["name"]), "distance_km": m["distance_km"],
               "mean_speed_kmh": m["mean_speed_kmh"], "ambient_c": m["ambient_c"],
               "measured_kwh": m["terminal_energy_kwh"]}  # fmt: skip
        for method, figures in m["methods"].items():
            row[f"{method}_kwh"] = figures["terminal_energy_kwh"]
            row[f"{method}_error_pct"] = figures["difference_pct"]
        rows.append(row)
    return rows


def _methods_of(rows: list[dict]) -> list[str]:
    return [key[: -len("_error_pct")] for key in rows[0] if key.endswith("_error_pct")]


def _measured_markdown(rows: list[dict]) -> list[str]:
    """The table of each drive and the totals by category (the energies summed, then compared)."""
    methods = _methods_of(rows)

    def cells(row):
        return [
            *("n/a" if row[k] is None else f"{row[k]:.{dec}f}" for k, _, dec in MEASURED_COLUMNS),
            *(x for m in methods for x in (f"{row[f'{m}_kwh']:.3f}", _percent(row[f"{m}_error_pct"]))),
        ]

    headers = [
        *(title for _, title, _ in MEASURED_COLUMNS),
        *(x for m in methods for x in (f"{m} kWh", f"{m} error %")),
    ]
    table = [[r["vehicle"], r["drive"], *cells(r)] for r in rows]
    totals = []
    for (vehicle, category), group in _by_category(rows).items():
        total = {k: sum(r[k] for r in group) for k in ("distance_km", "measured_kwh", *(f"{m}_kwh" for m in methods))}
        hours = sum(r["distance_km"] / r["mean_speed_kmh"] for r in group if r["mean_speed_kmh"])
        ambient = [r["ambient_c"] for r in group if r["ambient_c"] is not None]
        total["mean_speed_kmh"] = total["distance_km"] / hours if hours else 0.0
        total["ambient_c"] = sum(ambient) / len(ambient) if ambient else None
        for m in methods:
            total[f"{m}_error_pct"] = (total[f"{m}_kwh"] / total["measured_kwh"] - 1.0) * 100.0 if total[
                "measured_kwh"] else None  # fmt: skip
        totals.append([vehicle, f"{category} ({len(group)} drives)", *cells(total)])
    return [
        "## Measured drives",
        "",
        "Each logged drive's energy at the battery terminals, measured (the log's integral of V I dt) and "
        "simulated; error = simulated / measured - 1. Totals by category (a drive's name without its number) sum "
        "the energies before comparing them; their ambient temperature is the drives' mean.",
        "",
        tabulate(table, headers=["vehicle", "drive", *headers], tablefmt="github", disable_numparse=True),
        "",
        tabulate(totals, headers=["vehicle", "category", *headers], tablefmt="github", disable_numparse=True),
        "",
    ]


def _percent(value) -> str:
    return "n/a" if value is None else f"{value:+.1f}"


def _by_category(rows: list[dict]) -> dict[tuple[str, str], list[dict]]:
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["vehicle"], row["category"]), []).append(row)
    return groups


def _measured_csv(documents: list[dict]) -> str:
    rows = measured_rows(documents)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(list(rows[0]))
    for row in rows:
        writer.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in row.values()])
    return buffer.getvalue()


def _j2951(document: dict, method: str) -> dict:
    """A run's J2951 ratings of one method (a forward run's; none for backward)."""
    return document.get("j2951", {}).get(method) or {}


def _summary_csv(documents: list[dict]) -> str:
    metrics = list(documents[0]["methods"][next(iter(documents[0]["methods"]))])
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    ratings = [f"j2951_{key}" for key in J2951_RATINGS]
    writer.writerow(
        ["folder", "vehicle", "config", "cycle", "method", "valid", "fwd_bwd_net_energy_pct", *metrics, *ratings]
    )
    for d in documents:
        difference = _fwd_bwd_pct(d)
        for method, m in d["methods"].items():
            writer.writerow(
                [
                    d["folder"],
                    d["vehicle"]["name"],
                    d["vehicle"]["config"],
                    d["cycle"]["name"],
                    method,
                    d["validity"][method]["valid"],
                    "" if difference is None else repr(difference),
                    *("" if m[k] is None else repr(m[k]) for k in metrics),
                    *("" if _j2951(d, method).get(k) is None else repr(_j2951(d, method)[k]) for k in J2951_RATINGS),
                ]
            )
    return buffer.getvalue()
