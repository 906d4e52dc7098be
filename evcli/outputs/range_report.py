"""Outputs of a range test (``evsim range``): range.json, range.md and the SOC-vs-distance figure."""

from __future__ import annotations

import json

from evcli import __version__, units
from evcli.inputs.resources import printable
from evcli.inputs.spec import flatten_spec
from evcli.outputs.folders import RANGE_SCHEMA
from evcli.outputs.run_report import fmt_figure, json_number, markdown_table, vehicle_document
from evcli.studies.range import EngineRange, RangeOutcome

RANGE_FIGURE = "soc_distance.png"


def engine_document(e: EngineRange) -> dict:
    """One engine's depletion drive as numbers (range.json, label.json)."""
    return {
        "end_reason": e.end_reason,
        "end": e.end_text,
        "end_time_s": e.end_time_s,
        "range_km": e.range_km,
        "range_mi": e.range_mi,
        "repetitions_completed": e.repetitions_completed,
        "net_battery_energy_kwh": e.net_battery_energy_kwh,
        "usable_energy_kwh": e.usable_energy_kwh,
        "wall_energy_kwh": json_number(e.wall_energy_kwh),
        "consumption_kwh_per_100km": json_number(e.consumption_kwh_per_100km),
        "repetitions": [
            {
                "number": r.number,
                "complete": r.complete,
                "distance_km": r.distance_km,
                "net_battery_energy_kwh": r.net_battery_energy_kwh,
                "consumption_kwh_per_100km": json_number(r.consumption_kwh_per_100km),
                "start_soc_pct": r.start_soc_pct,
                "end_soc_pct": r.end_soc_pct,
            }
            for r in e.repetitions
        ],
    }


def range_document(outcome: RangeOutcome) -> dict:
    unit = outcome.unit
    return {
        "schema": RANGE_SCHEMA,
        "evsim_version": __version__,
        "vehicle": vehicle_document(outcome.spec, outcome.config_label),
        "repetition": {
            "cycles": unit.name,
            "sha256": unit.content_hash(),
            "duration_s": unit.duration_s,
            "distance_km": unit.distance_m / units.M_PER_KM,
            "height_change_m": outcome.height_change_m,
            "height_energy_share_pct": 100 * outcome.height_energy_share,
            "height_note": outcome.height_note,
        },
        "inputs": flatten_spec(outcome.spec),
        "methods": {method: engine_document(e) for method, e in outcome.engines.items()},
    }


def range_markdown(outcome: RangeOutcome, figures: list[str] = ()) -> str:
    """The range report: the result of each engine side by side, then each repetition."""
    spec, unit = outcome.spec, outcome.unit
    methods = list(outcome.engines)
    lines = [
        f"# evsim range test: {printable(spec.name)} on {printable(unit.name)} repeated",
        "",
        f"evsim {__version__}; config `{printable(outcome.config_label)}` (sha256 `{spec.content_hash()[:12]}`). "
        f"One repetition: {printable(unit.name)}, {unit.duration_s:g} s, {unit.distance_m / units.M_PER_KM:.3f} km. "
        "The repetitions are one drive, from the initial SOC, with no soak between them (nothing is drawn "
        "while the vehicle is off); each engine drives until it can go no further (SAE J1634 single-cycle test).",
        "",
    ]
    if outcome.height_note:
        lines += [f"Note: {outcome.height_note}.", ""]
    figures_of = [  # label, unit, the engine's figure as text
        ("Range", "km", lambda e: fmt_figure(e.range_km, 2)),
        ("Range", "mi", lambda e: fmt_figure(e.range_mi, 2)),
        ("Repetitions completed", "", lambda e: str(e.repetitions_completed)),
        ("Drive time", "s", lambda e: fmt_figure(e.end_time_s, 0)),
        ("Battery energy used (SOC drop)", "kWh", lambda e: fmt_figure(e.net_battery_energy_kwh, 3)),
        ("Usable energy (initial SOC to the floor)", "kWh", lambda e: fmt_figure(e.usable_energy_kwh, 3)),
        ("Energy from the wall (through the charger)", "kWh", lambda e: fmt_figure(e.wall_energy_kwh, 3)),
        ("Consumption over the drive", "kWh/100 km", lambda e: fmt_figure(e.consumption_kwh_per_100km, 3)),
    ]
    rows = [(label, unit, *[text(outcome.engines[m]) for m in methods]) for label, unit, text in figures_of]
    lines += ["## Result", "", *markdown_table(rows, ["", "unit", *methods])]
    for m in methods:
        e = outcome.engines[m]
        lines.append(f"- {m}: the drive ended after {fmt_figure(e.end_time_s, 0)} s because {e.end_text}.")
    lines += [""]
    for m in methods:
        e = outcome.engines[m]
        rows = [
            (
                str(r.number),
                "yes" if r.complete else "cut short",
                fmt_figure(r.distance_km, 3),
                fmt_figure(r.start_soc_pct, 2),
                fmt_figure(r.end_soc_pct, 2),
                fmt_figure(r.net_battery_energy_kwh, 4),
                fmt_figure(r.consumption_kwh_per_100km, 3),
            )
            for r in e.repetitions
        ]
        headers = ["repetition", "complete", "km", "SOC at start %", "SOC at end %", "battery kWh", "kWh/100 km"]
        lines += [f"## Each repetition, {m}", "", *markdown_table(rows, headers)]
    if figures:
        lines += ["## Figure", "", f"![State of charge against distance, each repetition marked]({figures[0]})", ""]
    return "\n".join(lines).rstrip() + "\n"


def range_folder_files(outcome: RangeOutcome, plots: bool = True) -> dict:
    """Every file of a range folder: range.md, range.json and (``plots``) the figure."""
    figures = {}
    if plots:
        from evcli.outputs.figures import range_figure

        figures = {RANGE_FIGURE: range_figure(outcome)}
    return {
        "range.md": range_markdown(outcome, list(figures)),
        "range.json": json.dumps(range_document(outcome), indent=2) + "\n",
        **figures,
    }
