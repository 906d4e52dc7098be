"""Figures show their message: no text reaches beyond a figure's edges (figures.texts_outside, and
a test of the check itself), the speed-error axis is the error's size with the EPA band drawn
only where it lies within it, the motor map marks a map's top speed and labels its contours away
from the crowded origin, a two-parameter sweep is coloured by its second parameter."""

from __future__ import annotations

import numpy as np
import pytest

from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.drive_logs import drive_cycle_of
from evcli.inputs.spec import load_spec
from evcli.outputs import figures
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, KIND_EXAMPLES, REPO, branch_cycle, focus_as_loss_map, hilly_cycle, variant


@pytest.fixture(scope="module")
def focus_udds():
    return run_vehicle(load_spec(FOCUS_YAML), "focus.yaml", resolve_cycle("udds"))


def _cases():
    """Runs whose figures cover every panel: a flat cycle, a route with heights (the grade and
    height panels), a measured drive (its two figures), a run with temperatures."""
    focus = load_spec(FOCUS_YAML)
    yield "focus udds", run_vehicle(focus, "focus.yaml", resolve_cycle("udds"))
    yield "focus on a route with heights", run_vehicle(focus, "focus.yaml", branch_cycle(heights=True))
    yield (
        "a logged drive",
        run_vehicle(focus, "focus.yaml", drive_cycle_of(REPO / "tests" / "fixtures" / "logs" / "focus-udds-log.csv")),
    )
    winter = load_spec(REPO / "configs" / "i3_2014_winter.yaml")
    yield "winter i3", run_vehicle(winter, "i3_2014_winter.yaml", resolve_cycle("ece15"))
    yield (
        "a pack with a heater",
        run_vehicle(KIND_EXAMPLES["battery_thermal", "lumped"](), "pack", resolve_cycle("ece15")),
    )


def test_no_text_of_any_figure_reaches_beyond_its_edges():
    from evcli.studies.range import range_test

    found = {}
    for label, outcome in _cases():
        for name, fig in figures.run_figure_objects(outcome).items():
            found[f"{label}: {name}"] = figures.texts_outside(fig)
    focus = load_spec(FOCUS_YAML)
    found["range"] = figures.texts_outside(
        figures.range_figure_object(range_test(focus, "focus", [resolve_cycle("udds")]))
    )
    table = {
        "body.mass_kg": np.repeat([1400.0, 1700.0, 2000.0], 3),
        "road_load.drag_coefficient": np.tile([0.22, 0.27, 0.32], 3),
    }
    results = {"backward": {"consumption_kwh_per_100km": np.linspace(10, 14, 9), "range_km": np.linspace(150, 110, 9)}}
    for i, fig in enumerate(figures.sweep_figure_objects(table, results, "")):
        found[f"sweep {i}"] = figures.texts_outside(fig)
    import json

    baseline = json.loads((REPO / "tests" / "baselines" / "batch.json").read_text())  # every bundled config
    found["batch"] = figures.texts_outside(figures.batch_figure_object(baseline["runs"]))
    assert {name: texts for name, texts in found.items() if texts} == {}
    assert any(name.endswith("measured_energy.png") for name in found)  # the cases hold what they are for
    assert any(name.endswith("temperatures.png") for name in found)


def test_the_check_sees_a_label_outside_the_figure():
    """A y label pushed left of the figure and a note placed beyond its right edge are both
    reported, by their text; the same figure without them is clean."""
    fig, (ax,) = figures._figure("a figure")
    ax.plot([0, 1], [0, 1])
    assert figures.texts_outside(fig) == []
    ax.set_ylabel("a label", labelpad=120)
    fig.text(1.05, 0.5, "beyond the edge")
    outside = figures.texts_outside(fig)
    assert any(text.startswith("'a label'") for text in outside)
    assert any(text.startswith("'beyond the edge'") for text in outside)


def test_the_speed_error_axis_is_the_errors_size(focus_udds):
    """With the feed-forward the error is thousandths of a km/h: the axis reaches 1.3 times the
    largest error and the band (3.2 km/h and more) is not drawn, only named; the PID alone errs
    by up to 3.4 km/h, so the band lies within the axis and is drawn."""
    for spec, band_drawn in (
        (load_spec(FOCUS_YAML), False),
        (variant(load_spec(FOCUS_YAML)).with_values({"driver.feedforward": False}), True),
    ):
        outcome = run_vehicle(spec, "focus.yaml", resolve_cycle("udds"))
        error_ax = figures.run_figure_objects(outcome)["speed.png"].axes[1]
        trace = outcome.trace("forward")
        largest_kmh = np.max(np.abs(trace["speed_error_mps"])) * 3.6
        assert error_ax.get_ylim()[1] == pytest.approx(1.3 * largest_kmh, rel=1e-6)
        assert (len(error_ax.collections) > 0) == band_drawn
        labels = [t.get_text() for t in error_ax.get_legend().get_texts()]
        assert any("beyond this axis" in text for text in labels) == (not band_drawn)


def test_the_motor_map_marks_a_maps_top_speed_and_labels_contours_away_from_the_edges(focus):
    """The Focus's motor sampled as a map up to 10,000 rpm: the map's end is drawn and named; every
    efficiency label lies at least 12 % inside the plot from its edges and its torque axis."""
    outcome = run_vehicle(focus_as_loss_map(focus, top_rpm=10_000.0), "map.yaml", resolve_cycle("udds"))
    ax = figures.run_figure_objects(outcome)["motor_map.png"].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(text.startswith("motor top speed") for text in labels)
    right, top = ax.get_xlim()[1], ax.get_ylim()[1]
    assert right >= 10_000.0
    contour_labels = [t for t in ax.texts if t.get_text().endswith("%")]
    assert contour_labels
    for text in contour_labels:
        x, y = text.get_position()
        assert min(x / right, 1 - x / right, abs(y) / top, 1 - abs(y) / top) >= figures.CONTOUR_LABEL_AWAY - 1e-9


def test_a_two_parameter_sweep_is_coloured_by_its_other_parameter():
    table = {"body.mass_kg": np.repeat([1400.0, 2000.0], 2), "battery.capacity_kwh": np.tile([18.0, 23.0], 2)}
    results = {"backward": {"consumption_kwh_per_100km": np.arange(4.0), "range_km": np.arange(4.0)}}
    first, second = figures.sweep_figure_objects(table, results, "")
    assert first.axes[-1].get_ylabel() == figures.axis_label("battery.capacity_kwh")  # the colour bar
    assert second.axes[-1].get_ylabel() == figures.axis_label("body.mass_kg")
    colours = first.axes[0].collections[0].get_array()
    assert list(colours) == [18.0, 23.0, 18.0, 23.0]


def test_the_temperatures_show_the_cycles_outside_air_and_the_packs_heater():
    """A cycle that warms from -10 to +10 C: the outside-air line is the cycle's own column; the
    example pack's 1.5 kW heater is drawn below, beside nothing of the cabin (it has none)."""
    from dataclasses import replace

    base = hilly_cycle()
    warming = replace(base, ambient_c=np.linspace(-10.0, 10.0, base.time_s.size))
    outcome = run_vehicle(KIND_EXAMPLES["battery_thermal", "lumped"](), "pack", warming)
    top, below = figures.run_figure_objects(outcome)["temperatures.png"].axes[:2]
    outside = [line for line in top.get_lines() if line.get_label() == "outside air (the cycle's)"]
    assert len(outside) == 1 and np.array_equal(outside[0].get_ydata(), warming.ambient_c)
    assert {line.get_label() for line in below.get_lines()} == {"pack, forward", "pack, backward"}
    assert max(line.get_ydata().max() for line in below.get_lines()) == pytest.approx(1.5, rel=1e-12)
