"""The SOC floor ends the drive, in both methods: no traction, no auxiliaries and no charging
after it; every figure covers what was driven; the range is the distance at the floor; the run
is not a valid cycle result (exit 1)."""

from __future__ import annotations

import numpy as np
import pytest

from evcli.inputs.cycles import resolve_cycle
from tests.conftest import FOCUS_YAML, constant_cycle, invoke, run_one, variant

METHODS = ["backward", "forward"]


def _weak(focus):
    """A 2 kWh / 30 kW Focus: on US06 its battery empties on the second hill, short of the end."""
    return variant(focus, **{"battery.capacity_kwh": 2.0, "motor.max_power_kw": 30.0})


def _assert_ends_at_the_floor(spec, summary, trace, schedule_km):
    floor_pct = spec.battery.soc_min_pct
    soc = trace["soc_pct"]
    # the last row is the one that took the SOC below its floor, and the only one below it
    assert soc[-1] < floor_pct <= soc[:-1].min()
    assert floor_pct - soc[-1] <= soc[-2] - soc[-1]  # by the last step's charge at most
    assert summary["soc_floor_time_s"] == trace["time_s"][-1]
    assert summary["soc_floor_distance_km"] == pytest.approx(trace["distance_m"][-1] / 1000, rel=1e-12)
    # every figure over what was driven
    assert summary["range_km"] == summary["soc_floor_distance_km"] == summary["distance_km"]
    assert summary["range_at_soc_floor"] == 1.0
    assert summary["final_soc_pct"] == pytest.approx(soc[-1], rel=1e-12)
    capacity_kwh = spec.battery.capacity_kwh
    net_kwh = (spec.battery.initial_soc_pct - soc[-1]) / 100 * capacity_kwh
    assert summary["net_battery_energy_kwh"] == pytest.approx(net_kwh, rel=1e-9)
    assert summary["consumption_kwh_per_100km"] == pytest.approx(net_kwh / summary["distance_km"] * 100, rel=1e-9)
    assert summary["undriven_schedule_km"] > 0 and summary["undriven_schedule_km"] < schedule_km
    assert abs(summary["ledger_residual_pct"]) < 0.1


@pytest.mark.parametrize("method", METHODS)
def test_a_weak_car_on_us06_stops_at_its_floor_and_never_recharges(focus, method):
    weak = _weak(focus)
    us06 = resolve_cycle("us06")
    summary, trace = run_one(weak, us06, method)
    _assert_ends_at_the_floor(weak, summary, trace, us06.distance_m / 1000)
    # the SOC only ever fell to the floor's row from above it: no recharge follows the floor
    assert np.argmin(trace["soc_pct"]) == len(trace["soc_pct"]) - 1


def test_a_weak_car_on_us06_is_an_invalid_result_exit_1(focus, tmp_path):
    config = tmp_path / "weak.yaml"
    text = (
        FOCUS_YAML.read_text()
        .replace("capacity_kwh: 23 ", "capacity_kwh: 2 ")
        .replace("max_power_kw: 107 ", "max_power_kw: 30 ")
    )
    config.write_text(text)
    result = invoke("run", config, "--cycle", "us06", "--out", tmp_path / "out")
    assert result.exit_code == 1
    assert "battery reached its SOC floor" in result.stderr
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## The drive ended at the SOC floor" in report and "| Range basis " in report


@pytest.mark.parametrize("method", METHODS)
def test_a_two_hour_cruise_reaches_the_floor_at_the_same_place_in_both_methods(focus, method):
    """100 km/h for 2 h (200 km) empties the Focus's 60 % window on the way: the range is the
    distance at the floor, about 71.5 km at this speed, not a projection over the window."""
    cruise = constant_cycle(100 / 3.6, 7200.0, name="cruise")
    summary, trace = run_one(focus, cruise, method)
    _assert_ends_at_the_floor(focus, summary, trace, 200.0)
    # the energy drawn to the floor is the window's: (80.7 - 20) % of 23 kWh, plus at most a step
    assert summary["net_battery_energy_kwh"] == pytest.approx(0.607 * 23.0, rel=1e-3)
    assert 65.0 < summary["range_km"] < 78.0


def test_both_methods_agree_on_the_cruise_range(focus):
    cruise = constant_cycle(100 / 3.6, 7200.0, name="cruise")
    backward = run_one(focus, cruise, "backward", keep_traces=False)[0]["range_km"]
    forward = run_one(focus, cruise, "forward", keep_traces=False)[0]["range_km"]
    assert forward == pytest.approx(backward, rel=0.005)


def test_a_coarsely_sampled_schedule_still_stops_at_the_floor(focus):
    """A cruise given as two samples two hours apart: the backward method resamples it (at the
    configured step) instead of taking one two-hour step, so the SOC stops at the floor there too."""
    import evcli

    cruise = evcli.load_cycle(time_s=[0.0, 7200.0], speed_mps=[100 / 3.6, 100 / 3.6], name="cruise")
    result = evcli.simulate(focus, cruise)
    backward, forward = result.summary("backward"), result.summary("forward")
    assert backward["final_soc_pct"] > focus.battery.soc_min_pct - 0.01
    assert backward["range_km"] == pytest.approx(forward["range_km"], rel=0.005)
