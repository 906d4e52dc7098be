"""Outputs of ``evsim label``: label.json and label.md."""

from __future__ import annotations

import json

from evcli import __version__
from evcli.inputs.resources import printable
from evcli.inputs.spec import flatten_spec
from evcli.outputs.folders import LABEL_SCHEMA
from evcli.outputs.run_report import fmt_figure, json_number, markdown_table, vehicle_document
from evcli.studies.label import ADJUSTMENT_FACTOR, CITY_SHARE, KWH_PER_GALLON_EQUIVALENT, LABEL_CYCLES, LabelOutcome

# (section, key, label, unit, decimals) of the US table
US_ROWS = [
    (section, key, f"{title}: {what}", unit, decimals)
    for section, title in (("city", "City (UDDS)"), ("highway", "Highway (HWFET)"), ("combined", "Combined 55/45"))
    for key, what, unit, decimals in (
        ("dc_wh_per_mi", "unadjusted, from the battery", "Wh/mi", 1),
        ("wall_wh_per_mi", "unadjusted, from the wall", "Wh/mi", 1),
        ("adjusted_wall_wh_per_mi", f"label (adjusted x {ADJUSTMENT_FACTOR:g}), from the wall", "Wh/mi", 1),
        ("adjusted_wall_kwh_per_100mi", f"label (adjusted x {ADJUSTMENT_FACTOR:g}), from the wall", "kWh/100 mi", 2),
        ("adjusted_wall_kwh_per_100km", f"label (adjusted x {ADJUSTMENT_FACTOR:g}), from the wall", "kWh/100 km", 2),
        ("adjusted_wall_mpge", f"label (adjusted x {ADJUSTMENT_FACTOR:g})", "MPGe", 1),
        ("wall_mpge", "unadjusted", "MPGe", 1),
        ("range_mi", "range, unadjusted (depletion drive)", "mi", 1),
        ("adjusted_range_mi", f"range, label (adjusted x {ADJUSTMENT_FACTOR:g})", "mi", 1),
        ("adjusted_range_km", f"range, label (adjusted x {ADJUSTMENT_FACTOR:g})", "km", 1),
    )
]
WLTP_ROWS = [
    ("dc_kwh_per_100km", "WLTC class 3b: from the battery", "kWh/100 km", 2),
    ("wall_kwh_per_100km", "WLTC class 3b: from the wall", "kWh/100 km", 2),
    ("range_km", "WLTC class 3b: range (depletion drive)", "km", 1),
]


def label_document(outcome: LabelOutcome) -> dict:
    return {
        "schema": LABEL_SCHEMA,
        "evsim_version": __version__,
        "vehicle": vehicle_document(outcome.spec, outcome.config_label),
        "cycles": LABEL_CYCLES,
        "rules": {
            "adjustment_factor": ADJUSTMENT_FACTOR,
            "city_share": CITY_SHARE,
            "kwh_per_gallon_equivalent": KWH_PER_GALLON_EQUIVALENT,
        },
        "valid": not outcome.problems,
        "problems": outcome.problems,
        "inputs": flatten_spec(outcome.spec),
        "methods": {
            method: {
                section: {
                    key: value if isinstance(value, bool | str) else json_number(value)
                    for key, value in figures.items()
                }
                for section, figures in outcome.figures(method).items()
            }
            for method in outcome.methods
        },
    }


def label_markdown(outcome: LabelOutcome) -> str:
    spec, methods = outcome.spec, outcome.methods
    figures = {m: outcome.figures(m) for m in methods}
    lines = [
        f"# evsim label: {printable(spec.name)}",
        "",
        f"evsim {__version__}; config `{printable(outcome.config_label)}` (sha256 `{spec.content_hash()[:12]}`). "
        "Simulated, not measured: a window sticker's figures are the **label** rows (from the wall, adjusted); "
        "the EPA's test car list gives the unadjusted ones.",
        "",
    ]
    if outcome.problems:
        lines += ["**Not all figures are from valid cycle results** (marked `not valid` below):", ""]
        lines += [f"- {p}" for p in outcome.problems] + [""]
    else:
        lines += ["Every run behind these figures is a valid cycle result.", ""]

    def cell(method, section, key, decimals):
        text = fmt_figure(figures[method][section][key], decimals)
        return text if figures[method][section]["valid"] else f"{text} (not valid)"

    rows = [(label, unit, *[cell(m, section, key, d) for m in methods]) for section, key, label, unit, d in US_ROWS]
    lines += ["## United States", "", *markdown_table(rows, ["figure", "unit", *methods])]
    endings = "; ".join(
        f"{m} city {figures[m]['city']['range_end']}, highway {figures[m]['highway']['range_end']}" for m in methods
    )
    lines += [
        f"- Adjusted: consumption / {ADJUSTMENT_FACTOR:g}, fuel economy and range x {ADJUSTMENT_FACTOR:g}, the "
        "EPA's default for BEVs in place of the five-cycle tests.",
        f"- Combined: {CITY_SHARE:.0%} city, {1 - CITY_SHARE:.0%} highway; harmonic on MPGe and range, "
        "arithmetic on consumption (the same rule).",
        f"- MPGe: miles per {KWH_PER_GALLON_EQUIVALENT} kWh from the wall.",
        "- Range: each cycle driven again and again from a full charge (the top of the SOC window) until the "
        "vehicle could go no further "
        f"(`evsim range`, the SAE J1634 single-cycle test). How each ended: {endings}.",
        "",
    ]  # fmt: skip
    rows = [(label, unit, *[cell(m, "wltp", key, d) for m in methods]) for key, label, unit, d in WLTP_ROWS]
    lines += ["## WLTP", "", *markdown_table(rows, ["figure", "unit", *methods])]
    lines += ["The WLTP figures carry no adjustment factor.", ""]
    return "\n".join(lines).rstrip() + "\n"


def label_folder_files(outcome: LabelOutcome) -> dict:
    return {
        "label.md": label_markdown(outcome),
        "label.json": json.dumps(label_document(outcome), indent=2) + "\n",
    }
