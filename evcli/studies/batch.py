"""``evsim batch``: every config over every cycle, validated first, simulated together.

Configs that share a cycle and a time step go through the engines as one batch (the batch
dimension of both engines); different cycles run in separate processes. Each run's folder is
exactly what ``evsim run`` writes; the batch adds summary.md, summary.csv and batch.json (every
run's summary, the file ``evsim diff`` and the CI baseline read).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from tabulate import tabulate

from evcli import __version__, interrupts
from evcli.drawing import draw_each
from evcli.engine.simulation import DEFAULT_EXECUTOR
from evcli.errors import ConfigError, EvsimError
from evcli.inputs.cycles import DriveCycle, resolve_cycle
from evcli.inputs.resources import config_path
from evcli.inputs.spec import VehicleSpec, load_spec
from evcli.outputs.folders import BATCH_SCHEMA, write_files
from evcli.outputs.run_report import run_folder_files, run_folder_text_files, summary_document
from evcli.studies.run import run_vehicles

DEFAULT_CYCLES = ("udds", "nedc", "wltp")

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


@dataclass(frozen=True)
class PlannedRun:
    """One config over one cycle, validated."""

    config_label: str
    spec: VehicleSpec
    cycle: DriveCycle
    folder: str


def plan_batch(config_args: Sequence[str], cycle_names: Sequence[str]) -> list[PlannedRun]:
    """Validate every config and cycle before anything runs; the first problem is raised."""
    problems: list[str] = []
    specs: list[tuple[str, Path, VehicleSpec]] = []
    for arg in config_args:
        try:
            path = config_path(arg)
            specs.append((arg, path, load_spec(path)))
        except EvsimError as exc:
            problems.append(str(exc))
    cycles = []
    for name in cycle_names:
        try:
            cycles.append((name, resolve_cycle(name)))
        except EvsimError as exc:
            problems.append(str(exc))
    if problems:
        more = (
            f" (and {len(problems) - 1} more invalid input{'s' if len(problems) > 2 else ''})"
            if len(problems) > 1
            else ""
        )
        raise ConfigError(f"{problems[0]}{more}; nothing was simulated")
    if not specs or not cycles:
        raise ConfigError("a batch needs at least one config and one cycle")
    stems: dict[str, tuple[str, Path]] = {}
    unique_specs = []
    for label, path, spec in specs:
        if path.stem in stems:
            if stems[path.stem][1].resolve() == path.resolve():
                continue  # the same config given twice runs once
            raise ConfigError(
                f"{label} and {stems[path.stem][0]} would share run folders ({path.stem}-<cycle>); rename one"
            )
        stems[path.stem] = (label, path)
        unique_specs.append((label, path, spec))
    seen_cycles: dict[str, tuple[str, DriveCycle]] = {}
    for name, cycle in cycles:
        if cycle.name in seen_cycles and seen_cycles[cycle.name][1].content_hash() != cycle.content_hash():
            raise ConfigError(
                f"{name} and {seen_cycles[cycle.name][0]} are different cycles of one name and would share run "
                f"folders (<config>-{cycle.name}); rename one"
            )
        seen_cycles.setdefault(cycle.name, (name, cycle))  # the same cycle given twice (wltp, wltc) runs once
    return [
        PlannedRun(label, spec, cycle, f"{path.stem}-{cycle.name}")
        for _, cycle in seen_cycles.values()
        for label, path, spec in unique_specs
    ]


def _groups(plans: Sequence[PlannedRun]) -> list[list[PlannedRun]]:
    """Runs that can share one engine batch: same cycle, same time step."""
    groups: dict[tuple, list[PlannedRun]] = {}
    for plan in plans:
        groups.setdefault((plan.cycle.name, plan.spec.simulation.time_step_s), []).append(plan)
    return list(groups.values())


def _run_group(
    group: list[PlannedRun],
    methods: tuple[str, ...],
    staging: Path,
    plots: bool,
    draw_here: bool = True,
    executor: str = DEFAULT_EXECUTOR,
) -> tuple[list[dict], list[tuple[str, dict]]]:
    """Simulate a group together and write its run folders. Returns their summary documents and,
    with ``plots`` but not ``draw_here``, each folder's figure jobs (name -> job, for
    ``drawing.draw``) to be drawn elsewhere; the folders' report.md embed them already."""
    outcomes = run_vehicles([p.spec for p in group], [p.config_label for p in group], group[0].cycle, methods, executor)
    documents, figure_jobs = [], []
    for plan, outcome in zip(group, outcomes, strict=True):
        folder = staging / plan.folder
        folder.mkdir()
        if plots and not draw_here:
            from evcli.outputs.figures import run_figure_jobs

            jobs = run_figure_jobs(outcome)
            write_files(folder, run_folder_text_files(outcome, list(jobs)))
            figure_jobs.append((plan.folder, jobs))
        else:
            write_files(folder, run_folder_files(outcome, plots))
        documents.append({"folder": plan.folder, **summary_document(outcome)})
    return documents, figure_jobs


def run_batch(
    plans: Sequence[PlannedRun],
    methods: tuple[str, ...],
    staging: Path,
    jobs: int,
    progress: Callable[[int], None] = lambda done: None,
    plots: bool = True,
    executor: str = DEFAULT_EXECUTOR,
) -> list[dict]:
    """Run every planned run into ``staging``; returns the summary documents in plan order.

    With more than one process, the groups are simulated in a pool, and each run's figures are
    drawn there too, as one more job a run: a process that is done with its groups draws the
    figures of the others, so the cores stay busy (the figures cost more than the simulations)."""
    groups = _groups(plans)
    documents: list[dict] = []
    if jobs <= 1 or (len(groups) == 1 and not plots):
        for group in groups:
            documents += _run_group(group, methods, staging, plots, executor=executor)[0]
            progress(len(group))
    else:
        workers = min(jobs, len(plans) if plots else len(groups))
        with ProcessPoolExecutor(max_workers=workers, initializer=interrupts.worker_signals) as pool:
            with interrupts.held():  # the first submissions fork the workers: an interrupt waits for them
                simulated = {
                    pool.submit(_run_group, group, methods, staging, plots, False, executor): group for group in groups
                }
            drawn = {}
            for future in as_completed(simulated):
                group_documents, figure_jobs = future.result()
                documents += group_documents
                for folder, jobs_of_run in figure_jobs:
                    drawn[pool.submit(draw_each, list(jobs_of_run.values()))] = (folder, list(jobs_of_run))
                if not plots:
                    progress(len(simulated[future]))
            for future in as_completed(drawn):
                folder, names = drawn[future]
                write_files(staging / folder, dict(zip(names, future.result(), strict=True)))
                progress(1)
    order = {plan.folder: i for i, plan in enumerate(plans)}
    return sorted(documents, key=lambda d: order[d["folder"]])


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


def summary_table(documents: list[dict]) -> str:
    """The batch's one table (markdown): a row per run and method."""
    headers = ["vehicle", "cycle", "method", *(title for _, title, _ in TABLE_COLUMNS), "fwd-bwd net %", "valid"]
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


def _summary_csv(documents: list[dict]) -> str:
    metrics = list(documents[0]["methods"][next(iter(documents[0]["methods"]))])
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["folder", "vehicle", "config", "cycle", "method", "valid", "fwd_bwd_net_energy_pct", *metrics])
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
                ]
            )
    return buffer.getvalue()
