"""Figures of a run, a batch and a sweep (PNG, matplotlib's Agg backend, no global pyplot state).

Every axis carries its quantity and unit, every figure a title, a legend where it has more than one
line. Plotting reads results and never changes them. Long traces are drawn from at most
``MAX_POINTS`` samples (every k-th one): at the size a figure is written, more points add nothing
visible.
"""

from __future__ import annotations

import io
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from evcli import units
from evcli.drawing import draw, draw_on_two_cores, nth
from evcli.drive_quality import epa_band_mps
from evcli.resources import printable

MAX_POINTS = 1500
MAX_SWEEP_POINTS = 5000  # dots per sweep figure
SIZE_IN = (9.0, 4.2)
DPI = 110
COLORS = {"backward": "#1f77b4", "forward": "#d62728", "target": "#444444"}
RUN_FIGURES = {
    "speed.png": "Target and actual speed with the EPA tolerance band",
    "pedals.png": "Accelerator and brake pedal",
    "soc.png": "State of charge",
    "voltage.png": "Battery terminal voltage",
    "current.png": "Battery current",
    "speed_power.png": "Speed and battery power",
    "energy.png": "Where the energy went",
    "motor_map.png": "Motor operating points over the torque-speed envelope",
}


TWO_PANEL_FIGURES = ("pedals.png", "speed_power.png")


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


def _thin(*arrays: np.ndarray) -> list[np.ndarray]:
    step = max(1, int(np.ceil(len(arrays[0]) / MAX_POINTS)))
    return [a[::step] for a in arrays]


_REUSABLE: dict[tuple[int, float], tuple] = {}  # this process's figures to draw the next one into


def _figure(title: str, rows: int = 1, height_in: float | None = None, reuse: bool = True) -> tuple:
    """A figure of ``rows`` axes sharing x, ``height_in`` high, titled; and its axes. With
    ``reuse``, the last such figure this process drew, emptied of its data, labels and limits:
    its axes and tick artists are kept, which saves about a third of a figure's cost, and the
    PNG is the same byte for byte (tests/test_plots.py). A figure that sets its own ticks or
    draws bars passes reuse=False."""
    height = height_in or SIZE_IN[1]
    if reuse and (rows, height) in _REUSABLE:
        fig, axes = _REUSABLE[(rows, height)]
        _empty(axes)
    else:
        fig, axes = _new_figure(rows, height)
        if reuse:
            _REUSABLE[(rows, height)] = fig, axes
    fig.suptitle(title, fontsize=12)
    return fig, axes


def _new_figure(rows: int, height: float) -> tuple:
    from matplotlib.figure import Figure  # imported on first use: evsim without figures never pays for it
    from matplotlib.ticker import MaxNLocator

    fig = Figure(figsize=(SIZE_IN[0], height))
    # fixed margins: a layout engine would cost more than the drawing
    fig.subplots_adjust(left=0.09, right=0.98, top=1 - 0.45 / height, bottom=0.5 / height + 0.03, hspace=0.12)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0].tolist()
    for ax in axes:
        ax.grid(True, alpha=0.3)
        # at most ~6 ticks an axis: each tick is four artists to lay out and draw
        ax.xaxis.set_major_locator(MaxNLocator(6))
        ax.yaxis.set_major_locator(MaxNLocator(6))
    return fig, axes


def _empty(axes: list) -> None:
    """Take a drawn figure's data, legends, labels and fixed limits off its axes."""
    for ax in axes:
        for artist in [*ax.lines, *ax.collections, *ax.patches, *ax.texts]:
            artist.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.set_autoscale_on(True)
        ax.relim()


def run_figures(outcome, pool: ProcessPoolExecutor | None = None) -> dict:
    """The eight figures of a run (``RunOutcome``), name -> PNG bytes; with a ``pool`` (see
    :func:`evcli.drawing.drawing_pool`), name -> Future of the bytes, drawn while the caller
    writes its other files. The bytes are the same either way."""
    jobs = run_figure_jobs(outcome)
    if pool is None:
        return {name: draw(job) for name, job in jobs.items()}
    # the two-panel figures cost most: one to each process, the rest dealt alternately
    order = sorted(jobs, key=lambda name: name not in TWO_PANEL_FIGURES)
    drawn = pool.submit(draw_on_two_cores, [jobs[name] for name in order])
    return {name: nth(drawn, order.index(name)) for name in jobs}


def run_figure_jobs(outcome) -> dict[str, tuple]:
    """What each figure needs: plain arrays and numbers, cheap to hand to another process."""
    needed = [
        "time_s",
        "target_speed_mps",
        "speed_mps",
        "accelerator_pos_frac",
        "brake_pos_frac",
        "soc_pct",
        "battery_voltage_v",
        "battery_current_a",
        "battery_power_w",
        "motor_speed_rad_s",
        "motor_torque_nm",
    ]
    traces = {m: {k: outcome.trace(m)[k] for k in needed} for m in outcome.results}
    label = plain_text(f"{outcome.spec.name} on {outcome.cycle.name}")
    invalid = [m for m in outcome.results if not outcome.method_valid(m)]
    if invalid:  # a figure of an invalid result says so in its title
        label += f" (not a valid {' or '.join(invalid)} result)"
    method = "forward" if "forward" in outcome.results else "backward"
    grid = outcome.results[method].grid
    band = epa_band_mps(grid.speed_mps, grid.time_step_s)
    summaries = {m: outcome.summary(m) for m in outcome.results}
    motor = (outcome.spec.motor.max_torque_nm, outcome.spec.motor.max_power_kw)
    return {
        "speed.png": (_speed, traces[method], method, band, label),
        "pedals.png": (_pedals, traces, label),
        "soc.png": (_lines, traces, "soc_pct", 1.0, "SOC [%]", f"State of charge: {label}"),
        "voltage.png": (_lines, traces, "battery_voltage_v", 1.0, "terminal voltage [V]", f"Battery voltage: {label}"),
        "current.png": (
            _lines,
            traces,
            "battery_current_a",
            1.0,
            "current [A] (+ discharge)",
            f"Battery current: {label}",
        ),
        "speed_power.png": (_speed_power, traces, label),
        "energy.png": (_energy, summaries, label),
        "motor_map.png": (_motor_map, motor, traces, label),
    }


def _speed(trace, method: str, band, label: str) -> bytes:
    fig, (ax,) = _figure(f"Speed: {label}")
    lower, upper = band
    t, lo, hi, target, speed = _thin(
        trace["time_s"],
        lower * units.KMH_PER_MPS,
        upper * units.KMH_PER_MPS,
        trace["target_speed_mps"] * units.KMH_PER_MPS,
        trace["speed_mps"] * units.KMH_PER_MPS,
    )
    ax.fill_between(t, lo, hi, color="#2ca02c", alpha=0.2, linewidth=0, label="EPA band (2 mph, +/-1 s)")
    ax.plot(t, target, color=COLORS["target"], linewidth=1.0, label="target (cycle)")
    ax.plot(t, speed, color=COLORS[method], linewidth=0.8, linestyle="--", label=f"actual ({method})")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [km/h]")
    ax.legend(loc="upper right", fontsize=8)
    return _png(fig)


def _pedals(traces, label: str) -> bytes:
    fig, axes = _figure(f"Pedals: {label}", rows=2, height_in=5.2)
    for ax, column, name in zip(
        axes, ("accelerator_pos_frac", "brake_pos_frac"), ("accelerator", "brake"), strict=True
    ):
        for method, trace in traces.items():
            t, y = _thin(trace["time_s"], trace[column] * units.PCT_PER_FRAC)
            kind = "driver" if method == "forward" else "equivalent demand"
            ax.plot(t, y, color=COLORS[method], linewidth=0.7, label=f"{method} ({kind})")
        ax.set_ylabel(f"{name} [%]")
        ax.set_ylim(-3, 103)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return _png(fig)


def _lines(traces, column: str, scale: float, ylabel: str, title: str) -> bytes:
    fig, (ax,) = _figure(title)
    for method, trace in traces.items():
        t, y = _thin(trace["time_s"], trace[column] * scale)
        ax.plot(t, y, color=COLORS[method], linewidth=0.8, label=method)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", fontsize=8)
    return _png(fig)


def _speed_power(traces, label: str) -> bytes:
    fig, (top, bottom) = _figure(f"Speed and battery power: {label}", rows=2, height_in=5.2)
    for method, trace in traces.items():
        t, v, p = _thin(
            trace["time_s"], trace["speed_mps"] * units.KMH_PER_MPS, trace["battery_power_w"] / units.W_PER_KW
        )
        top.plot(t, v, color=COLORS[method], linewidth=0.8, label=method)
        bottom.plot(t, p, color=COLORS[method], linewidth=0.7, label=method)
    top.set_ylabel("speed [km/h]")
    bottom.set_ylabel("battery power [kW] (+ discharge)")
    bottom.axhline(0.0, color="black", linewidth=0.5)
    bottom.set_xlabel("time [s]")
    top.legend(loc="upper right", fontsize=8)
    bottom.legend(loc="upper right", fontsize=8)
    return _png(fig)


ENERGY_BARS = [
    ("wheel_traction_energy_kwh", "traction at wheels"),
    ("motor_loss_kwh", "motor loss"),
    ("inverter_loss_kwh", "inverter loss"),
    ("transmission_loss_kwh", "transmission loss"),
    ("battery_loss_kwh", "battery loss"),
    ("friction_brake_kwh", "friction brakes"),
    ("aux_energy_kwh", "auxiliaries"),
    ("regen_energy_kwh", "regenerated"),
]


def _energy(summaries: dict, label: str) -> bytes:
    fig, (ax,) = _figure(f"Where the energy went: {label}", reuse=False)
    methods = list(summaries)
    x = np.arange(len(ENERGY_BARS))
    width = 0.8 / len(methods)
    for i, method in enumerate(methods):
        values = [summaries[method][key] for key, _ in ENERGY_BARS]
        bars = ax.bar(x + (i - (len(methods) - 1) / 2) * width, values, width, color=COLORS[method], label=method)
        ax.bar_label(bars, fmt="%.3f", fontsize=7, padding=1)
    ax.set_xticks(x, [name for _, name in ENERGY_BARS], fontsize=8)
    ax.set_ylabel("energy [kWh]")
    ax.legend(loc="upper right", fontsize=8)
    return _png(fig)


def _motor_map(motor: tuple[float, float], traces, label: str) -> bytes:
    fig, (ax,) = _figure(f"Motor operating points: {label}", height_in=4.8)
    max_torque_nm, max_power_kw = motor
    top_rpm = max(float(np.max(t["motor_speed_rad_s"])) for t in traces.values()) * units.RPM_PER_RAD_S * 1.15
    rpm = np.linspace(0.0, max(top_rpm, 1.0), 400)
    w = rpm / units.RPM_PER_RAD_S
    limit = np.minimum(max_torque_nm, max_power_kw * units.W_PER_KW / np.maximum(w, 1e-6))
    ax.plot(rpm, limit, color="black", linewidth=1.2, label="torque limit min(T_max, P_max / w)")
    ax.plot(rpm, -limit, color="black", linewidth=1.2, linestyle="--", label="regenerating limit")
    for method, trace in traces.items():
        moving = trace["motor_speed_rad_s"] > 0
        s, tq = _thin(trace["motor_speed_rad_s"][moving] * units.RPM_PER_RAD_S, trace["motor_torque_nm"][moving])
        ax.plot(s, tq, ".", markersize=2.5, alpha=0.4, color=COLORS[method], label=f"{method} operating points")
    ax.axhline(0.0, color="grey", linewidth=0.5)
    ax.set_xlabel("motor speed [rpm]")
    ax.set_ylabel("motor torque [N m]")
    ax.legend(loc="upper right", fontsize=8, markerscale=3)
    return _png(fig)


def batch_figure(documents: list[dict]) -> bytes:
    """Consumption of every config on every cycle, per method; a result that is not valid is drawn
    hatched (and said in the legend), never passed off as valid."""
    vehicles = list(dict.fromkeys(d["vehicle"]["name"] for d in documents))
    cycles = list(dict.fromkeys(d["cycle"]["name"] for d in documents))
    methods = list(documents[0]["methods"])
    fig, (ax,) = _figure("Consumption by vehicle and cycle", height_in=4.8, reuse=False)
    x = np.arange(len(cycles))
    slots = len(vehicles) * len(methods)
    width = 0.8 / slots
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"]
    for i, vehicle in enumerate(vehicles):
        for j, method in enumerate(methods):
            values, invalid = [], []
            for cycle in cycles:
                match = [d for d in documents if d["vehicle"]["name"] == vehicle and d["cycle"]["name"] == cycle]
                value = match[0]["methods"][method]["consumption_kwh_per_100km"] if match else None
                values.append(np.nan if value is None else value)
                invalid.append(bool(match) and not match[0]["validity"][method]["valid"])
            slot = i * len(methods) + j
            bars = ax.bar(
                x + (slot - (slots - 1) / 2) * width,
                values,
                width,
                color=palette[i % len(palette)],
                alpha=1.0 if method == "forward" else 0.55,
                label=plain_text(f"{vehicle} ({method})"),
            )
            for bar, bad in zip(bars, invalid, strict=True):
                if bad:
                    bar.set_hatch("xx")
                    bar.set_edgecolor("#333333")
    if any(not d["validity"][m]["valid"] for d in documents for m in d["methods"]):
        ax.bar([np.nan], [np.nan], color="white", edgecolor="#333333", hatch="xx", label="not a valid result")
    ax.set_xticks(x, cycles)
    ax.set_xlabel("cycle")
    ax.set_ylabel("consumption [kWh/100 km]")
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    return _png(fig)


SWEEP_METRICS = ("consumption_kwh_per_100km", "range_km")


def sweep_figures(
    table: dict[str, np.ndarray], valid: np.ndarray, results: dict, pool: ProcessPoolExecutor | None = None
) -> dict:
    """Consumption and range against each varied parameter, one figure per parameter, name -> PNG
    bytes (with a ``pool``, name -> Future of them). A large sweep is drawn from a seeded random
    sample of MAX_SWEEP_POINTS valid variants (the same variants in every figure): more dots add
    no information at this size and cost seconds."""
    shown = np.flatnonzero(valid)
    if len(shown) > MAX_SWEEP_POINTS:
        shown = np.sort(np.random.default_rng(0).choice(shown, MAX_SWEEP_POINTS, replace=False))
    note = "" if len(shown) == int(valid.sum()) else f" ({len(shown):,} of {int(valid.sum()):,} variants shown)"
    names = [f"sweep_{path.replace('.', '_')}.png" for path in table]
    sample = (
        {path: values[shown] for path, values in table.items()},
        {
            method: {key: r[key][shown] for key in (*SWEEP_METRICS, "valid") if key in r}
            for method, r in results.items()
        },
        note,
    )
    if pool is None:
        return dict(zip(names, _sweep_pngs(*sample), strict=True))
    drawn = pool.submit(_sweep_pngs, *sample)
    return {name: nth(drawn, i) for i, name in enumerate(names)}


def _sweep_pngs(table: dict[str, np.ndarray], results: dict, note: str) -> list[bytes]:
    """The sweep figures of the variants drawn, in ``table``'s order."""
    pngs = []
    for path, values in table.items():
        fig, (top, bottom) = _figure(f"Consumption and range against {path}{note}", rows=2, height_in=5.2)
        for method, r in results.items():
            ok = r["valid"] == 1.0 if "valid" in r else np.ones(len(values), dtype=bool)
            for ax, key in zip((top, bottom), SWEEP_METRICS, strict=True):
                ax.plot(values[ok], r[key][ok], ".", markersize=4, alpha=0.5, color=COLORS[method], label=method)
                if not ok.all():  # invalid results are drawn, marked, never passed off as valid
                    ax.plot(values[~ok], r[key][~ok], "x", markersize=4, alpha=0.6, color="#999999",
                            label=f"{method}: not a valid result")  # fmt: skip
        top.set_ylabel("consumption [kWh/100 km]")
        bottom.set_ylabel("range [km]")
        bottom.set_xlabel(path)
        top.legend(loc="best", fontsize=8)
        bottom.legend(loc="best", fontsize=8)
        pngs.append(_png(fig))
    return pngs
