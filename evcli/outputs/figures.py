"""Figures of a run, a batch and a sweep (PNG, matplotlib's Agg backend, no global pyplot state).

Every axis carries its quantity and unit, every figure a title, a legend where it has more than one
line. Plotting reads results and never changes them. Long traces are drawn from at most
``MAX_POINTS`` samples (every k-th one): at the size a figure is written, more points add nothing
visible.
"""

from __future__ import annotations

import io
import textwrap
from typing import TYPE_CHECKING

import numpy as np

from evcli import units
from evcli.engine.assembly import assemble
from evcli.engine.drive_quality import epa_band_mps
from evcli.engine.summary import motor_efficiency_pct
from evcli.inputs.resources import printable
from evcli.physics import powertrain

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MAX_POINTS = 1500
MAX_SWEEP_POINTS = 5000  # dots per sweep figure
SIZE_IN = (9.0, 4.2)
DPI = 110
COLORS = {"backward": "#1f77b4", "forward": "#d62728", "target": "#444444"}
# backward dashed over forward solid: where the two agree, both stay visible
STYLES = {"backward": {"linestyle": (0, (4, 2)), "linewidth": 1.0}, "forward": {"linestyle": "-", "linewidth": 0.8}}
TITLE_CHARACTERS = 100  # a title longer than this (a long vehicle or cycle name) goes on more lines
ERROR_AXIS_MARGIN = 1.3  # the speed-error axis reaches 30 % beyond the largest error
MIN_ERROR_AXIS_KMH = 0.001  # ... and at least this far: a drive that tracks exactly still gets an axis
CONTOUR_LABEL_AWAY = 0.12  # a contour is labelled where it lies farthest from the plot's edges, in shares of it
BATCH_PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
                 "#17becf", "#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd"]  # fmt: skip
BATCH_NAME_CHARACTERS = 34  # a vehicle's name in the batch figure's legend goes on lines of this length
SWEEP_MARKS = {"backward": "o", "forward": "^"}  # a sweep coloured by a parameter tells its methods by mark
LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.005, 1.0), "fontsize": 8, "borderaxespad": 0.0}  # beside the data
RUN_FIGURES = {
    "speed.png": "Target and actual speed with the EPA tolerance band, and the speed error",
    "pedals.png": "Accelerator and brake pedal",
    "soc.png": "State of charge",
    "voltage.png": "Battery terminal voltage",
    "current.png": "Battery current",
    "speed_power.png": "Speed and battery power (and the grade and the road's height, on a cycle that has one)",
    "energy.png": "Where the battery's net energy went",
    "motor_map.png": "Motor operating points over the torque-speed envelope and the motor's efficiency",
}
MEASURED_FIGURES = {  # a run over a measured drive draws these too
    "measured_energy.png": "Terminal energy along the drive, measured and simulated, with the speed",
    "measured_power.png": "Battery terminal power, measured and simulated (each second's mean)",
}
THERMAL_FIGURES = {  # a run whose pack or cabin has a temperature model draws this too
    "temperatures.png": "Temperatures of the pack and the cabin against the outside air, and what the cabin's "
    "heating and cooling and the pack's heater and chiller draw",
}
FIGURE_CAPTIONS = {**RUN_FIGURES, **MEASURED_FIGURES, **THERMAL_FIGURES}
MEASURED_COLOR = "#2ca02c"


def plain_text(text: str) -> str:
    """A user's text (a vehicle or cycle name) as matplotlib shows it literally: ``$`` would start
    mathtext, and a name like ``EV $\\foo$`` would crash the drawing."""
    return printable(text).replace("$", r"\$")


def _png(fig) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None}, pil_kwargs={"compress_level": 1})
    return buffer.getvalue()


def texts_outside(fig) -> list[str]:
    """The texts of a figure, drawn (its titles, axis and tick labels, legends, annotations), that
    reach beyond its edges, each as its text and its box in pixels; none in a figure whose every
    word can be read."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer, edges = canvas.get_renderer(), fig.bbox
    undrawn = _undrawn_tick_labels(fig)
    outside = []
    for text in fig.findobj(Text):
        if not (text.get_visible() and text.get_text().strip()) or id(text) in undrawn:
            continue
        box = text.get_window_extent(renderer)
        if box.x0 < edges.x0 - 0.5 or box.y0 < edges.y0 - 0.5 or box.x1 > edges.x1 + 0.5 or box.y1 > edges.y1 + 0.5:
            outside.append(f"{text.get_text()!r} at x {box.x0:.0f}-{box.x1:.0f}, y {box.y0:.0f}-{box.y1:.0f} px "
                           f"(figure {edges.width:.0f} x {edges.height:.0f})")  # fmt: skip
    return outside


def _undrawn_tick_labels(fig) -> set[int]:
    """The ids of the tick labels matplotlib does not draw: those of ticks beyond the axis's view."""
    undrawn = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            low, high = sorted(axis.get_view_interval())
            slack = 1e-9 * (high - low)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not low - slack <= tick.get_loc() <= high + slack:
                    undrawn |= {id(tick.label1), id(tick.label2)}
    return undrawn


def _thin(*arrays: np.ndarray) -> list[np.ndarray]:
    step = max(1, int(np.ceil(len(arrays[0]) / MAX_POINTS)))
    return [a[::step] for a in arrays]


def _figure(title: str, rows: int = 1, height_in: float | None = None) -> tuple:
    """A new figure of ``rows`` axes sharing x, ``height_in`` high, titled (a long title on
    lines of TITLE_CHARACTERS, the axes below them); and its axes."""
    lines = textwrap.wrap(title, TITLE_CHARACTERS) or [""]
    fig, axes = _new_figure(rows, height_in or SIZE_IN[1], title_lines=len(lines))
    fig.suptitle("\n".join(lines), fontsize=12)
    return fig, axes


def _new_figure(rows: int, height: float, title_lines: int = 1) -> tuple:
    from matplotlib.figure import Figure  # imported on first use: evsim without figures never pays for it
    from matplotlib.ticker import MaxNLocator

    fig = Figure(figsize=(SIZE_IN[0], height))
    # fixed margins: a layout engine would cost more than the drawing
    # the right margin holds the legends, outside the data
    fig.subplots_adjust(left=0.1, right=0.78, top=1 - (0.45 + 0.2 * (title_lines - 1)) / height,
                        bottom=0.5 / height + 0.03, hspace=0.12)  # fmt: skip
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0].tolist()
    for ax in axes:
        ax.grid(True, alpha=0.3)
        # at most ~6 ticks an axis: each tick is four artists to lay out and draw
        ax.xaxis.set_major_locator(MaxNLocator(6))
        ax.yaxis.set_major_locator(MaxNLocator(6))
    return fig, axes


def run_figures(outcome) -> dict[str, bytes]:
    """The figures of a run (:func:`run_figure_objects`) as PNG files: name -> bytes."""
    return {name: _png(fig) for name, fig in run_figure_objects(outcome).items()}


def range_figure(outcome) -> bytes:
    """The figure of a range test (:func:`range_figure_object`) as a PNG file."""
    return _png(range_figure_object(outcome))


def run_figure_objects(outcome) -> dict:
    """The eight figures of a run (``RunOutcome``), two more over a measured drive, one more with a
    temperature model: name -> matplotlib Figure."""
    methods = sorted(outcome.results, key=lambda m: m != "forward")  # forward first, backward drawn over it
    traces = {m: outcome.trace(m) for m in methods}
    label = plain_text(f"{outcome.spec.name} on {outcome.cycle.name}")
    invalid = [m for m in outcome.results if not outcome.method_valid(m)]
    if invalid:  # a figure of an invalid result says so in its title
        label += f" (not a valid {' or '.join(invalid)} result)"
    method = "forward" if "forward" in outcome.results else "backward"
    grid = outcome.results[method].grid
    band = epa_band_mps(grid.speed_mps, grid.time_step_s)
    summaries = {m: outcome.summary(m) for m in outcome.results}
    measured = {}
    if outcome.measured is not None:
        measured = {
            "measured_energy.png": _measured_energy(outcome.measured, outcome.cycle, methods, label),
            "measured_power.png": _measured_power(outcome.measured, methods, label),
        }
    thermal = {}
    if outcome.spec.battery_thermal.HAS_TEMPERATURE or outcome.spec.cabin.HAS_TEMPERATURE:
        thermal["temperatures.png"] = _temperatures(outcome.spec, traces, outcome.cycle, label)
    return {
        "speed.png": _speed(traces[method], method, band, label),
        "pedals.png": _pedals(traces, label),
        "soc.png": _lines(traces, "soc_pct", "SOC [%]", f"State of charge: {label}"),
        "voltage.png": _lines(traces, "battery_voltage_v", "terminal voltage [V]", f"Battery voltage: {label}"),
        "current.png": _lines(traces, "battery_current_a", "current [A] (+ discharge)", f"Battery current: {label}"),
        "speed_power.png": _speed_power(traces, outcome.cycle, label),
        "energy.png": _energy(summaries, label),
        "motor_map.png": _motor_map(outcome.spec, traces, label),
        **measured,
        **thermal,
    }


def _temperatures(spec, traces, cycle, label: str) -> Figure:
    """The pack's and the cabin's temperature (those that have a model) and the outside air's (the
    cycle's own, where it gives one) against time; below, what the cabin's heating and cooling
    and the pack's heater and chiller draw from the battery (those that draw)."""
    cabin = spec.cabin.HAS_TEMPERATURE
    managed = any(np.any(trace["battery_management_power_w"] != 0.0) for trace in traces.values())
    powers = cabin or managed
    fig, axes = _figure(f"Temperatures: {label}", rows=2 if powers else 1, height_in=6.0 if powers else None)
    ax = axes[0]
    parts = [
        ("battery_temperature_c", "pack", spec.battery_thermal.HAS_TEMPERATURE),
        ("cabin_temperature_c", "cabin", cabin),
    ]
    for method, trace in traces.items():
        for column, name, drawn in parts:
            if drawn:
                t, y = _thin(trace["time_s"], trace[column])
                ax.plot(
                    t,
                    y,
                    color=COLORS[method],
                    **STYLES[method],
                    label=f"{name}, {method}",
                    alpha=1.0 if name == "pack" else 0.6,
                )
    if cycle.ambient_c is not None:
        t, y = _thin(cycle.time_s, cycle.ambient_c)
        ax.plot(t, y, color=COLORS["target"], linewidth=0.8, linestyle=":", label="outside air (the cycle's)")
    else:
        ax.axhline(spec.conditions.ambient_c, color=COLORS["target"], linewidth=0.8, linestyle=":", label="outside air")
    ax.set_ylabel("temperature [C]")
    ax.legend(**LEGEND)
    if powers:
        drawn = [("hvac_power_w", "cabin", cabin), ("battery_management_power_w", "pack", managed)]
        for method, trace in traces.items():
            for column, name, shown in drawn:
                if shown:
                    t, y = _thin(trace["time_s"], trace[column] / 1000.0)
                    axes[1].plot(t, y, color=COLORS[method], **STYLES[method], label=f"{name}, {method}",
                                 alpha=1.0 if column == "hvac_power_w" else 0.6)  # fmt: skip
        axes[1].set_ylabel("cabin HVAC, pack heater/chiller [kW]")
        axes[1].legend(**LEGEND)
    axes[-1].set_xlabel("time [s]")
    return fig


def _measured_energy(comparison, cycle, methods: list[str], label: str) -> Figure:
    """The running terminal energy against the distance, measured and each method's, over the
    cycle's speed against the same distance."""
    fig, (top, bottom) = _figure(f"Terminal energy, measured and simulated: {label}", rows=2, height_in=5.2)
    km, measured = _thin(comparison.along_km, comparison.measured_running_kwh)
    top.plot(km, measured, color=MEASURED_COLOR, linewidth=1.4, label="measured (V I dt)")
    for m in methods:
        (simulated,) = _thin(comparison.simulated_running_kwh[m])
        top.plot(km, simulated, color=COLORS[m], **STYLES[m], label=m)
    top.set_ylabel("terminal energy [kWh]")
    top.legend(**LEGEND)
    (speed,) = _thin(cycle.speed_mps * units.KMH_PER_MPS)
    bottom.plot(km, speed, color=COLORS["target"], linewidth=0.8, label="speed (logged)")
    bottom.set_ylabel("speed [km/h]")
    bottom.set_xlabel("distance [km]")
    bottom.legend(**LEGEND)
    return fig


def _measured_power(comparison, methods: list[str], label: str) -> Figure:
    """Each second's mean terminal power, measured and each method's, against time."""
    fig, (ax,) = _figure(f"Battery power, measured and simulated: {label}")
    t = comparison.time_s[1:]
    (time_s, measured) = _thin(t, comparison.interval_power_kw(comparison.measured_running_kwh))
    ax.plot(time_s, measured, color=MEASURED_COLOR, linewidth=1.0, label="measured")
    for m in methods:
        (simulated,) = _thin(comparison.interval_power_kw(comparison.simulated_running_kwh[m]))
        ax.plot(time_s, simulated, color=COLORS[m], **STYLES[m], label=m)
    ax.axhline(0.0, color="black", linewidth=0.5)
    ax.set_ylabel("terminal power [kW] (+ discharge)")
    ax.set_xlabel("time [s]")
    ax.legend(**LEGEND)
    return fig


def _speed(trace, method: str, band, label: str) -> Figure:
    fig, (top, bottom) = _figure(f"Speed: {label}", rows=2, height_in=5.2)
    lower, upper = band
    t, lo, hi, target, speed = _thin(
        trace["time_s"],
        lower * units.KMH_PER_MPS,
        upper * units.KMH_PER_MPS,
        trace["target_speed_mps"] * units.KMH_PER_MPS,
        trace["speed_mps"] * units.KMH_PER_MPS,
    )
    band_label = "EPA band (2 mph, +/-1 s)"
    top.fill_between(t, lo, hi, color="#2ca02c", alpha=0.2, linewidth=0, label=band_label)
    top.plot(t, target, color=COLORS["target"], linewidth=1.0, label="target (cycle)")
    top.plot(t, speed, color=COLORS[method], **STYLES["backward"], label=f"actual ({method})")
    top.set_ylabel("speed [km/h]")
    top.legend(**LEGEND)
    # the error on an axis of its own size; the band where it lies within that axis (inside the
    # green, the drive is within the EPA tolerance), else a note that it lies beyond it
    error = speed - target
    largest_kmh = float(np.max(np.abs(trace["speed_error_mps"]), initial=0.0)) * units.KMH_PER_MPS  # every row's
    reach = max(ERROR_AXIS_MARGIN * largest_kmh, MIN_ERROR_AXIS_KMH)
    narrowest = float(np.min(hi - target, initial=np.inf))  # its upper side (the lower one stops at 0 km/h)
    if narrowest <= reach:
        bottom.fill_between(t, lo - target, hi - target, color="#2ca02c", alpha=0.2, linewidth=0, label=band_label)
    else:
        bottom.plot([], [], " ", label=f"EPA band: {narrowest:.1f} km/h\nor more, beyond this axis")
    bottom.plot(t, error, color=COLORS[method], linewidth=0.8, label=f"actual - target ({method})")
    bottom.set_ylim(-reach, reach)
    bottom.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))  # small errors: 2 (x 1e-3), not 0.002
    bottom.axhline(0.0, color="black", linewidth=0.5)
    bottom.set_ylabel("speed error [km/h]")
    bottom.set_xlabel("time [s]")
    bottom.legend(**LEGEND)
    return fig


def _pedals(traces, label: str) -> Figure:
    fig, axes = _figure(f"Pedals: {label}", rows=2, height_in=5.2)
    for ax, column, name in zip(
        axes, ("accelerator_pos_frac", "brake_pos_frac"), ("accelerator", "brake"), strict=True
    ):
        for method, trace in traces.items():
            t, y = _thin(trace["time_s"], trace[column] * units.PCT_PER_FRAC)
            kind = "driver" if method == "forward" else "equivalent demand"
            ax.plot(t, y, color=COLORS[method], **STYLES[method], label=f"{method}\n({kind})")
        ax.set_ylabel(f"{name} [%]")
        ax.set_ylim(-3, 103)
        ax.legend(**LEGEND)
    axes[-1].set_xlabel("time [s]")
    return fig


def _lines(traces, column: str, ylabel: str, title: str) -> Figure:
    fig, (ax,) = _figure(title)
    for method, trace in traces.items():
        t, y = _thin(trace["time_s"], trace[column])
        ax.plot(t, y, color=COLORS[method], **STYLES[method], label=method)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.legend(**LEGEND)
    return fig


def range_figure_object(outcome) -> Figure:
    """A range test (``RangeOutcome``): each engine's SOC against the distance driven, the end of
    each repetition marked, the floor of the SOC window drawn."""
    label = plain_text(f"{outcome.spec.name} on {outcome.unit.name} repeated")
    fig, (ax,) = _figure(f"State of charge over the range test: {label}")
    for method in sorted(outcome.engines, key=lambda m: m != "forward"):
        e = outcome.engines[method]
        distance_km, soc_pct = _thin(e.distance_km, e.soc_pct)
        ax.plot(distance_km, soc_pct, color=COLORS[method], **STYLES[method], label=f"{method}: {e.range_km:.1f} km")
        ends_km = np.cumsum([r.distance_km for r in e.repetitions if r.complete])
        ends_soc = [r.end_soc_pct for r in e.repetitions if r.complete]
        ax.plot(ends_km, ends_soc, "o", color=COLORS[method], markersize=3.5, label=f"{method}: repetitions' ends")
    floor_pct = outcome.spec.battery.soc_min_pct
    ax.axhline(floor_pct, color=COLORS["target"], linewidth=0.8, linestyle=":", label=f"SOC floor {floor_pct:g} %")
    ax.set_xlabel("distance driven [km]")
    ax.set_ylabel("SOC [%]")
    ax.legend(**LEGEND)
    return fig


def _speed_power(traces, cycle, label: str) -> Figure:
    has_grade = bool(cycle.has_grade)
    rows = 4 if has_grade else 2
    fig, axes = _figure(f"Speed and battery power: {label}", rows=rows, height_in=2.6 * rows)
    top, power = axes[0], axes[1]
    for method, trace in traces.items():
        t, v, p = _thin(
            trace["time_s"], trace["speed_mps"] * units.KMH_PER_MPS, trace["battery_power_w"] / units.W_PER_KW
        )
        top.plot(t, v, color=COLORS[method], **STYLES[method], label=method)
        power.plot(t, p, color=COLORS[method], **STYLES[method], label=method)
    top.set_ylabel("speed [km/h]")
    power.set_ylabel("battery kW (+ discharge)")
    power.axhline(0.0, color="black", linewidth=0.5)
    if has_grade:  # the grade each vehicle met where it was (the two differ where forward fell behind)
        grade = axes[2]
        for method, trace in traces.items():
            t, g = _thin(trace["time_s"], trace["grade_pct"])
            grade.plot(t, g, color=COLORS[method], **STYLES[method], label=method)
        grade.axhline(0.0, color="black", linewidth=0.5)
        grade.set_ylabel("grade [%]")
        grade.legend(**LEGEND)
        height = axes[3]  # the road's profile along the schedule
        t, h = _thin(cycle.time_s, cycle.profile_m())
        height.plot(t, h, color=COLORS["target"], linewidth=0.9, label="road height (schedule)")
        height.set_ylabel("height from start [m]")
        height.legend(**LEGEND)
    axes[-1].set_xlabel("time [s]")
    top.legend(**LEGEND)
    power.legend(**LEGEND)
    return fig


# the energy ledger of the summary (engine.summary), from the wheels to the battery: the parts
# add up to the battery's net energy (from its SOC drop), less the ledger's residual
ENERGY_PARTS = [
    ("wheel_energy_kwh", "at the wheels (net)"),
    ("friction_brake_kwh", "friction brakes"),
    ("transmission_loss_kwh", "transmission loss"),
    ("motor_loss_kwh", "motor loss"),
    ("inverter_loss_kwh", "inverter loss"),
    ("battery_loss_kwh", "battery loss"),
    ("aux_energy_kwh", "auxiliaries"),
]


def _energy(summaries: dict, label: str) -> Figure:
    """A waterfall per method: each part of the ledger stacked on the ones before it, ending in the
    battery's net energy; the ledger's residual beside the legend."""
    fig, (ax,) = _figure(f"Where the battery's net energy went: {label}")
    methods = list(summaries)
    names = [name for _, name in ENERGY_PARTS] + ["battery net (SOC drop)"]
    x = np.arange(len(names))
    width = 0.8 / len(methods)
    for i, method in enumerate(methods):
        s = summaries[method]
        offset = (i - (len(methods) - 1) / 2) * width
        parts = [float(s[key]) for key, _ in ENERGY_PARTS]
        bottoms = np.concatenate(([0.0], np.cumsum(parts)[:-1]))
        bars = ax.bar(x[:-1] + offset, parts, width, bottom=bottoms, color=COLORS[method], alpha=0.75)
        ax.bar_label(bars, labels=[f"{p:.3f}" for p in parts], fontsize=6, padding=1)
        net = float(s["net_battery_energy_kwh"])
        total = ax.bar(x[-1] + offset, net, width, color=COLORS[method], label=method)
        ax.bar_label(total, labels=[f"{net:.3f}"], fontsize=6, padding=1)
    residuals = "\n".join(f"{m}: {float(summaries[m]['ledger_residual_kwh']):+.1e}" for m in methods)
    ax.text(1.005, 0.70, f"ledger residual [kWh]\n{residuals}", transform=ax.transAxes, fontsize=7, va="top")
    ax.axhline(0.0, color="black", linewidth=0.5)
    ax.set_xticks(x, names, fontsize=7, rotation=20, ha="right")
    ax.set_ylabel("energy [kWh]")
    ax.legend(**LEGEND)
    return fig


EFFICIENCY_LEVELS_PCT = [80, 85, 88, 90, 92, 94, 95, 96]  # the contours of the motor's efficiency


def _motor_map(spec, traces, label: str) -> Figure:
    fig, (ax,) = _figure(f"Motor operating points: {label}", height_in=4.8)
    motor = assemble([spec])[0].motor
    reached_rpm = max(float(np.max(t["motor_speed_rad_s"])) for t in traces.values()) * units.RPM_PER_RAD_S
    top = _top_speed_rpm(motor)  # the envelope's end, drawn whole where the kind has one
    rpm = np.linspace(0.0, max(reached_rpm * 1.15, top * 1.02 if top is not None else 0.0, 1.0), 400)
    limit = powertrain.motor_torque_limit_nm(motor, rpm / units.RPM_PER_RAD_S)
    # the motor's own efficiency over the envelope, both signs of torque, as contours
    torque_nm = np.linspace(-1.0, 1.0, 241) * max(float(np.max(limit)), 1.0)
    efficiency = motor_efficiency_pct(motor, (rpm / units.RPM_PER_RAD_S)[None, :], torque_nm[:, None])
    if np.isfinite(efficiency).any():
        lines = ax.contour(rpm, torque_nm, efficiency, levels=EFFICIENCY_LEVELS_PCT, colors="#2ca02c", linewidths=0.7)
        spots = _contour_label_spots(lines, rpm[-1], float(torque_nm[-1]))
        if spots:
            ax.clabel(lines, fmt="%g %%", fontsize=7, manual=spots)
        ax.plot([], [], color="#2ca02c", linewidth=0.7, label="motor efficiency [%]")
    ax.plot(rpm, limit, color="black", linewidth=1.2, label=f"motoring limit\n({spec.motor.kind} envelope)")
    ax.plot(rpm, -limit, color="black", linewidth=1.2, linestyle="--", label="regenerating limit")
    ax.axvline(reached_rpm, color="grey", linewidth=0.8, linestyle=":",
               label=f"highest in this run\n{reached_rpm:.0f} rpm")  # fmt: skip
    if top is not None:
        ax.axvline(top, color="black", linewidth=0.8, linestyle="-.", label=f"motor top speed\n{top:.0f} rpm")
    for method, trace in traces.items():
        moving = trace["motor_speed_rad_s"] > 0
        s, tq = _thin(trace["motor_speed_rad_s"][moving] * units.RPM_PER_RAD_S, trace["motor_torque_nm"][moving])
        ax.plot(s, tq, ".", markersize=2.5, alpha=0.4, color=COLORS[method], label=f"{method} operating points")
    ax.axhline(0.0, color="grey", linewidth=0.5)
    ax.set_xlabel("motor speed [rpm]")
    ax.set_ylabel("motor torque [N m]")
    ax.legend(**LEGEND, markerscale=3)
    return fig


def _contour_label_spots(lines, right_rpm: float, top_nm: float) -> list[tuple[float, float]]:
    """One place a contour level: the point of its line farthest from the plot's edges and axes
    (its speed and torque as shares of the plot's, the nearest edge's), if that is at least
    CONTOUR_LABEL_AWAY in; contours crowd together at the origin and run out at the edges, where
    no label can be read."""
    spots = []
    for level_segments in lines.allsegs:
        points = [p for segment in level_segments for p in segment]
        if not points:
            continue
        points = np.array(points)
        speed_share, torque_share = points[:, 0] / max(right_rpm, 1e-9), np.abs(points[:, 1]) / max(top_nm, 1e-9)
        away = np.minimum.reduce([speed_share, 1.0 - speed_share, torque_share, 1.0 - torque_share])
        best = int(np.argmax(away))
        if away[best] >= CONTOUR_LABEL_AWAY:
            spots.append((float(points[best, 0]), float(points[best, 1])))
    return spots


def _top_speed_rpm(motor) -> float | None:
    """The speed above which the motor's envelope gives no torque (a map's last speed), or None for
    a kind whose envelope has no end  [rpm]."""
    from evcli.engine.summary import ENVELOPE_SPEEDS_RAD_S

    limit = powertrain.motor_torque_limit_nm(motor, ENVELOPE_SPEEDS_RAD_S)
    if limit[-1] > 0.0:
        return None
    return float(ENVELOPE_SPEEDS_RAD_S[np.flatnonzero(limit > 0.0)[-1]]) * units.RPM_PER_RAD_S


def batch_figure(documents: list[dict]) -> bytes:
    """Consumption of every config on every cycle (:func:`batch_figure_object`), as a PNG."""
    return _png(batch_figure_object(documents))


def batch_figure_object(documents: list[dict]) -> Figure:
    """Consumption of every config on every cycle, per method: a colour a vehicle (its name, on
    lines of BATCH_NAME_CHARACTERS, in the legend), backward light and forward dark; a result
    that is not valid is drawn hatched (and said in the legend), never passed off as valid."""
    from matplotlib.patches import Patch

    vehicles = list(dict.fromkeys(d["vehicle"]["name"] for d in documents))
    cycles = list(dict.fromkeys(d["cycle"]["name"] for d in documents))
    methods = list(documents[0]["methods"])
    fig, (ax,) = _figure("Consumption by vehicle and cycle", height_in=4.8)
    x = np.arange(len(cycles))
    slots = len(vehicles) * len(methods)
    width = 0.8 / slots
    handles = []
    for i, vehicle in enumerate(vehicles):
        colour = BATCH_PALETTE[i % len(BATCH_PALETTE)]
        name = "\n".join(textwrap.wrap(plain_text(vehicle), BATCH_NAME_CHARACTERS))
        handles.append(Patch(color=colour, label=name))
        for j, method in enumerate(methods):
            values, invalid = [], []
            for cycle in cycles:
                match = [d for d in documents if d["vehicle"]["name"] == vehicle and d["cycle"]["name"] == cycle]
                value = match[0]["methods"][method]["consumption_kwh_per_100km"] if match else None
                values.append(np.nan if value is None else value)
                invalid.append(bool(match) and not match[0]["validity"][method]["valid"])
            slot = i * len(methods) + j
            bars = ax.bar(x + (slot - (slots - 1) / 2) * width, values, width, color=colour,
                          alpha=1.0 if method == "forward" else 0.55)  # fmt: skip
            for bar, bad in zip(bars, invalid, strict=True):
                if bad:
                    bar.set_hatch("xx")
                    bar.set_edgecolor("#333333")
    if len(methods) > 1:
        handles.append(Patch(color="#777777", alpha=0.55, label="light: backward, dark: forward"))
    if any(not d["validity"][m]["valid"] for d in documents for m in d["methods"]):
        handles.append(Patch(facecolor="white", edgecolor="#333333", hatch="xx", label="not a valid result"))
    ax.set_xticks(x, cycles)
    ax.set_xlabel("cycle")
    ax.set_ylabel("consumption [kWh/100 km]")
    fig.subplots_adjust(right=0.7)  # vehicle names are long: a wider margin for the legend
    ax.legend(handles=handles, **{**LEGEND, "fontsize": 7})
    return fig


def measured_error_figure(rows: list[dict]) -> bytes:
    """Each logged drive's simulated against measured terminal energy (error in %) by its mean
    speed, a marker per method and a colour per category (``batch_report.measured_rows``)."""
    fig, (ax,) = _figure("Simulated against measured terminal energy", height_in=4.8)
    categories = list(dict.fromkeys(f"{r['vehicle']}, {r['category']}" for r in rows))
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"]
    markers = {"backward": "o", "forward": "^"}
    methods = [k[: -len("_error_pct")] for k in rows[0] if k.endswith("_error_pct")]
    for i, category in enumerate(categories):
        group = [r for r in rows if f"{r['vehicle']}, {r['category']}" == category]
        for method in methods:
            errors = [np.nan if r[f"{method}_error_pct"] is None else r[f"{method}_error_pct"] for r in group]
            ax.scatter([r["mean_speed_kmh"] for r in group], errors, s=22, color=palette[i % len(palette)],
                       marker=markers.get(method, "s"), alpha=1.0 if method == "forward" else 0.5,
                       label=plain_text(f"{category} ({method})"))  # fmt: skip
    ax.axhline(0.0, color="#444444", linewidth=0.8)
    ax.set_xlabel("mean speed of the drive [km/h]")
    ax.set_ylabel("simulated / measured - 1 [%]")
    fig.subplots_adjust(right=0.66)
    ax.legend(**{**LEGEND, "fontsize": 7})
    return _png(fig)


def fit_figure(rows: list[dict]) -> bytes:
    """Each target's error before and after a fit, the training targets and the validation ones
    in panels apart (``fit_report._target_rows``)."""
    sets = [name for name in ("training", "validation") if any(r["set"] == name for r in rows)]
    height_in = 2.6 + 2.2 * len(sets)
    fig, axes = _figure("Each target's error, before and after the fit", rows=len(sets), height_in=height_in)
    for ax, name in zip(axes, sets, strict=True):
        mine = [r for r in rows if r["set"] == name]
        x = np.arange(len(mine))
        ax.scatter(x, [r["error_before_pct"] for r in mine], color="#7f7f7f", marker="o", s=20, label="before")
        ax.scatter(x, [r["error_after_pct"] for r in mine], color="#d62728", marker="D", s=20, label="after")
        ax.axhline(0.0, color="black", linewidth=0.5)
        ax.set_ylabel(f"{name}: error [%]")
        ax.legend(**LEGEND)
    axes[-1].set_xlabel("target (in the order of fit.md's table)")
    return _png(fig)


SWEEP_METRICS = ("consumption_kwh_per_100km", "range_km")

# a spec field's unit from the end of its name (longest first); a compound unit (``_w_per_nm2``)
# is left in the name
UNIT_SUFFIXES = (("_kg_m3", "kg/m^3"), ("_kg_m2", "kg m^2"), ("_mps2", "m/s^2"), ("_kwh", "kWh"), ("_kmh", "km/h"),
                 ("_pct", "%"), ("_ohm", "ohm"), ("_kw", "kW"), ("_nm", "N m"), ("_m2", "m^2"), ("_kg", "kg"),
                 ("_v", "V"), ("_w", "W"), ("_s", "s"), ("_m", "m"))  # fmt: skip


def axis_label(path: str) -> str:
    """An axis label from a dotted spec path: ``body.mass_kg`` -> ``body: mass [kg]``."""
    section, _, name = path.rpartition(".")
    simple = "_per_" not in name
    match = next(((suffix, unit) for suffix, unit in UNIT_SUFFIXES if simple and name.endswith(suffix)), None)
    words, unit = (name[: -len(match[0])], match[1]) if match else (name, None)
    text = words.replace("_", " ") + (f" [{unit}]" if unit else "")
    return f"{section.replace('_', ' ')}: {text}" if section else text


def sweep_figures(
    table: dict[str, np.ndarray], valid: np.ndarray, results: dict, total_valid: int | None = None
) -> dict[str, bytes]:
    """Consumption and range against each varied parameter, one figure per parameter, name -> PNG
    bytes, of the variants given (``valid`` those with a valid config; ``total_valid`` how many
    the whole sweep has, if these are a sample of it). A large sweep is drawn from a seeded
    random sample of MAX_SWEEP_POINTS valid variants (the same variants in every figure): more
    dots add no information at this size and cost seconds."""
    shown = np.flatnonzero(valid)
    if len(shown) > MAX_SWEEP_POINTS:
        shown = np.sort(np.random.default_rng(0).choice(shown, MAX_SWEEP_POINTS, replace=False))
    total = int(valid.sum()) if total_valid is None else total_valid
    note = "" if len(shown) == total else f" ({len(shown):,} of {total:,} variants shown)"
    names = [f"sweep_{path.replace('.', '_')}.png" for path in table]
    sample = (
        {path: values[shown] for path, values in table.items()},
        {
            method: {key: r[key][shown] for key in (*SWEEP_METRICS, "valid") if key in r}
            for method, r in results.items()
        },
        note,
    )
    return dict(zip(names, _sweep_pngs(*sample), strict=True))


def _sweep_pngs(table: dict[str, np.ndarray], results: dict, note: str) -> list[bytes]:
    """The sweep figures of the variants drawn, in ``table``'s order."""
    return [_png(fig) for fig in sweep_figure_objects(table, results, note)]


def sweep_figure_objects(table: dict[str, np.ndarray], results: dict, note: str) -> list:
    """One figure per varied parameter, in ``table``'s order: consumption and range against it.
    With more than one parameter varied, the points are coloured by the next one (a colour bar
    says its values) and the methods told apart by their marks."""
    paths = list(table)
    figures = []
    for i, (path, values) in enumerate(table.items()):
        quantity = axis_label(path)
        fig, (top, bottom) = _figure(f"Consumption and range against {quantity}{note}", rows=2, height_in=5.2)
        other = paths[(i + 1) % len(paths)] if len(paths) > 1 else None
        scatter = None
        for method, r in results.items():
            ok = r["valid"] == 1.0 if "valid" in r else np.ones(len(values), dtype=bool)
            for ax, key in zip((top, bottom), SWEEP_METRICS, strict=True):
                if other is None:
                    ax.plot(values[ok], r[key][ok], ".", markersize=4, alpha=0.5, color=COLORS[method], label=method)
                else:
                    scatter = ax.scatter(values[ok], r[key][ok], c=table[other][ok], cmap="viridis", s=12, alpha=0.7,
                                         marker=SWEEP_MARKS[method], label=method)  # fmt: skip
                if not ok.all():  # invalid results are drawn, marked, never passed off as valid
                    ax.plot(values[~ok], r[key][~ok], "x", markersize=4, alpha=0.6, color="#999999",
                            label=f"{method}: not a valid result")  # fmt: skip
        top.set_ylabel("consumption [kWh/100 km]")
        bottom.set_ylabel("range [km]")
        bottom.set_xlabel(quantity)
        top.legend(**LEGEND)
        bottom.legend(**LEGEND)
        if scatter is not None:
            bar = fig.colorbar(scatter, ax=[top, bottom], location="right", fraction=0.03, pad=0.2, anchor=(0.0, 0.0))
            bar.set_label(axis_label(other), fontsize=8)
        figures.append(fig)
    return figures
