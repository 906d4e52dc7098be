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
    """summary.md, summary.csv, batch.json and (``plots``) consumption.png of a batch."""
    figures = {}
    if plots:
        from evcli.outputs.figures import batch_figure

        figures["consumption.png"] = batch_figure(documents)
    return {
        **figures,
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
    for name in figures:
        lines += [f"![Consumption by vehicle and cycle]({name})", ""]
    return "\n".join(lines)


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
