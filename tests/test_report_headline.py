"""The report leads with its answer (consumption, range, validity), and its power and current
figures (engine.summary.power_figures) are what the trace says, checked by hand."""

from __future__ import annotations

import json

import numpy as np
import pytest

from evcli.engine.summary import power_figures
from evcli.inputs.cycles import DriveCycle
from evcli.outputs.run_report import report_markdown, summary_json
from evcli.studies.run import run_vehicle
from tests.conftest import constant_cycle, run_one, variant


def test_a_car_standing_draws_its_auxiliaries_at_a_constant_power_and_current(focus):
    """20 minutes at a standstill: the battery gives the 300 W of auxiliaries, so the peak and the
    RMS power are both 0.3 kW, the current constant (its peak its RMS), the C-rate I / 65.7 Ah,
    nothing charged, nothing driven (no drivetrain efficiency: n/a), the motor at rest."""
    from evcli.engine.assembly import assemble

    _, trace = run_one(focus, constant_cycle(0.0, 1200.0), "backward")
    figures = power_figures(trace, assemble([focus])[0])
    current_a = trace["battery_current_a"][1]
    assert figures["battery_power_peak_kw"] == pytest.approx(0.3, rel=1e-12)
    assert figures["battery_power_rms_kw"] == pytest.approx(0.3, rel=1e-12)
    assert figures["battery_current_peak_a"] == pytest.approx(current_a, rel=1e-12)
    assert figures["battery_current_rms_a"] == pytest.approx(current_a, rel=1e-12)
    capacity_ah = focus.battery.capacity_kwh * 1000.0 / focus.battery.open_circuit_voltage_v
    assert figures["c_rate_peak_per_h"] == pytest.approx(current_a / capacity_ah, rel=1e-9)
    assert figures["battery_charge_power_peak_kw"] == 0.0 and figures["battery_charge_current_peak_a"] == 0.0
    assert np.isnan(figures["drivetrain_efficiency_pct"]) and figures["motor_speed_max_rpm"] == 0.0


def test_time_at_the_motors_torque_and_power_limits(focus):
    """The Focus (250 N m, 107 kW: base speed 428 rad/s, 17.6 m/s at the wheels) asked for 6 m/s^2:
    the steps from 0 to 12 m/s and from 12 to 18.5 m/s (mean speeds below the base speed) are
    driven at the torque limit, 3 s; the step from 18.5 to 25 m/s (mean 21.75 m/s) at the power
    limit, 1 s; the cruising steps at neither. Backward, each step at its mean speed."""
    from evcli.engine.assembly import assemble

    time_s = np.arange(0.0, 31.0)
    speed_mps = np.interp(time_s, [0, 2, 12, 13, 14, 30], [0, 12, 12, 18.5, 25, 25])
    cycle = DriveCycle("limits", time_s, speed_mps, np.zeros_like(time_s))
    _, trace = run_one(focus, cycle, "backward")
    figures = power_figures(trace, assemble([focus])[0])
    assert figures["motor_torque_limited_s"] == 3.0
    assert figures["motor_power_limited_s"] == 1.0
    top_rad_s = 25.0 * focus.transmission.gear_ratio / focus.wheels.radius_m
    assert figures["motor_speed_max_rpm"] == pytest.approx(top_rad_s * 60.0 / (2.0 * np.pi), rel=1e-12)


def test_the_drivetrain_efficiency_is_the_wheel_traction_over_the_dc_into_the_drive(focus):
    """At a constant 20 m/s on the flat every step drives: the efficiency is the wheel power over
    the battery power less the auxiliaries, the same every step, and below the gearbox's own."""
    from evcli.engine.assembly import assemble

    _, trace = run_one(focus, constant_cycle(20.0, 60.0), "backward")
    figures = power_figures(trace, assemble([focus])[0])
    step = 5
    by_hand = trace["wheel_power_w"][step] / (trace["battery_power_w"][step] - trace["aux_power_w"][step])
    assert figures["drivetrain_efficiency_pct"] == pytest.approx(100.0 * by_hand, rel=1e-9)
    assert figures["drivetrain_efficiency_pct"] < focus.transmission.efficiency_pct  # the gearbox alone bounds it


def test_the_report_leads_with_the_consumption_the_range_and_its_validity(focus):
    """The three lines under the title carry the backward figures as the summary has them, the
    forward one's difference beside, and the validity; summary.json carries the power figures."""
    outcome = run_vehicle(variant(focus), "focus.yaml", constant_cycle(20.0, 120.0))
    s = outcome.summary("backward")
    text = report_markdown(outcome)
    head = text.split("## Vehicle")[0]
    forward_pct = (outcome.summary("forward")["consumption_kwh_per_100km"] / s["consumption_kwh_per_100km"] - 1) * 100
    assert f"**Consumption** (backward; forward {forward_pct:+.1f} %)" in head
    battery = f"**{s['consumption_kwh_per_100km']:.2f} kWh/100 km** at the battery ({s['consumption_wh_per_mi']:.1f}"
    assert battery in head
    assert f"**{s['wall_consumption_kwh_per_100km']:.2f} kWh/100 km** from the wall" in head
    assert f"**Range**: **{s['range_km']:.1f} km** (projected over the window)" in head
    assert "**Valid cycle result**" in head
    assert "## Power and current" in text
    document = json.loads(summary_json(outcome))
    assert document["power"]["forward"] == pytest.approx(outcome.power_figures("forward"), nan_ok=True)
