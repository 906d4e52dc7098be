"""The evsim command line: the only module that prints or exits.

Exit codes: 0 all fine; 1 a run finished but its result is not a valid cycle result; 2 bad input,
bad options or an internal error. User errors are one line on stderr, never a traceback.
"""

from __future__ import annotations

import sys
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from tabulate import tabulate

from evcli import __version__, units
from evcli.cycles import ALIASES, bundled_cycle_names, resolve_cycle
from evcli.errors import ConfigError, EvsimError
from evcli.output import write_folder
from evcli.report import report_markdown, summary_json, trace_csv
from evcli.resources import bundled_dir
from evcli.runner import run_vehicle
from evcli.spec import flatten_spec, load_spec

app = typer.Typer(
    help="evsim: energy use of a battery-electric vehicle over a drive cycle, simulated backward "
    "(quasi-static) and forward (driver in the loop).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


class Method(StrEnum):
    both = "both"
    forward = "forward"
    backward = "backward"


def _fail(message: str, code: int = 2) -> None:
    typer.echo(f"evsim: error: {message}", err=True)
    raise typer.Exit(code)


def resolve_config_path(name_or_path: str) -> Path:
    """A config file by path, or a bundled config by bare name (``focus``)."""
    path = Path(name_or_path)
    if path.exists() or "/" in name_or_path or path.suffix:
        return path
    bundled = bundled_dir("configs") / f"{name_or_path}.yaml"
    if bundled.exists():
        return bundled
    names = ", ".join(sorted(p.stem for p in bundled_dir("configs").glob("*.yaml")))
    raise ConfigError(f"{name_or_path}: config file not found (bundled configs: {names})")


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
    config: Annotated[str, typer.Argument(help="Vehicle config YAML, or the name of a bundled config (focus).")],
    cycle: Annotated[
        str,
        typer.Option(
            "--cycle", "-c", help="Bundled cycle name (see 'evsim cycles'; wltp = wltc = WLTC class 3b) or a CSV path."
        ),
    ],
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Output folder. Default: outputs/<config>-<cycle>.")
    ] = None,
    method: Annotated[Method, typer.Option("--method", "-m", help="Which engines to run.")] = Method.both,
    force: Annotated[
        bool, typer.Option("--force", help="Replace an existing --out folder even if it is not an evsim run.")
    ] = False,
    allow_invalid: Annotated[
        bool,
        typer.Option(
            "--allow-invalid", help="Exit 0 even when the vehicle cannot follow the cycle (the report still says so)."
        ),
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")] = False,
) -> None:
    """Simulate one vehicle over one cycle; write forward.csv, backward.csv, report.md and summary.json.

    Exit code 0 on a valid result, 1 when the vehicle could not follow the cycle (unless
    --allow-invalid), 2 on bad input.
    """
    try:
        config_path = resolve_config_path(config)
        spec = load_spec(config_path)
        drive_cycle = resolve_cycle(cycle)
        methods = ("backward", "forward") if method is Method.both else (method.value,)
        target = out if out is not None else Path("outputs") / f"{config_path.stem}-{drive_cycle.name}"
        outcome = run_vehicle(spec, config, drive_cycle, methods)
        files = {f"{m}.csv": trace_csv(outcome.trace(m)) for m in methods}
        files["report.md"] = report_markdown(outcome)
        files["summary.json"] = summary_json(outcome)
        replaced = write_folder(target, files, force=force)
    except EvsimError as exc:
        _fail(str(exc), exc.exit_code)
    if replaced and not quiet:
        typer.echo(f"evsim: replaced the earlier results in {target}", err=True)
    if not quiet:
        rows = []
        for m in methods:
            s = outcome.summary(m)
            rows.append(
                [
                    m,
                    f"{s['distance_km']:.3f}",
                    f"{s['final_soc_pct']:.2f}",
                    f"{s['net_battery_energy_kwh']:.4f}",
                    f"{s['consumption_kwh_per_100km']:.2f}",
                    f"{s['regen_efficiency_pct']:.1f}",
                ]
            )
        typer.echo(f"{spec.name} on {drive_cycle.name}")
        headers = ["method", "km", "final SOC %", "net kWh", "kWh/100 km", "regen eff %"]
        typer.echo(tabulate(rows, headers=headers, disable_numparse=True))
        typer.echo(f"wrote {target}/ ({', '.join(files)})")
    if not outcome.valid:
        for problem in outcome.problems:
            typer.echo(f"evsim: not a valid cycle result: {problem}", err=True)
        if not allow_invalid:
            raise typer.Exit(1)


@app.command()
def validate(
    files: Annotated[list[str], typer.Argument(help="Config YAML files (or bundled config names) to check.")],
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print only errors.")] = False,
) -> None:
    """Check vehicle configs and print each resolved spec as dotted paths (the names 'sweep' uses)."""
    failed = False
    for name in files:
        try:
            path = resolve_config_path(name)
            spec = load_spec(path)
        except EvsimError as exc:
            typer.echo(f"evsim: error: {exc}", err=True)
            failed = True
            continue
        if not quiet:
            typer.echo(f"# {path}: valid (sha256 {spec.content_hash()[:12]})")
            for key, value in flatten_spec(spec).items():
                typer.echo(f"{key}: {value}")
    if failed:
        raise typer.Exit(2)


@app.command()
def cycles() -> None:
    """List the bundled drive cycles with duration, distance, maximum and mean speed."""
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


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except KeyboardInterrupt:
        typer.echo("evsim: interrupted; no results were written", err=True)
        sys.exit(130)


if __name__ == "__main__":
    main()
