"""The evsim command line: the only module that prints or exits.

Exit codes: 0 all fine; 1 a run finished but its result is not a valid cycle result; 2 bad input
or bad options; 3 an internal error (a bug in evsim); 130 interrupted. Every error is one line on
stderr, never a traceback.
"""

from __future__ import annotations

import os
import sys
import tempfile
import traceback
from contextlib import contextmanager, suppress
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from tabulate import tabulate

from evcli import __version__, interrupts, units
from evcli.engine.executors import COMPILE_NOTICE, EXECUTORS
from evcli.errors import ConfigError, EvsimError, SweepError
from evcli.inputs import resources, tracks
from evcli.inputs.cycles import ALIASES, bundled_cycle_names, resolve_cycle
from evcli.inputs.spec import (
    defaulted_paths,
    flatten_spec,
    load_spec,
    plausibility_warnings,
    read_yaml,
    spec_from_mapping,
)
from evcli.outputs.folders import (
    Outcome,
    check_import_target,
    check_writable,
    committed_folders,
    staged_folder,
    write_file,
    write_files,
    write_folder,
)
from evcli.outputs.run_report import fmt_figure, run_folder_files
from evcli.outputs.sweep_report import PARQUET_FROM_VARIANTS, TABLE_FORMATS
from evcli.studies.batch import DEFAULT_CYCLES
from evcli.studies.dispatch import STUDY_EXECUTORS, InProcess, dispatch_for
from evcli.studies.run import check_driver_steps, run_vehicle

INTERNAL_ERROR = 3  # exit code of a bug in evsim: never 1, which CI reads as an invalid vehicle
PRINT_FAILED = 4  # exit code when the results were written whole but printing about them failed

app = typer.Typer(
    help="evsim: energy use of a battery-electric vehicle over a drive cycle, simulated backward "
    "(quasi-static) and forward (driver in the loop).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: no Python types shown as metavars
)


class Method(StrEnum):
    both = "both"
    forward = "forward"
    backward = "backward"

    @property
    def engines(self) -> tuple[str, ...]:
        """The engines this choice runs, in report order."""
        return ("backward", "forward") if self is Method.both else (self.value,)


MethodOption = Annotated[
    Method, typer.Option("--method", "-m", metavar="both|forward|backward", help="Which engines to run.")
]
ForceOption = Annotated[
    bool, typer.Option("--force", help="Replace an --out folder even if it does not hold evsim results.")
]
NoPlotsOption = Annotated[bool, typer.Option("--no-plots", help="Write no figures (PNG) and embed none.")]


Executor = StrEnum("Executor", {name: name for name in EXECUTORS})  # the engine's own list of executors
TableFormat = StrEnum("TableFormat", {name: name for name in ("auto", *TABLE_FORMATS)})


ExecutorOption = Annotated[
    Executor,
    typer.Option(
        "--executor",
        metavar="compiled|numpy",
        help="How the drive loop runs: compiled (numba, the default) or numpy (vectorised over the "
        "vehicles; the reference, no compiler needed). Both give the same numbers.",
    ),
]


# a study (batch, sweep) may also run on a Dask cluster ("local", an older name of "compiled", is
# still accepted and not shown)
StudyExecutor = StrEnum("StudyExecutor", {name: name for name in STUDY_EXECUTORS})
StudyExecutorOption = Annotated[
    StudyExecutor,
    typer.Option(
        "--executor",
        metavar="compiled|numpy|dask",
        help="Where the runs go: compiled (this machine, numba's kernels; the default), numpy (the "
        "reference, in this process), or dask (a Dask cluster: --scheduler ADDRESS, or a local one of "
        "--workers processes; pip install -e '.[dask]'). The numbers are the same.",
    ),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDRESS",
        help="With --executor dask: the scheduler (tcp://host:8786); default: a LocalCluster on this machine.",
    ),
]
WorkersOption = Annotated[
    int | None,
    typer.Option("--workers", min=1, metavar="N", help="With --executor dask and no --scheduler: the "
                 "LocalCluster's worker processes (default: one a core)."),
]  # fmt: skip


@contextmanager
def _noting_compiles(executor, quiet: bool):
    """Within the context, say so (once) before numba compiles a kernel: the first run after an
    install, an update or a kind's first use. Only this process's kernels: a Dask worker compiles
    its own."""
    if executor not in ("compiled", Executor.compiled) or quiet:
        yield
        return
    from evcli.engine.kernel_cache import note_before_compiling

    with note_before_compiling(lambda: typer.echo(f"evsim: note: {COMPILE_NOTICE}", err=True)):
        yield


def _warn_about(spec, source: str) -> None:
    """The config's plausibility warnings on stderr, a line each."""
    for warning in plausibility_warnings(spec, source):
        typer.echo(f"evsim: warning: {warning}", err=True)


def _say_repairs(cycle) -> None:
    """What the cycle loader repaired, on stderr, a line each."""
    for note in cycle.notes:
        typer.echo(f"evsim: note: {note}", err=True)


def _note_written(folder: Path, outcome: Outcome, quiet: bool) -> None:
    """What writing ``folder`` did besides: the leftovers of a killed run removed, a result replaced."""
    for leftover in outcome.leftovers:
        typer.echo(f"evsim: note: removed {leftover}, left by an evsim stopped before it could clean up", err=True)
    if outcome.replaced and not quiet:
        typer.echo(f"evsim: replaced the earlier results in {folder}", err=True)


def _fail(message: str, code: int = 2) -> None:
    typer.echo(f"evsim: error: {message}", err=True)
    raise typer.Exit(code)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"evsim {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """evsim: energy use of a battery-electric vehicle over a drive cycle."""


@app.command()
def run(
    config: Annotated[
        str, typer.Argument(metavar="CONFIG", help="Vehicle config YAML, or the name of a bundled config (focus).")
    ],
    cycle: Annotated[
        str,
        typer.Option(
            "--cycle",
            "-c",
            metavar="CYCLE",
            help="Bundled cycle name (see 'evsim cycles'; wltp = wltc = WLTC class 3b) or a CSV path.",
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="DIR", help="Output folder. Default: outputs/<config>-<cycle>."),
    ] = None,
    method: MethodOption = Method.both,
    force: ForceOption = False,
    allow_invalid: Annotated[
        bool,
        typer.Option(
            "--allow-invalid", help="Exit 0 even when the vehicle cannot follow the cycle (the report still says so)."
        ),
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")] = False,
    no_plots: NoPlotsOption = False,
    executor: ExecutorOption = Executor.compiled,
    same_step: Annotated[
        bool,
        typer.Option(
            "--same-step",
            help="Run backward at the forward step (simulation.time_step_s) too, so that backward.csv and "
            "forward.csv line up row for row (backward otherwise runs on the cycle's own samples).",
        ),
    ] = False,
) -> None:
    """Simulate one vehicle over one cycle; write forward.csv, backward.csv, report.md, summary.json
    and the figures (PNG, embedded in report.md).

    Exit code 0 on a valid result, 1 when the vehicle could not follow the cycle (unless
    --allow-invalid), 2 on bad input.
    """
    try:
        config_path = resources.config_path(config)
        spec = load_spec(config_path)
        _warn_about(spec, str(config_path))
        drive_cycle = resolve_cycle(cycle)
        methods = method.engines
        target = out if out is not None else Path("outputs") / f"{config_path.stem}-{drive_cycle.name}"
        check_writable(target)  # before the simulation, not after it
        with _noting_compiles(executor, quiet):
            outcome = run_vehicle(spec, config, drive_cycle, methods, executor.value, same_step)
        files = run_folder_files(outcome, plots=not no_plots)
        written = write_folder(target, files, force=force)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    _note_written(target, written, quiet)
    _say_repairs(drive_cycle)
    if not quiet:
        rows = []
        for m in methods:
            s = outcome.summary(m)
            rows.append(
                [
                    m,
                    fmt_figure(s["distance_km"], 3),
                    fmt_figure(s["final_soc_pct"], 2),
                    fmt_figure(s["net_battery_energy_kwh"], 4),
                    fmt_figure(s["consumption_kwh_per_100km"], 2),
                    fmt_figure(s["regen_efficiency_pct"], 1),
                ]
            )
        typer.echo(f"{spec.name} on {drive_cycle.name}")
        headers = ["method", "km", "final SOC %", "net kWh", "kWh/100 km", "regen eff %"]
        typer.echo(tabulate(rows, headers=headers, disable_numparse=True))
        names = [n for n in files if not n.endswith(".png")]
        pngs = len(files) - len(names)
        typer.echo(f"wrote {target}/ ({', '.join(names)}" + (f", {pngs} figures" if pngs else "") + ")")
    if not outcome.valid:
        for problem in outcome.problems:
            typer.echo(f"evsim: not a valid cycle result: {problem}", err=True)
        if not allow_invalid:
            raise typer.Exit(1)


ConfigArgument = Annotated[
    str, typer.Argument(metavar="CONFIG", help="Vehicle config YAML, or the name of a bundled config (focus).")
]
OutOption = Annotated[Path | None, typer.Option("--out", "-o", metavar="DIR", help="Output folder.")]
QuietOption = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]


@app.command("range")
def range_command(
    config: ConfigArgument,
    cycle: Annotated[
        str,
        typer.Option(
            "--cycle",
            "-c",
            metavar="CYCLE[,CYCLE...]",
            help="The cycle to repeat, or a sequence of cycles repeated as one (udds,hwfet): bundled names "
            "or CSV paths.",
        ),
    ] = "udds",
    full: Annotated[
        bool,
        typer.Option(
            "--full", help="Start from the top of the SOC window (a full charge, as J1634 does), not the initial SOC."
        ),
    ] = False,
    out: OutOption = None,
    method: MethodOption = Method.both,
    force: ForceOption = False,
    quiet: QuietOption = False,
    no_plots: NoPlotsOption = False,
    executor: ExecutorOption = Executor.compiled,
) -> None:
    """Drive a cycle again and again from the initial SOC (or --full) until the vehicle can go no further (the
    SAE J1634 single-cycle test); write range.md, range.json and the SOC-vs-distance figure.

    The drive ends at the floor of the SOC window, or where the vehicle can no longer follow the
    cycle (forward: out of the EPA speed band for 2 s or more; backward: a shortfall of 2 s or
    more), whichever comes first. Default folder: outputs/<config>-range-<cycle>.
    """
    # this command's own modules, imported when it runs (not on every evsim command)
    from evcli.outputs.range_report import range_folder_files
    from evcli.studies.range import cycle_sequence, fully_charged, range_test

    try:
        config_path = resources.config_path(config)
        spec = load_spec(config_path)
        _warn_about(spec, str(config_path))
        sequence = cycle_sequence(cycle)
        unit_name = "+".join(c.name for c in sequence)
        target = out if out is not None else Path("outputs") / f"{config_path.stem}-range-{unit_name}"
        check_writable(target)
        with _noting_compiles(executor, quiet):
            outcome = range_test(
                fully_charged(spec) if full else spec, config, sequence, method.engines, executor.value
            )
        written = write_folder(target, range_folder_files(outcome, plots=not no_plots), force=force)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    _note_written(target, written, quiet)
    if not quiet:
        rows = [
            [
                m,
                fmt_figure(e.range_km, 1),
                fmt_figure(e.range_mi, 1),
                str(e.repetitions_completed),
                fmt_figure(e.net_battery_energy_kwh, 3),
                fmt_figure(e.consumption_kwh_per_100km, 2),
                e.end_reason,
            ]
            for m, e in outcome.engines.items()
        ]
        typer.echo(f"{spec.name}: range on {outcome.unit.name} repeated")
        headers = ["method", "km", "mi", "repetitions", "battery kWh", "kWh/100 km", "ended by"]
        typer.echo(tabulate(rows, headers=headers, disable_numparse=True))
        typer.echo(f"wrote {target}/")


@app.command()
def label(
    config: ConfigArgument,
    out: OutOption = None,
    method: MethodOption = Method.both,
    force: ForceOption = False,
    allow_invalid: Annotated[
        bool, typer.Option("--allow-invalid", help="Exit 0 even when a run behind the label is not valid.")
    ] = False,
    quiet: QuietOption = False,
    executor: ExecutorOption = Executor.compiled,
) -> None:
    """The US label figures from simulation (city UDDS, highway HWFET, combined 55/45; from the
    battery and from the wall; unadjusted and adjusted by the EPA's 0.7 factor; Wh/mi, kWh/100 mi,
    kWh/100 km, MPGe; range by depletion) and the WLTP's (WLTC class 3b); write label.md and
    label.json. Default folder: outputs/<config>-label.

    Exit code 0 when every run behind the label is valid, 1 when one is not (unless
    --allow-invalid), 2 on bad input.
    """
    # this command's own modules, imported when it runs (not on every evsim command)
    from evcli.outputs.label_report import label_folder_files, label_markdown
    from evcli.studies.label import label_of

    try:
        config_path = resources.config_path(config)
        spec = load_spec(config_path)
        _warn_about(spec, str(config_path))
        target = out if out is not None else Path("outputs") / f"{config_path.stem}-label"
        check_writable(target)
        with _noting_compiles(executor, quiet):
            outcome = label_of(spec, config, method.engines, executor.value)
        written = write_folder(target, label_folder_files(outcome), force=force)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    _note_written(target, written, quiet)
    if not quiet:
        typer.echo(label_markdown(outcome), nl=False)
        typer.echo(f"wrote {target}/")
    for problem in outcome.problems:
        typer.echo(f"evsim: not a valid cycle result: {problem}", err=True)
    if outcome.problems and not allow_invalid:
        raise typer.Exit(1)


@app.command()
def batch(
    configs: Annotated[
        list[str], typer.Argument(metavar="CONFIG...", help="Vehicle config YAMLs (or bundled config names).")
    ],
    cycles: Annotated[
        str | None,
        typer.Option(
            "--cycles",
            metavar="CYCLE,...",
            help=f"Comma-separated cycle names or CSV paths. Default: {','.join(DEFAULT_CYCLES)} (none with --drives).",
        ),
    ] = None,
    drives: Annotated[
        list[Path] | None,
        typer.Option(
            "--drives",
            metavar="LOG_OR_DIR",
            help="Logged drives (vehicle logs as 'evsim cycles import' reads them, or folders of them), each imported "
            "and run as a cycle, the measurement beside the simulation; may be given more than once.",
        ),
    ] = None,
    method: MethodOption = Method.both,
    out: Annotated[Path, typer.Option("--out", "-o", metavar="DIR", help="Batch output folder.")] = Path(
        "outputs/batch"
    ),
    jobs: Annotated[
        int,
        typer.Option("--jobs", "-j", min=1, metavar="N", help="Processes writing run folders (default: one per core)."),
    ] = os.cpu_count() or 1,
    force: ForceOption = False,
    allow_invalid: Annotated[
        bool, typer.Option("--allow-invalid", help="Exit 0 even when some vehicle cannot follow some cycle.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar, no table; errors only.")] = False,
    no_plots: NoPlotsOption = False,
    executor: StudyExecutorOption = StudyExecutor.compiled,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
) -> None:
    """Run every config over every cycle into OUT/<config>-<cycle>/ (as 'evsim run' writes them),
    plus OUT/summary.md, OUT/summary.csv and OUT/batch.json (what 'evsim diff' reads); with
    --drives, also OUT/measured.csv and a table of each drive's measured against simulated energy.

    Every input is validated before anything is simulated. Configs sharing a cycle run through the
    engines together; the run folders (traces, reports, figures) are written by parallel processes
    meanwhile. Exit 1 if some run is not a valid cycle result (unless --allow-invalid), 2 on bad
    input.
    """
    # this command's own modules, imported when it runs (not on every evsim command)
    from evcli.outputs.batch_report import batch_files, summary_table, write_batch
    from evcli.studies.batch import plan_batch, simulate_batch

    methods = method.engines
    cycles = cycles if cycles is not None else ("" if drives else ",".join(DEFAULT_CYCLES))
    names = [name.strip() for name in cycles.split(",") if name.strip()]
    try:
        logged = _imported_drives(drives or [], quiet)
        plans = plan_batch(configs, names, methods, logged)
        for path, spec in {str(p.config_label): p.spec for p in plans}.items():
            _warn_about(spec, path)
        for cycle in {p.cycle.name: p.cycle for p in plans}.values():
            _say_repairs(cycle)
        with (
            dispatch_for(executor.value, scheduler, workers) as (engine, dispatch),
            staged_folder(out, force) as (staging, written),
            _progress_bar(len(plans), quiet) as advance,
        ):
            with _noting_compiles(engine if isinstance(dispatch, InProcess) else None, quiet):
                runs = simulate_batch(plans, methods, engine, dispatch)  # each run when its folder is written
                documents = write_batch(staging, plans, runs, plots=not no_plots, jobs=jobs, progress=advance)
            write_files(staging, batch_files(documents, plots=not no_plots))
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    _note_written(out, written, quiet)
    if not quiet:
        typer.echo(summary_table(documents))
        measured = ", measured.csv" if any(d.get("measured") for d in documents) else ""
        typer.echo(f"wrote {out}/ ({len(documents)} runs, summary.md, summary.csv{measured}, batch.json)")
    invalid = [d for d in documents if not d["valid"]]
    for d in invalid:
        for problem in d["problems"]:
            typer.echo(f"evsim: not a valid cycle result: {d['folder']}: {problem}", err=True)
    if invalid and not allow_invalid:
        raise typer.Exit(1)


def _imported_drives(paths: list[Path], quiet: bool) -> list:
    """Each logged drive among ``paths`` imported as a cycle (as 'evsim cycles import' makes it,
    with its defaults), in memory; a file of a folder that is no vehicle log is skipped, said."""
    from evcli.inputs import drive_logs

    logs, notes = drive_logs.drives_in(paths)
    for note in notes:
        if not quiet:
            typer.echo(f"evsim: note: {note}", err=True)
    return [drive_logs.drive_cycle_of(path) for path in logs]


@contextmanager
def _progress_bar(total: int, quiet: bool):
    """A progress bar on stderr when it is a terminal; otherwise (or with --quiet) nothing."""
    if quiet or not sys.stderr.isatty():
        yield lambda done: None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    with Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        task = bar.add_task("simulating", total=total)
        yield lambda done: bar.advance(task, done)


@app.command()
def sweep(
    target: Annotated[
        str,
        typer.Argument(
            metavar="CONFIG|SWEEP.yaml", help="Vehicle config YAML (or bundled name), or a sweep YAML file."
        ),
    ],
    cycle: Annotated[str | None, typer.Option("--cycle", "-c", metavar="CYCLE", help="Cycle name or CSV path.")] = None,
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary", metavar="PATH=SPEC", help="PATH=start:stop:count or PATH=a,b,c (repeat for a Cartesian product)."
        ),
    ] = None,
    method: MethodOption = Method.both,
    samples: Annotated[
        int | None,
        typer.Option("--samples", metavar="N", help="Draw this many Latin-hypercube variants inside the ranges."),
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", metavar="S", help="Seed of --samples (default 0).")] = None,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", metavar="DIR", help="Default: outputs/<config>-<cycle>-sweep.")
    ] = None,
    traces: Annotated[bool, typer.Option("--traces", help="Also write every variant's trace CSV (large).")] = False,
    force: ForceOption = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar, no summary; errors only.")] = False,
    no_plots: NoPlotsOption = False,
    executor: StudyExecutorOption = StudyExecutor.compiled,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    chunk: Annotated[
        int | None,
        typer.Option(
            "--chunk",
            min=1,
            metavar="N",
            help="Variants a part (a task on a cluster); default: what bounds a part's memory (docs/cluster.md).",
        ),
    ] = None,
    table_format: Annotated[
        TableFormat,
        typer.Option(
            "--format",
            metavar="auto|csv|parquet",
            help="The table: sweep.csv, or sweep.parquet "
            f"(pip install -e '.[parquet]'); auto: csv below {PARQUET_FROM_VARIANTS:,} variants.",
        ),
    ] = TableFormat.auto,
) -> None:
    """Run many variants of one vehicle (summaries only, spread over the cores, or over a Dask
    cluster); write the table (sweep.csv or sweep.parquet: one row per variant, its values and
    every summary metric, written as the results arrive), sweep.md (spread, best and worst,
    sensitivity) and sweep.json.

    PATH is a numeric field by its dotted path, as 'evsim validate' prints it. Invalid variants are
    listed (index, values, reason) and not simulated; the others run. Exit 2 on bad input.
    """
    # this command's own modules, imported when it runs (not on every evsim command)
    from evcli.outputs.sweep_report import table_format_for, write_sweep
    from evcli.studies.sweep import (
        is_sweep,
        make_plan,
        part_count,
        plan_from_file,
        sweep_parts,
        sweep_variants,
        trace_size_estimate_mb,
        variant_count,
    )

    methods = method.engines
    try:
        config_path = resources.config_path(target)
        data = read_yaml(config_path)  # read once: a sweep file or a vehicle config
        if is_sweep(data):
            given = {"--cycle": cycle, "--vary": vary, "--samples": samples, "--seed": seed}
            clash = [option for option, value in given.items() if value]
            if clash:
                raise SweepError(
                    f"{config_path}: a sweep file names its own cycle, variations and samples; {clash[0]} on the "
                    "command line would be ignored: give the option with a vehicle config, or edit the sweep file"
                )
            plan = plan_from_file(config_path, data, method.value)
        else:
            if cycle is None:
                raise SweepError("--cycle is required (or give a sweep YAML file)")
            spec = spec_from_mapping(data, str(config_path))
            plan = make_plan(target, spec, cycle, vary or [], methods, samples, 0 if seed is None else seed)
        target_out = out or Path("outputs") / f"{Path(plan.config_label).stem}-{plan.cycle.name}-sweep"
        _say_repairs(plan.cycle)
        if traces and not quiet:
            size_mb = trace_size_estimate_mb(plan, variant_count(plan))
            typer.echo(
                f"evsim: warning: --traces writes one CSV per variant and method, about {size_mb:,.1f} MB here",
                err=True,
            )
        chosen_format = table_format_for(table_format.value, variant_count(plan))
        with (
            dispatch_for(executor.value, scheduler, workers) as (engine, dispatch),
            staged_folder(target_out, force) as (staging, written),
            _progress_bar(part_count(plan, chunk), quiet) as advance,
        ):
            variants = sweep_variants(plan)
            with _noting_compiles(engine if isinstance(dispatch, InProcess) else None, quiet):
                parts = sweep_parts(plan, variants, traces, engine, chunk, dispatch)
                write_sweep(staging, plan, variants, parts, not no_plots, advance, chosen_format)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    _note_written(target_out, written, quiet)
    for index, reason in variants.problems[:10]:
        typer.echo(f"evsim: variant {index} is invalid and was not simulated: {reason}", err=True)
    if len(variants.problems) > 10:
        typer.echo(f"evsim: ... and {len(variants.problems) - 10} more invalid variants (see sweep.md)", err=True)
    simulated = int(variants.valid.sum())
    if not quiet:
        typer.echo(
            f"{simulated} of {variants.count} variants simulated; wrote {target_out}/ (sweep.{chosen_format}, sweep.md)"
        )
    if simulated == 0:  # every variant invalid: a sweep with no result is not a success
        typer.echo(
            f"evsim: none of the {variants.count} variants could be simulated (their reasons: sweep.md)", err=True
        )
        raise typer.Exit(1)


class DiffFormat(StrEnum):
    md = "md"
    json = "json"


@app.command()
def diff(
    a: Annotated[
        str,
        typer.Argument(
            metavar="A", help="Old results: a run folder, a batch folder, or their summary.json / batch.json."
        ),
    ],
    b: Annotated[str, typer.Argument(metavar="B", help="New results, the same kinds.")],
    rtol: Annotated[float, typer.Option("--rtol", min=0.0, metavar="R", help="Relative tolerance.")] = 1e-6,
    atol: Annotated[
        float, typer.Option("--atol", min=0.0, metavar="A", help="Absolute tolerance, in each metric's unit.")
    ] = 1e-9,
    metric: Annotated[
        list[str] | None,
        typer.Option("--metric", metavar="NAME", help="Compare only these metrics (repeat the option)."),
    ] = None,
    output_format: Annotated[
        DiffFormat, typer.Option("--format", metavar="md|json", help="Output format.")
    ] = DiffFormat.md,
) -> None:
    """Compare two sets of evsim results metric by metric.

    Prints each metric that changed (old, new, change) and marks those beyond tolerance
    (|new - old| > atol + rtol |old|); says whether the config, the cycle or evsim itself changed.
    Exit 0 if all are within tolerance, 1 if any is beyond or a run is on one side only, 2 on
    bad input.
    """
    # this command's own modules, imported when it runs (not on every evsim command)
    from evcli.outputs.diff import diff_json, diff_markdown, diff_results, load_results

    try:
        result = diff_results(load_results(a), load_results(b), rtol, atol, metric)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    render = diff_json if output_format is DiffFormat.json else diff_markdown
    typer.echo(render(result, rtol, atol), nl=False)
    if result.failed:
        raise typer.Exit(1)


class FitMethod(StrEnum):
    backward = "backward"
    forward = "forward"


class Objective(StrEnum):
    energy = "energy"
    bands = "bands"


@app.command()
def fit(
    config: ConfigArgument,
    free: Annotated[
        list[str],
        typer.Option(
            "--free",
            metavar="PATH[=LOW:HIGH]",
            help="A spec field the fit may move (as sweep --vary "
            "names it), within bounds (default: the field's own); may be given more than once.",
        ),
    ],
    drives: Annotated[
        list[Path] | None,
        typer.Option(
            "--drives",
            metavar="LOG_OR_DIR",
            help="Measured drives to fit to (vehicle logs, imported "
            "cycles with measured columns, or folders of them); may be given more than once.",
        ),
    ] = None,
    validate_on: Annotated[
        list[Path] | None,
        typer.Option("--validate", metavar="LOG_OR_DIR", help="Measured drives to report on, not fitted to."),
    ] = None,
    targets: Annotated[
        Path | None,
        typer.Option(
            "--targets",
            metavar="FILE",
            help="Published figures to fit to: a CSV (or YAML list) of cycle, "
            "method, quantity (a summary.json key), value, optional weight.",
        ),
    ] = None,
    method: Annotated[
        FitMethod,
        typer.Option("--method", metavar="backward|forward", help="The method whose terminal energy a drive is "
                     "compared with."),
    ] = FitMethod.backward,
    objective: Annotated[
        Objective,
        typer.Option(
            "--objective",
            metavar="energy|bands",
            help="A drive's target: its terminal energy, or its energy in each speed band (standstill, below 50, "
            "50-90, above 90 km/h).",
        ),
    ] = Objective.energy,
    folds: Annotated[
        int | None, typer.Option("--folds", metavar="K", help="K-fold cross-validation over the training targets.")
    ] = None,
    out: OutOption = None,
    force: ForceOption = False,
    no_plots: NoPlotsOption = False,
    quiet: QuietOption = False,
) -> None:
    """Fit free parameters of CONFIG to measured drives (their terminal energy) or published
    figures by least squares within bounds; write fit.md, fit.json, fit_errors.png and
    CONFIG-fitted.yaml into OUT (default outputs/<config>-fit). Exit 1 when the fit is not to trust
    as it is: it did not converge, the data cannot tell free parameters apart, or one ended at a
    bound (written, marked); 2 on bad input."""
    from evcli.outputs.fit_report import fit_files
    from evcli.studies import fit as fitting

    try:
        config_path = resources.config_path(config)
        spec = load_spec(config_path)
        free_parameters = [fitting.parse_free(text, spec) for text in free]
        training_drives = _imported_drives(drives or [], quiet)
        validation_drives = _imported_drives(validate_on or [], quiet)
        training = fitting.drive_targets(training_drives, method.value, objective.value)
        if targets is not None:
            training += fitting.published_targets(_targets_file_rows(targets), resolve_cycle, str(targets))
        validation = fitting.drive_targets(validation_drives, method.value, objective.value)
        if not training:
            raise ConfigError("a fit needs targets: --drives or --targets")
        target = out if out is not None else Path("outputs") / f"{config_path.stem}-fit"
        check_writable(target)
        with _noting_compiles(Executor.compiled, quiet):
            result = fitting.fit(spec, free_parameters, training, validation)
            if folds is not None:
                result.folds = fitting.cross_validate(spec, free_parameters, training, folds)
        files = fit_files(result, config_path.read_text(encoding="utf-8"), config_path.stem,
                          _data_name(training_drives, targets), _data_name(validation_drives, None),
                          plots=not no_plots)  # fmt: skip
        written = write_folder(target, files, force=force)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    _note_written(target, written, quiet)
    if not quiet:
        rows = [[p.path, f"{p.start:.6g}", f"{v:.6g}", "n/a" if s != s else f"{s:.3g}"]
                for p, v, s in zip(result.free, result.fitted, result.std, strict=True)]  # fmt: skip
        typer.echo(tabulate(rows, headers=["parameter", "start", "fitted", "uncertainty"], disable_numparse=True))
        typer.echo(f"RMS error, training {result.rms_pct('training', 'before'):.2f} % -> "
                   f"{result.rms_pct('training', 'after'):.2f} %"
                   + (f"; validation {result.rms_pct('validation', 'before'):.2f} % -> "
                      f"{result.rms_pct('validation', 'after'):.2f} %" if result.validation else ""))  # fmt: skip
        typer.echo(f"{result.evaluations} model evaluations in {result.seconds:.1f} s; wrote {target}/")
    if not result.trustworthy:
        for problem in ([] if result.converged else [f"did not converge: {result.message}"]) + result.warnings:
            typer.echo(f"evsim: fit not to trust as it is: {problem}", err=True)
        raise typer.Exit(1)


def _targets_file_rows(path: Path) -> list[dict]:
    """A --targets file's rows: a YAML list of mappings, or a CSV with a header."""
    import csv

    if path.suffix.lower() in (".yaml", ".yml"):
        data = read_yaml(path)
        if not isinstance(data, list) or not all(isinstance(row, dict) for row in data):
            raise ConfigError(f"{path}: expected a list of targets (cycle, method, quantity, value, optional weight)")
        return data
    text = resources.read_text(path, 1_000_000, "targets CSV", ConfigError, encoding="utf-8-sig")
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    return list(csv.DictReader(lines))


def _data_name(drives: list, targets: Path | None) -> str:
    """A short name of the data a fit used: the drives' names by category (a name without its
    number), each category's as a run of names, and the targets file."""
    from evcli.outputs.batch_report import drive_category

    groups: dict[str, list[str]] = {}
    for cycle in drives:
        groups.setdefault(drive_category(cycle.name), []).append(cycle.name)
    parts = [", ".join(names) if len(names) <= 3 else f"{names[0]} to {names[-1]} ({len(names)} drives)"
             for names in groups.values()]  # fmt: skip
    if targets is not None:
        parts.append(targets.name)
    return " and ".join(parts) or "nothing"


def _sheet_option(name: str, unit: str, kind=float):
    return Annotated[kind | None, typer.Option(f"--{name.replace('_', '-')}", metavar=unit, help=f"{name} [{unit}]")]


@app.command()
def init(
    out: Annotated[Path, typer.Argument(metavar="CONFIG", help="The config YAML to write (never over a file).")],
    name: Annotated[str | None, typer.Option("--name", help="The vehicle's name.")] = None,
    mass_kg: _sheet_option("mass_kg", "kg") = None,
    drag_coefficient: _sheet_option("drag_coefficient", "-") = None,
    frontal_area_m2: _sheet_option("frontal_area_m2", "m^2") = None,
    rolling_resistance_coefficient: _sheet_option("rolling_resistance_coefficient", "-") = None,
    tyre: _sheet_option("tyre", "215/55R17", str) = None,
    wheel_radius_m: _sheet_option("wheel_radius_m", "m") = None,
    gear_ratio: _sheet_option("gear_ratio", "-") = None,
    max_torque_nm: _sheet_option("max_torque_nm", "N m") = None,
    max_power_kw: _sheet_option("max_power_kw", "kW") = None,
    capacity_kwh: _sheet_option("capacity_kwh", "kWh") = None,
    nominal_voltage_v: _sheet_option("nominal_voltage_v", "V") = None,
) -> None:
    """Write a complete, commented config from a car's spec-sheet figures: each given value marked
    'given', every other one the default it is, with its reason. Asks for a figure left out when
    run at a terminal; else (a script, CI) a figure left out is an error. --tyre or --wheel-radius-m.
    The motor is a rated one: its losses the default model's (docs/model.md)."""
    from evcli.outputs.init_config import config_text

    figures = {"mass_kg": mass_kg, "drag_coefficient": drag_coefficient, "frontal_area_m2": frontal_area_m2,
               "rolling_resistance_coefficient": rolling_resistance_coefficient, "tyre": tyre,
               "wheel_radius_m": wheel_radius_m, "gear_ratio": gear_ratio, "max_torque_nm": max_torque_nm,
               "max_power_kw": max_power_kw, "capacity_kwh": capacity_kwh,
               "nominal_voltage_v": nominal_voltage_v}  # fmt: skip
    optional = {"tyre", "wheel_radius_m"}
    asking = sys.stdin.isatty()
    if name is None:
        name = typer.prompt("name") if asking else None
    missing = [k for k, v in figures.items() if v is None and k not in optional]
    if figures["tyre"] is None and figures["wheel_radius_m"] is None:
        missing.append("tyre")
    for key in missing:
        if not asking:
            _fail(f"evsim init: --{key.replace('_', '-')} is not given (a spec-sheet figure; see 'evsim init --help')")
        figures[key] = typer.prompt(key.replace("_", " "), type=str if key == "tyre" else float)
    if name is None:
        _fail("evsim init: --name is not given")
    if os.path.lexists(out):
        _fail(f"{out}: exists; evsim init never writes over a file: give another name")
    try:
        text, _ = config_text(name, figures, "its spec sheet")
        write_file(out, text)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    typer.echo(f"wrote {out} (evsim validate {out} prints it resolved)")


@app.command()
def validate(
    files: Annotated[
        list[str], typer.Argument(metavar="CONFIG...", help="Config YAML files (or bundled config names) to check.")
    ],
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print only errors.")] = False,
) -> None:
    """Check vehicle configs and print each resolved spec as dotted paths (the names 'sweep' uses)."""
    failed = False
    for name in files:
        try:
            path = resources.config_path(name)
            spec = load_spec(path)
            check_driver_steps([spec], [str(path)])  # a forward run's step against its driver
        except EvsimError as exc:
            for problem in getattr(exc, "problems", [str(exc)]):  # every problem of a config, a line each
                typer.echo(f"evsim: error: {problem}", err=True)
            failed = True
            continue
        _warn_about(spec, str(path))
        if not quiet:
            typer.echo(f"# {path}: valid (sha256 {spec.content_hash()[:12]}); '# default': not in the config, "
                       "the default of docs/config.md")  # fmt: skip
            defaulted = defaulted_paths(spec, read_yaml(path))
            for key, value in flatten_spec(spec).items():
                typer.echo(f"{key}: {value}" + ("  # default" if key in defaulted else ""))
    if failed:
        raise typer.Exit(2)


cycles_app = typer.Typer(
    help="The drive cycles: list the bundled ones (no command), or import a GPS track as a cycle.",
    no_args_is_help=False,
    rich_markup_mode=None,
)
app.add_typer(cycles_app, name="cycles")


@cycles_app.callback(invoke_without_command=True)
def cycles(ctx: typer.Context) -> None:
    """List the bundled drive cycles with duration, distance, maximum and mean speed; or
    'evsim cycles import TRACK' to make a cycle of a GPS track."""
    if ctx.invoked_subcommand is not None:
        return
    aliases = {}
    for alias, name in ALIASES.items():
        aliases.setdefault(name, []).append(alias)
    rows = []
    for name in bundled_cycle_names():
        c = resolve_cycle(name)
        km = c.distance_m / units.M_PER_KM
        rows.append(
            [
                name,
                ", ".join(aliases.get(name, [])),
                f"{c.duration_s:g}",
                f"{km:.3f}",
                f"{c.speed_mps.max() * units.KMH_PER_MPS:.1f}",
                f"{km / c.duration_s * units.S_PER_H:.1f}",
            ]
        )
    headers = ["cycle", "aliases", "duration s", "distance km", "max km/h", "mean km/h"]
    typer.echo(tabulate(rows, headers=headers, disable_numparse=True))


def _column_option(channel: str, what: str):
    return Annotated[
        str | None,
        typer.Option(f"--{channel}", metavar="COLUMN[:UNIT]", help=f"The log's column of {what}.",
                     rich_help_panel="Columns of a vehicle log"),
    ]  # fmt: skip


class DischargeCurrent(StrEnum):
    auto = "auto"
    positive = "positive"
    negative = "negative"


@cycles_app.command("import")
def import_track(
    track: Annotated[
        Path,
        typer.Argument(
            metavar="LOG",
            help="A logged drive: a vehicle log (.csv, or .csv.gz: TU Munich's format, evsim's column names, or "
            "columns named by the options below) with the battery's voltage and current; or a GPS track (.gpx), "
            "or a CSV of time_s with latitude_deg and longitude_deg, or a speed column, or both, and optionally "
            "elevation_m.",
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", metavar="CSV", help="The cycle CSV to write. Default: LOG's name with -cycle.csv, here."
        ),
    ] = None,
    smooth_m: Annotated[
        float,
        typer.Option(
            "--smooth-m",
            min=0.0,
            max=tracks.MAX_SMOOTH_M,
            metavar="M",
            help="Window of the elevation's moving average along the road [m].",
        ),
    ] = tracks.SMOOTH_M,
    smooth_s: Annotated[
        float,
        typer.Option(
            "--smooth-s",
            min=0.0,
            max=tracks.MAX_SMOOTH_S,
            metavar="S",
            help="Window of the speed's moving average [s]; 0: none.",
        ),
    ] = 0.0,
    time: _column_option("time", "time (s or ms)") = None,
    speed: _column_option("speed", "speed (km/h, m/s or mph)") = None,
    height: _column_option("height", "height (m or ft)") = None,
    voltage: _column_option("voltage", "battery terminal voltage (V)") = None,
    current: _column_option("current", "battery current (A)") = None,
    soc: _column_option("soc", "state of charge (%)") = None,
    ambient: _column_option("ambient", "ambient temperature (C)") = None,
    battery_temperature: _column_option("battery-temperature", "battery temperature (C)") = None,
    aux: Annotated[
        list[str] | None,
        typer.Option(
            "--aux",
            metavar="COLUMN[:UNIT]",
            help="An auxiliary load the log measured (W or kW), added to "
            "the cycle's aux_power_w; may be given more than once.",
            rich_help_panel="Columns of a vehicle log",
        ),
    ] = None,
    leave_out: Annotated[
        list[str] | None,
        typer.Option(
            "--leave-out",
            metavar="heater|aircon|aux_N",
            help="A measured auxiliary load not to put in the cycle's aux_power_w; may be given more than once.",
            rich_help_panel="Columns of a vehicle log",
        ),
    ] = None,
    discharge_current: Annotated[
        DischargeCurrent,
        typer.Option(
            "--discharge-current",
            metavar="auto|positive|negative",
            help="The sign the log gives a discharging current; auto: decided from "
            "the drive (said in the cycle's header).",
            rich_help_panel="Columns of a vehicle log",
        ),
    ] = DischargeCurrent.auto,
    force: Annotated[bool, typer.Option("--force", help="Replace CSV if it exists (never LOG itself).")] = False,
    quiet: QuietOption = False,
) -> None:
    """Make a drive cycle of a logged drive or a GPS track: speed from the log or the positions (a
    monotone cubic through the fixes), the height carried along the road and smoothed, jumps,
    spikes, stops and gaps found and reported; a vehicle log's measured auxiliary loads as
    aux_power_w and its battery voltage, current, terminal energy, SOC and temperatures as
    measured_* columns, which 'evsim run' compares with its simulation. Writes a cycle CSV that
    --cycle takes, and prints its statistics."""
    from evcli.inputs import drive_logs  # a vehicle log's reader: only an import pays for it

    named = {"time": time, "speed": speed, "height": height, "voltage": voltage, "current": current, "soc": soc,
             "ambient": ambient, "battery_temperature": battery_temperature}  # fmt: skip
    choices = [drive_logs.parse_choice(channel, text) for channel, text in named.items() if text is not None]
    choices += [drive_logs.parse_choice(f"aux_{i}", text) for i, text in enumerate(aux or [], start=1)]
    target = out if out is not None else Path(f"{drive_logs.log_stem(track)}-cycle.csv")
    try:
        check_import_target(track, target, force)
        imported = drive_logs.import_log(track, target.stem, choices, discharge_current.value, smooth_m, smooth_s,
                                         tuple(leave_out or ()))  # fmt: skip
        write_file(target, tracks.cycle_csv(imported, track.name, target))
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    for note in imported.cycle.notes:
        typer.echo(f"evsim: note: {note}", err=True)
    if not quiet:
        typer.echo(tabulate(imported.summary_rows(), headers=[f"cycle {target.stem}", ""], disable_numparse=True))
        typer.echo(f"wrote {target}")


def _interrupted(written_before: int) -> int:
    written = committed_folders()[written_before:]  # by this command
    if written:
        typer.echo(f"evsim: interrupted after the results were written to {written[-1]}", err=True)
    else:
        typer.echo("evsim: interrupted; no results were written", err=True)
    return 130


def _internal_error(exc: Exception) -> int:
    """One line for a bug in evsim (exit 3, never 1, which means an invalid vehicle result); the
    traceback goes to a file it names, or to stderr with EVSIM_DEBUG=1."""
    if os.environ.get("EVSIM_DEBUG") == "1":
        traceback.print_exception(exc)
        return INTERNAL_ERROR
    where = "set EVSIM_DEBUG=1 to see the traceback"
    try:
        fd, log = tempfile.mkstemp(prefix="evsim-internal-error-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8", errors="backslashreplace") as f:
            traceback.print_exception(exc, file=f)
        where = f"the traceback is in {log}"
    except OSError:
        pass
    message = resources.readable(str(exc).splitlines()[0] if str(exc) else "")[:200]
    typer.echo(f"evsim: internal error: {type(exc).__name__}: {message} ({where}; please report it)", err=True)
    return INTERNAL_ERROR


def _usage_error(exc: typer.TyperException) -> int:
    """An option or argument the command line cannot take, as one line (typer's own is a box)."""
    ctx = getattr(exc, "ctx", None)
    if ctx is not None and exc.format_message() == ctx.get_help():  # `evsim` alone: its help
        typer.echo(exc.format_message(), err=True)
        return 2
    command = ctx.command_path if ctx is not None else "evsim"
    message = " ".join(exc.format_message().split())
    typer.echo(f"evsim: error: {message} (see '{command} --help')", err=True)
    return 2


def _silence_stdout() -> None:
    """After a write to stdout failed: send what is left to /dev/null, so that Python's flush at
    exit does not fail again with a traceback of its own."""
    with suppress(OSError, ValueError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def run_cli(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default: sys.argv[1:]); return its exit code."""
    written_before = len(committed_folders())
    try:
        code = app(args=argv, prog_name="evsim", standalone_mode=False)
        code = code if isinstance(code, int) else 0
        return _interrupted(written_before) if code == 130 else code  # typer's answer to Ctrl-C (or SIGTERM)
    except typer.TyperException as exc:  # a usage error: an unknown option, a bad choice
        return _usage_error(exc)
    except (KeyboardInterrupt, typer.Abort):
        return _interrupted(written_before)
    except OSError as exc:  # outside what a command reports itself: stdout, stderr
        _silence_stdout()
        name = exc.filename or "standard output"
        written = committed_folders()[written_before:]
        if written:  # the results are whole: only what was to be printed about them is lost
            typer.echo(
                f"evsim: error: wrote {written[-1]}, whole, but cannot write to {name}: {exc.strerror or exc}", err=True
            )
            return PRINT_FAILED
        typer.echo(f"evsim: error: cannot write to {name}: {exc.strerror or exc}; nothing was written", err=True)
        return 2
    except Exception as exc:
        return _internal_error(exc)


def main() -> None:
    """The command line of this process (the console script is ``evcli.main``, which comes here)."""
    interrupts.install()
    code = run_cli()
    interrupts.ignore()  # the command is done: an interrupt now would only spoil its exit code
    sys.exit(code)


if __name__ == "__main__":
    main()
