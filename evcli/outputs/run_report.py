"""Outputs of a run: trace CSVs, summary.json and the markdown energy report."""

from __future__ import annotations

import io
import json
import math
from functools import partial

import numpy as np
from tabulate import tabulate

from evcli import __version__, units
from evcli.engine.assembly import assemble
from evcli.engine.summary import LOSS_COLUMNS, motor_peaks
from evcli.engine.trace import TRACE_COLUMNS
from evcli.inputs.resources import printable
from evcli.inputs.spec import flatten_spec, plausibility_warnings
from evcli.outputs.folders import RUN_SCHEMA
from evcli.studies.run import RunOutcome, limit_episodes

# (summary key, label, unit, decimals) of the side-by-side table
COMPARISON_ROWS = [
    ("distance_km", "Distance", "km", 3),
    ("duration_s", "Duration", "s", 0),
    ("final_soc_pct", "Final SOC", "%", 2),
    ("soc_drop_pct", "SOC drop", "% points", 3),
    ("battery_energy_out_kwh", "Battery energy out", "kWh", 4),
    ("battery_energy_in_kwh", "Battery energy in (charged by regen)", "kWh", 4),
    ("regen_energy_kwh", "Regenerated energy (inverter DC side)", "kWh", 4),
    ("net_battery_energy_kwh", "Net battery energy (SOC drop x capacity)", "kWh", 4),
    ("net_terminal_energy_kwh", "Net energy at the battery terminals", "kWh", 4),
    ("consumption_kwh_per_100km", "Consumption (net battery energy)", "kWh/100 km", 3),
    ("consumption_wh_per_mi", "Consumption (net battery energy)", "Wh/mi", 1),
    ("wall_consumption_kwh_per_100km", "Consumption from the wall (through the charger)", "kWh/100 km", 3),
    ("wall_consumption_wh_per_mi", "Consumption from the wall (through the charger)", "Wh/mi", 1),
    ("wheel_traction_energy_kwh", "Traction energy at the wheels", "kWh", 4),
    ("available_braking_energy_kwh", "Available braking energy (eq. 4)", "kWh", 4),
    ("regen_efficiency_pct", "Regen efficiency (eq. 3)", "%", 2),
    ("motor_loss_kwh", "Motor loss (eq. 7, or the map)", "kWh", 4),
    ("inverter_loss_kwh", "Inverter loss (and the drive-on loss, if any)", "kWh", 4),
    ("transmission_loss_kwh", "Transmission loss (eqs. 11-12)", "kWh", 4),
    ("battery_loss_kwh", "Battery loss (I^2 R)", "kWh", 4),
    ("friction_brake_kwh", "Friction brakes", "kWh", 4),
    ("aux_energy_kwh", "Auxiliaries", "kWh", 4),
    ("range_km", "Range (see the basis below)", "km", 1),
]
RANGE_BASIS = {0.0: "projected over the window", 1.0: "at the SOC floor"}

LEDGER_ROWS = [
    ("wheel_energy_kwh", "Wheel energy (net, traction minus braking)"),
    ("friction_brake_kwh", "+ friction brakes"),
    ("transmission_loss_kwh", "+ transmission loss"),
    ("motor_loss_kwh", "+ motor loss"),
    ("inverter_loss_kwh", "+ inverter loss (and the drive-on loss)"),
    ("battery_loss_kwh", "+ battery loss"),
    ("aux_energy_kwh", "+ auxiliaries"),
]

# Paper Table 1, by the dotted path of our spec: a config is the paper's vehicle when these agree
PAPER_TABLE_1 = {
    "body.mass_kg": 1700.0,
    "road_load.drag_coefficient": 0.26,
    "road_load.frontal_area_m2": 2.42,
    "road_load.rolling_resistance_coefficient": 0.013,
    "wheels.radius_m": 0.321,
    "transmission.gear_ratio": 7.82,
    "motor.max_torque_nm": 250.0,
    "motor.max_power_kw": 107.0,
    "motor.copper_loss_coeff_w_per_nm2": 0.12,
    "motor.iron_loss_coeff_w_per_rad_s": 0.01,
    "motor.windage_loss_coeff_w_per_rad3_s3": 1.2e-5,
    "battery.capacity_kwh": 23.0,
    "battery.open_circuit_voltage_v": 350.0,
    "battery.internal_resistance_ohm": 0.1,
    "battery.initial_soc_pct": 80.7,
}
PAPER_CAPACITY_KWH = PAPER_TABLE_1["battery.capacity_kwh"]
PAPER_INITIAL_SOC_PCT = PAPER_TABLE_1["battery.initial_soc_pct"]
# Paper Table 2 (UDDS): our summary key -> (label, the paper's value, its unit as printed)
PAPER_TABLE_2 = {
    "distance_km": ("Distance", 11.99, "km"),
    "final_soc_pct": ("SOC at the end of the cycle", 74.3, "%"),
    "net_battery_energy_kwh": ("Energy consumed", 2209.0, "kWh (sic)"),
    "motor_loss_kwh": ("Power loss in the electric motor", 0.429, "kWh"),
    "transmission_loss_kwh": ("Transmission power loss", 0.221, "kWh"),
    "battery_loss_kwh": ("Battery power loss", 0.0324, "kWh"),
}


def fmt_figure(value: float, decimals: int) -> str:
    """A figure to ``decimals`` places; n/a where it is not defined, and never a negative zero."""
    if value is None or not math.isfinite(value):
        return "n/a"
    if abs(value) < 0.5 * 10.0**-decimals:
        value = 0.0  # rounds to zero: no '-0.0000'
    return f"{value:.{decimals}f}"


def fmt_scientific(value: float) -> str:
    """A small figure such as a residual in scientific notation; n/a where it is not defined."""
    return f"{value:.2e}" if value is not None and math.isfinite(value) else "n/a"


def json_number(value: float):
    return float(value) if math.isfinite(value) else None


CSV_ROWS_PER_BLOCK = 10_000  # a long trace is formatted block by block: memory stays bounded (~10 MB a block)
UNDEFINED_TOKENS = ("-inf", "inf", "nan")  # what %g writes for a value that is not finite


def csv_numbers(numbers: np.ndarray, fmt) -> str:
    """Rows of numbers as CSV lines (``fmt`` one printf format for every column, or one a column,
    as numpy's savetxt takes them, with the same text), a value that is not finite (undefined,
    or beyond a float) as a blank cell: evsim never writes NaN or inf. The whole block is
    formatted by one ``%`` of a row format repeated, not row by row (half savetxt's time)."""
    formats = [fmt] * numbers.shape[1] if isinstance(fmt, str) else list(fmt)
    row = ",".join(formats) + "\n"
    text = (row * numbers.shape[0]) % tuple(numbers.ravel().tolist())
    if np.all(np.isfinite(numbers)):
        return text
    text = "\n" + text  # every cell now follows a comma or a newline
    for token in UNDEFINED_TOKENS:  # a whole cell: %g writes nothing else that starts so
        text = text.replace("," + token, ",").replace("\n" + token, "\n")
    return text[1:]


def write_trace_csv(columns: dict[str, np.ndarray], file) -> None:
    """One vehicle's trace as CSV into an open text file: the TRACE_COLUMNS header, one row per
    step (a value that came out infinite or undefined, in a run that is then invalid, blank)."""
    file.write(",".join(TRACE_COLUMNS) + "\n")
    rows = len(columns["time_s"])
    for first in range(0, rows, CSV_ROWS_PER_BLOCK):
        block = np.column_stack([columns[name][first : first + CSV_ROWS_PER_BLOCK] for name in TRACE_COLUMNS])
        file.write(csv_numbers(block, "%.7g"))


def trace_csv(columns: dict[str, np.ndarray]) -> str:
    """One vehicle's trace as CSV text (see :func:`write_trace_csv`)."""
    buffer = io.StringIO()
    write_trace_csv(columns, buffer)
    return buffer.getvalue()


def vehicle_document(spec, config_label: str) -> dict:
    """Which vehicle a result is of: its name, its config and the SHA-256 of its resolved spec."""
    return {"name": spec.name, "config": config_label, "config_sha256": spec.content_hash()}


def summary_document(outcome: RunOutcome) -> dict:
    """The machine-readable summary (summary.json)."""
    cycle = outcome.cycle
    return {
        "schema": RUN_SCHEMA,
        "evsim_version": __version__,
        "vehicle": vehicle_document(outcome.spec, outcome.config_label),
        "cycle": {
            "name": cycle.name,
            "sha256": cycle.content_hash(),
            "duration_s": cycle.duration_s,
            "distance_km": cycle.distance_m / units.M_PER_KM,
        },
        "time_step_s": {m: outcome.time_step_s(m) for m in outcome.results},
        "inputs": flatten_spec(outcome.spec),  # the resolved spec: every field, defaults filled in
        "valid": outcome.valid,
        "problems": outcome.problems,
        "j2951": {"forward": {k: json_number(v) for k, v in j.items()}} if (j := outcome.j2951) else {},
        "measured": outcome.measured.document() if outcome.measured else {},
        "power": {m: {k: json_number(v) for k, v in outcome.power_figures(m).items()} for m in outcome.results},
        "validity": {
            method: {"valid": outcome.method_valid(method), "problems": outcome.method_problems.get(method, [])}
            for method in outcome.results
        },
        "methods": {
            method: {key: json_number(value) for key, value in outcome.summary(method).items()}
            for method in outcome.results
        },
    }


def run_folder_files(outcome: RunOutcome, plots: bool = True) -> dict:
    """Every file of a run folder: <method>.csv (written when the folder is, straight to disk),
    report.md, summary.json and (``plots``) the figures, which report.md embeds."""
    figures = {}
    if plots:
        from evcli.outputs.figures import run_figures  # matplotlib: only a run that draws pays for it

        figures = run_figures(outcome)
    files: dict = {f"{m}.csv": partial(_write_trace_of, outcome, m) for m in outcome.results}
    files["report.md"] = report_markdown(outcome, list(figures))
    files["summary.json"] = summary_json(outcome)
    return {**files, **figures}


def _write_trace_of(outcome: RunOutcome, method: str, file) -> None:
    write_trace_csv(outcome.trace(method), file)


def summary_json(outcome: RunOutcome) -> str:
    return json.dumps(summary_document(outcome), indent=2, sort_keys=False) + "\n"


def report_markdown(outcome: RunOutcome, figures: list[str] = ()) -> str:
    """The energy report (report.md); ``figures`` are PNG names beside it, embedded in order."""
    spec, cycle = outcome.spec, outcome.cycle
    methods = list(outcome.results)
    lines = [
        f"# evsim energy report: {spec.name} on {printable(cycle.name)}",
        "",
        f"evsim {__version__}; config `{printable(outcome.config_label)}` (sha256 `{spec.content_hash()[:12]}`); "
        f"cycle `{printable(cycle.name)}` (sha256 `{cycle.content_hash()[:12]}`).",
        "",
    ]
    lines += _headline(outcome, methods)
    if outcome.valid:
        lines += ["**Valid cycle result**: the vehicle followed the cycle within its limits.", ""]
    else:
        lines += ["**Not a valid cycle result**:", ""] + [f"- {p}" for p in outcome.problems] + [""]
    notes = [*plausibility_warnings(spec, outcome.config_label), *cycle.notes]
    if notes:
        lines += ["Notes on the input:", "", *[f"- {note}" for note in notes], ""]
    lines += _vehicle_section(outcome) + _cycle_section(outcome) + _comparison_section(outcome, methods)
    lines += _power_section(outcome, methods) + _soc_floor_section(outcome, methods)
    if "forward" in outcome.results:
        lines += _tracking_section(outcome)
    if outcome.measured:
        lines += _measured_section(outcome.measured, methods)
    lines += _limits_section(outcome, methods) + _ledger_section(outcome, methods)
    if cycle.name == "udds" and is_paper_vehicle(spec):
        lines += _paper_section(outcome, methods)
    lines += _inputs_section(outcome)
    if figures:
        from evcli.outputs.figures import FIGURE_CAPTIONS

        lines += ["## Figures", ""]
        for name in figures:
            lines += [f"![{FIGURE_CAPTIONS.get(name, name)}]({name})", ""]
    return "\n".join(lines).rstrip() + "\n"


def headline_method(methods: list[str]) -> str:
    """The method a report leads with: backward, the cycle's own demand (README, "Which number to
    quote"), where it was run."""
    return "backward" if "backward" in methods else methods[0]


def _headline(outcome: RunOutcome, methods: list[str]) -> list[str]:
    """The report's answer, under its title: the consumption at the battery and from the wall, and
    the range (its validity follows)."""
    lead = headline_method(methods)
    s = outcome.summary(lead)
    others = [m for m in methods if m != lead]
    beside = "".join(
        f"; {m} {_ratio_text(outcome.summary(m)['consumption_kwh_per_100km'], s['consumption_kwh_per_100km'], _apart)}"
        for m in others
    )
    wall = (
        f"**{fmt_figure(s['wall_consumption_kwh_per_100km'], 2)} kWh/100 km** from the wall "
        f"({fmt_figure(s['wall_consumption_wh_per_mi'], 1)} Wh/mi)"
        if math.isfinite(s["wall_consumption_kwh_per_100km"])
        else "from the wall n/a (the config has no charger)"
    )
    return [
        f"**Consumption** ({lead}{beside}): **{fmt_figure(s['consumption_kwh_per_100km'], 2)} kWh/100 km** at the "
        f"battery ({fmt_figure(s['consumption_wh_per_mi'], 1)} Wh/mi), {wall}.",
        "",
        f"**Range**: **{fmt_figure(s['range_km'], 1)} km** ({RANGE_BASIS[s['range_at_soc_floor']]}).",
        "",
    ]


# (power_figures key, label, unit, decimals) of the report's power and current table
POWER_ROWS = [
    ("battery_power_peak_kw", "Battery power, peak (discharging)", "kW", 1),
    ("battery_charge_power_peak_kw", "Battery power, peak (charging)", "kW", 1),
    ("battery_power_rms_kw", "Battery power, RMS", "kW", 2),
    ("battery_current_peak_a", "Battery current, peak (discharging)", "A", 1),
    ("battery_charge_current_peak_a", "Battery current, peak (charging)", "A", 1),
    ("battery_current_rms_a", "Battery current, RMS", "A", 1),
    ("c_rate_peak_per_h", "C-rate, peak (current / capacity)", "1/h", 2),
    ("c_rate_rms_per_h", "C-rate, RMS", "1/h", 2),
    ("motor_torque_limited_s", "Driving at the motor's torque limit", "s", 1),
    ("motor_power_limited_s", "Driving at the motor's power limit", "s", 1),
    ("drivetrain_efficiency_pct", "Drivetrain efficiency, driving (wheel / DC into the drive)", "%", 1),
    ("motor_speed_max_rpm", "Motor speed, highest", "rpm", 0),
]


def _power_section(outcome: RunOutcome, methods: list[str]) -> list[str]:
    figures = {m: outcome.power_figures(m) for m in methods}
    rows = [[label, unit, *(fmt_figure(figures[m][key], decimals) for m in methods)]
            for key, label, unit, decimals in POWER_ROWS]  # fmt: skip
    limited = [fmt_figure(outcome.summary(m)["battery_power_limited_s"], 1) for m in methods]
    rows.append(["Driving at the battery's power limit (eq. 15)", "s", *limited])
    return ["## Power and current", "", *markdown_table(rows, ["Quantity", "Unit", *methods])]


def _inputs_section(outcome: RunOutcome) -> list[str]:
    """Every field of the resolved spec, as ``evsim validate`` prints it (a table by its size and
    range: its values are in summary.json)."""
    rows = [(f"`{path}`", _input_text(value)) for path, value in flatten_spec(outcome.spec).items()]
    return ["## Inputs (the resolved config)", "", *markdown_table(rows, ["field", "value"])]


def _input_text(value) -> str:
    if isinstance(value, list):
        table = np.asarray(value, dtype=float)
        size = " x ".join(str(n) for n in table.shape)
        return f"a table of {size} values, {table.min():g} to {table.max():g}"
    return f"{value}"


def markdown_table(rows, headers) -> list[str]:
    return [tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True), ""]


def _vehicle_section(outcome: RunOutcome) -> list[str]:
    s = outcome.spec
    vehicle, driver, _ = assemble([s])
    peak_torque_nm, peak_power_w = motor_peaks(vehicle.motor)
    rows = [
        ("Mass", f"{s.body.mass_kg:g} kg"),
        *s.road_load.report_rows(vehicle.road_load),
        ("Tyre radius", f"{s.wheels.radius_m:g} m"),
        ("Gear ratio, efficiency", f"{s.transmission.gear_ratio:g}, {s.transmission.efficiency_pct:g} %"),
        ("Motor", f"{peak_torque_nm:.4g} N m, {peak_power_w / units.W_PER_KW:.4g} kW ({s.motor.kind})"),
        ("Battery", s.battery.report_text()),
        ("Battery temperature", s.battery_thermal.report_text(s.conditions)),
        ("Cabin", s.cabin.report_text(s.conditions)),
        (
            "SOC start / window",
            f"{s.battery.initial_soc_pct:g} % / {s.battery.soc_min_pct:g}-{s.battery.soc_max_pct:g} %",
        ),
        ("Auxiliary load", _aux_text(s, vehicle)),
        ("Driver", s.driver.report_text(driver)),
    ]
    return ["## Vehicle", "", *markdown_table(rows, ["", ""])]


def _aux_text(spec, vehicle) -> str:
    text = f"{spec.auxiliaries.power_w:g} W"
    if spec.hvac is not None:
        h = spec.hvac
        hvac_w = float(vehicle.auxiliaries.power_w[0]) - spec.auxiliaries.power_w
        text += (
            f" + {hvac_w:.0f} W heating and cooling (outside {h.ambient_temp_c:g} C, cabin held at "
            f"{h.cabin_setpoint_c:g} C)"
        )
    return text


def _elevation_text(c) -> str:
    """A cycle's height profile: where it starts, how far it climbs and descends, where it ends."""
    profile_m = c.profile_m()
    rise_m = np.diff(profile_m)
    source = "from its elevation" if c.elevation_m is not None else "from its grade"
    return (
        f"climbs {rise_m[rise_m > 0].sum():.1f} m, descends {-rise_m[rise_m < 0].sum():.1f} m, ends "
        f"{profile_m[-1]:+.1f} m from its start ({source})"
    )


def _cycle_section(outcome: RunOutcome) -> list[str]:
    c = outcome.cycle
    steps = ", ".join(f"{m} {outcome.time_step_s(m):g} s" for m in outcome.results)
    rows = [
        ("Duration", f"{c.duration_s:g} s"),
        ("Distance", f"{c.distance_m / units.M_PER_KM:.4f} km"),
        (
            "Max / mean speed",
            f"{c.speed_mps.max() * units.KMH_PER_MPS:.2f} / "
            f"{c.distance_m / max(c.duration_s, 1e-9) * units.KMH_PER_MPS:.2f} km/h",
        ),
        ("Grade", _elevation_text(c) if c.has_grade else "flat"),
        ("Time steps", steps),
    ]
    if c.aux_power_w is not None:
        rows.insert(-1, ("Own auxiliary load (aux_power_w)", f"{c.aux_w.min():g} to {c.aux_w.max():g} W"))
    return ["## Cycle", "", *markdown_table(rows, ["", ""])]


def _comparison_section(outcome: RunOutcome, methods: list[str]) -> list[str]:
    both = len(methods) == 2
    headers = ["Quantity", "Unit", *methods] + (["forward - backward", "difference %"] if both else [])
    rows = []
    spec = outcome.spec
    for key, label, unit, decimals in [*COMPARISON_ROWS, *spec.battery_thermal.SUMMARY_ROWS, *spec.cabin.SUMMARY_ROWS]:
        values = [outcome.summary(m)[key] for m in methods]
        row = [label, unit, *(fmt_figure(v, decimals) for v in values)]
        if both:
            back, fwd = values
            diff = fwd - back
            rel = diff / abs(back) * 100 if math.isfinite(back) and abs(back) > 1e-12 else float("nan")
            row += [fmt_figure(diff, decimals + 1), fmt_figure(rel, 2)]
        rows.append(row)
    rows.append(["Range basis", "", *(RANGE_BASIS[outcome.summary(m)["range_at_soc_floor"]] for m in methods)])
    if outcome.spec.charger is None:
        wall = "The config gives no charger, so there is no figure from the wall (n/a)."
    else:
        wall = f"From the wall: the net battery energy put back through the charger ({outcome.spec.charger.kind})."
    note = (
        f"{wall} A published label figure (EPA, WLTP) is energy from the wall and compares with those rows; "
        "the net battery energy rows are the battery's own (DC)."
    )
    return ["## Backward and forward side by side", "", *markdown_table(rows, headers), note, ""]


def _soc_floor_section(outcome: RunOutcome, methods: list[str]) -> list[str]:
    """When and where the battery reached its floor, and what of the schedule was left undriven."""
    ended = [m for m in methods if outcome.summary(m)["range_at_soc_floor"] == 1.0]
    if not ended:
        return []
    rows = []
    for m in ended:
        s = outcome.summary(m)
        rows.append(
            [
                m,
                f"{s['soc_floor_time_s']:.1f}",
                f"{s['soc_floor_distance_km']:.3f}",
                f"{s['undriven_schedule_km']:.3f}",
                f"{s['undriven_schedule_s']:.1f}",
            ]
        )
    headers = ["method", "at t [s]", "at distance [km]", "schedule left [km]", "schedule left [s]"]
    return [
        "## The drive ended at the SOC floor",
        "",
        f"The battery reached the floor of its window ({outcome.spec.battery.soc_min_pct:g} %): from then on the "
        "vehicle has no traction, no auxiliaries and takes no charge. Every figure of this report covers what was "
        "driven up to that moment, and the range is the distance at the floor.",
        "",
        *markdown_table(rows, headers),
    ]


J2951_ROWS = [  # (key of drive_quality.j2951_ratings, label, unit)
    ("er_pct", "energy rating ER", "%"),
    ("dr_pct", "distance rating DR", "%"),
    ("eer_pct", "energy economy rating EER", "%"),
    ("ascr_pct", "absolute speed change rating ASCR", "%"),
    ("iwr_pct", "inertial work rating IWR", "%"),
    ("rmsse_kmh", "RMS speed error RMSSE (10 Hz, smoothed)", "km/h"),
]


def _tracking_section(outcome: RunOutcome) -> list[str]:
    s = outcome.summary("forward")
    rows = [
        ("RMS speed error", f"{s['speed_rms_error_kmh']:.3f} km/h"),
        ("Largest speed error", f"{s['speed_max_error_kmh']:.3f} km/h"),
        ("Inside the EPA band (2 mph, +/-1 s)", f"{s['epa_band_inside_pct']:.2f} % of the time"),
        (
            "Outside the EPA band",
            f"{s['epa_band_outside_s']:.1f} s in {s['epa_excursions']:.0f} excursion(s), "
            f"the longest {s['epa_longest_excursion_s']:.1f} s",
        ),
        ("Distance short of the schedule", f"{s['distance_short_km'] * 1000:.1f} m"),
        ("Battery at its power limit (eq. 15)", f"{s['battery_power_limited_s']:.1f} s"),
    ]
    j = outcome.j2951
    rows += [(f"SAE J2951 {label}", f"{fmt_figure(j[key], 2)} {unit}") for key, label, unit in J2951_ROWS]
    return [
        "## Forward tracking quality",
        "",
        *markdown_table(rows, ["", ""]),
        "The J2951 ratings are (driven - schedule) / schedule. A positive IWR or ASCR means the driver accelerated "
        "more, or more often, than the cycle asks (speed oscillation): inertial work the brakes or the regeneration "
        "must take back.",
        "EER is the change in traction energy per distance (before any regeneration) that the driving alone makes: "
        "the driver's share of the forward - backward difference, not the vehicle's.",
        "",
    ]


def _measured_section(comparison, methods: list[str]) -> list[str]:
    """What the car measured beside each method: the terminal energy, by speed band, the SOC drop
    and the terminal voltage (``studies.measured``)."""
    c = comparison
    rows = [("terminal energy, kWh", f"{c.measured_kwh:.4f}", *(f"{c.simulated_kwh[m]:.4f}" for m in methods)),
            ("difference, kWh", "", *(f"{c.difference_kwh(m):+.4f}" for m in methods)),
            ("difference, %", "", *(fmt_figure(c.difference_pct(m), 2) for m in methods)),
            ("SOC drop, %", fmt_figure(c.soc_drop_pct.get("measured", float("nan")), 2),
             *(fmt_figure(c.soc_drop_pct[m], 2) for m in methods))]  # fmt: skip
    if c.voltage_rms_error_v:
        rows.append(("terminal voltage error, RMS V", "", *(f"{c.voltage_rms_error_v[m]:.1f}" for m in methods)))
        rows.append(("terminal voltage error, largest V", "", *(f"{c.voltage_max_error_v[m]:.1f}" for m in methods)))
    band_rows = [
        (b["band"], f"{b['time_s']:.0f}", f"{b['distance_km']:.3f}", f"{b['measured_kwh']:.4f}",
         *(f"{b[f'{m}_kwh']:.4f}" for m in methods),
         *(fmt_figure((b[f"{m}_kwh"] / b["measured_kwh"] - 1.0) * 100.0 if b["measured_kwh"] else float("nan"), 1)
           for m in methods))
        for b in c.bands
    ]  # fmt: skip
    ambient = "" if c.ambient_c != c.ambient_c else f", ambient {c.ambient_c:.1f} C on average"
    return [
        "## Measured drive",
        "",
        f"What the car measured on this drive ({c.distance_km:.3f} km at {c.mean_speed_kmh:.1f} km/h on average"
        f"{ambient}) beside the simulation: the energy at the battery terminals (the log's integral of V I dt, "
        "positive = the battery delivered). The simulation starts at the config's SOC, so the SOC drops are "
        "compared, not the levels.",
        "",
        *markdown_table(rows, ["", "measured", *methods]),
        "By stretches of the drive (each interval of the cycle in the band of its mean speed; the bands sum to the "
        "whole):",
        "",
        *markdown_table(
            band_rows,
            [
                "speed",
                "time s",
                "km",
                "measured kWh",
                *(f"{m} kWh" for m in methods),
                *(f"{m} vs measured %" for m in methods),
            ],
        ),
    ]


def _limits_section(outcome: RunOutcome, methods: list[str]) -> list[str]:
    lines = ["## Where the vehicle could not do what the cycle asks", ""]
    any_found = False
    for method in methods:
        found = limit_episodes(outcome, method)
        if not found:
            continue
        any_found = True
        worst = "largest shortfall [N]" if method == "backward" else "largest speed error [km/h]"
        scale = 1.0 if method == "backward" else units.KMH_PER_MPS
        rows = [(f"{e.start_s:.1f}", f"{e.end_s:.1f}", f"{e.worst * scale:.1f}") for e in found]
        lines += [f"{method} (worst first):", "", *markdown_table(rows, ["from t [s]", "to t [s]", worst])]
    if not any_found:
        lines += ["Nowhere: no traction shortfall, no excursion from the EPA speed band.", ""]
    return lines


def _ledger_section(outcome: RunOutcome, methods: list[str]) -> list[str]:
    rows = []
    for key, label in LEDGER_ROWS:
        rows.append([label, *(fmt_figure(outcome.summary(m)[key], 6) for m in methods)])
    rows.append(["= sum", *(fmt_figure(_ledger_sum(outcome.summary(m)), 6) for m in methods)])
    rows.append(
        [
            "Battery energy (SOC drop x capacity)",
            *(fmt_figure(outcome.summary(m)["net_battery_energy_kwh"], 6) for m in methods),
        ]
    )
    rows.append(["Residual [kWh]", *(fmt_scientific(outcome.summary(m)["ledger_residual_kwh"]) for m in methods)])
    rows.append(
        [
            "Residual [% of battery energy out + in]",
            *(fmt_scientific(outcome.summary(m)["ledger_residual_pct"]) for m in methods),
        ]
    )
    mech = []
    aero, rolling = outcome.spec.road_load.TRACE_TERMS
    for key, label in [
        ("kinetic_change_kwh", "Kinetic energy change"),
        ("aero_work_kwh", f"+ {aero} work"),
        ("rolling_work_kwh", f"+ {rolling} work"),
        ("grade_work_kwh", "+ grade work (potential energy gained, m g dh)"),
        ("shortfall_energy_kwh", "- traction shortfall (not delivered)"),
        ("mechanical_residual_kwh", "Residual against the wheel energy"),
    ]:
        digits = ".2e" if key == "mechanical_residual_kwh" else ".6f"
        mech.append([label, *(f"{outcome.summary(m)[key]:{digits}}" for m in methods)])
    return [
        "## Energy ledger [kWh]",
        "",
        "Battery energy = wheel energy + every loss + auxiliaries. The battery side is the SOC drop (charge counting, "
        "eq. 17) times the capacity at V_oc; the other side adds the trace's power columns.",
        "",
        *markdown_table(rows, ["", *methods]),
        "Where the wheel energy went (road-load work over the distance driven):",
        "",
        *markdown_table(mech, ["", *methods]),
    ]


def _ledger_sum(s: dict) -> float:
    return s["wheel_energy_kwh"] + sum(s[k] for k in LOSS_COLUMNS) + s["aux_energy_kwh"]


def is_paper_vehicle(spec) -> bool:
    """Whether a spec's physical parameters are those of the paper's Table 1 (by content; a field
    of another kind, a table say, is not the paper's number)."""
    flat = flatten_spec(spec)

    def paper_value(path: str, value: float) -> bool:
        given = flat.get(path)
        return isinstance(given, int | float) and math.isclose(given, value, rel_tol=1e-9)

    return all(paper_value(path, value) for path, value in PAPER_TABLE_1.items())


def _apart(ratio: float) -> str:
    """A ratio of two figures as how far apart they are  [%]."""
    return f"{(ratio - 1.0) * units.PCT_PER_FRAC:+.1f} %"


def _ratio_text(numerator: float, denominator: float, text) -> str:
    """``text(numerator / denominator)``, or n/a where the ratio cannot be formed."""
    if not (math.isfinite(numerator) and math.isfinite(denominator)) or denominator == 0:
        return "n/a"
    return text(numerator / denominator)


def _distance_reason(outcome: RunOutcome, s: dict) -> str:
    schedule_km = outcome.cycle.distance_m / units.M_PER_KM
    driven = "; ".join(f"{m} drove {s[m]['distance_km']:.3f} km" for m in s)
    gap_m = max(abs(s[m]["distance_km"] - schedule_km) * 1000 for m in s)
    verdict = "within 0.5 % of it" if gap_m <= 5e-3 * schedule_km * 1000 else f"up to {gap_m:.0f} m off it"
    return f"The schedule is {schedule_km:.3f} km; {driven}: {verdict}."


def _paper_section(outcome: RunOutcome, methods: list[str]) -> list[str]:
    s = {m: outcome.summary(m) for m in methods}
    ref = s.get("forward", s[methods[0]])
    spec = outcome.spec
    throughput_kwh = ref["motor_mech_out_kwh"] + ref["motor_mech_in_kwh"]
    paper = {key: value for key, (_, value, _) in PAPER_TABLE_2.items()}
    paper_drop_pct = PAPER_INITIAL_SOC_PCT - paper["final_soc_pct"]
    paper_net_kwh = paper_drop_pct / 100 * PAPER_CAPACITY_KWH
    implied_eta = _ratio_text(paper["transmission_loss_kwh"], throughput_kwh, lambda r: f"about {(1 - r) * 100:.0f} %")
    battery_vs_paper = _ratio_text(
        ref["battery_loss_kwh"], paper["battery_loss_kwh"], lambda r: f"{(r - 1) * 100:+.0f} %"
    )
    reasons = {
        "distance_km": _distance_reason(outcome, s),
        "final_soc_pct": (
            f"Paper: {paper_drop_pct:.1f} points = {paper_net_kwh:.3f} kWh of {PAPER_CAPACITY_KWH:g} kWh. "
            f"Ours: {ref['soc_drop_pct']:.2f} points. The paper "
            "does not give the transmission and inverter efficiency, the aux load or regen limits; ours are the "
            "commented assumptions of configs/focus.yaml, none tuned to this figure."
        ),
        "net_battery_energy_kwh": (
            f"{paper['net_battery_energy_kwh']:g} kWh cannot come from a {PAPER_CAPACITY_KWH:g} kWh battery "
            f"(docs/model.md); the paper's own SOC drop gives {paper_net_kwh:.3f} kWh. We show our net battery energy."
        ),
        "motor_loss_kwh": (
            f"Eq. (7) with Table 1's k_c, k_i, k_w and C = {spec.motor.constant_loss_w:g} W gives this; "
            "our inverter loss "
            f"({ref['inverter_loss_kwh']:.3f} kWh) is kept apart. The paper's larger figure suggests its motor block "
            "(an efficiency map, per its section 2.2.4) or a constant loss C it does not state."
        ),
        "transmission_loss_kwh": (
            f"We assume eta_g = {spec.transmission.efficiency_pct:g} % (not in the paper). The paper's "
            f"{paper['transmission_loss_kwh']:g} kWh over the {throughput_kwh:.2f} kWh that pass our gearbox (both "
            f"ways) would mean eta_g of {implied_eta}."
        ),
        "battery_loss_kwh": (
            f"Same R_int = {spec.battery.internal_resistance_ohm:g} ohm and V_oc = "
            f"{spec.battery.open_circuit_voltage_v:g} V as the paper; ours differs from the paper's by "
            f"{battery_vs_paper}."
        ),
    }
    rows = []
    for key, (label, value, unit) in PAPER_TABLE_2.items():
        rows.append([label, f"{value:g} {unit}", *(fmt_figure(s[m][key], 4) for m in methods), reasons[key]])
    return [
        "## Against the paper's Table 2 (UDDS)",
        "",
        *markdown_table(rows, ["Quantity", "Paper", *methods, "Why they differ"]),
    ]
