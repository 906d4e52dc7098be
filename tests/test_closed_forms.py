"""Whole-engine runs against closed-form solutions."""

import math

import numpy as np
import pytest

from evcli.physics import battery
from evcli.units import GRAVITY_MPS2
from tests.conftest import constant_cycle, run_one, variant


def _steady_chain(spec, speed_mps, grade_frac):
    """Hand calculation of the whole chain at constant speed: road load -> gearbox (eq. 11) ->
    motor (eqs. 7-8) -> inverter -> battery current (eq. 16)."""
    m, rl = spec.body.mass_kg, spec.road_load
    theta = math.atan(grade_frac)
    force_n = (
        0.5 * rl.air_density_kg_m3 * rl.drag_coefficient * rl.frontal_area_m2 * speed_mps** 2
        + m * GRAVITY_MPS2 * (rl.rolling_resistance_coefficient * math.cos(theta) + math.sin(theta))
    )
    g, r, eta = spec.transmission.gear_ratio, spec.wheels.radius_m, spec.transmission.efficiency_pct / 100
    torque_nm = force_n * r / (eta * g)
    w = g * speed_mps / r
    mo = spec.motor
    loss_w = (
        mo.copper_loss_coeff_w_per_nm2 * torque_nm**2
        + mo.iron_loss_coeff_w_per_rad_s * w
        + mo.windage_loss_coeff_w_per_rad3_s3 * w**3
        + mo.constant_loss_w
    )
    dc_w = (torque_nm * w + loss_w) / (mo.inverter_efficiency_pct / 100) + spec.auxiliaries.power_w
    b = spec.battery
    current_a = (
        b.open_circuit_voltage_v - math.sqrt(b.open_circuit_voltage_v**2 - 4 * b.internal_resistance_ohm * dc_w)
    ) / (2 * b.internal_resistance_ohm)
    return force_n, force_n * speed_mps, dc_w, current_a


@pytest.mark.parametrize("method", ["backward", "forward"])
@pytest.mark.parametrize("grade_frac", [0.0, 0.05])
def test_constant_speed_flat_and_grade(focus, method, grade_frac):
    # with feed-forward the forward driver holds the speed from the first step on
    spec = variant(focus, **{"driver.feedforward": True})
    speed_mps, duration_s = 20.0, 300.0
    summary, trace = run_one(spec, constant_cycle(speed_mps, duration_s, grade_frac), method)
    force_n, wheel_w, dc_w, current_a = _steady_chain(focus, speed_mps, grade_frac)
    moving = slice(1, None)
    assert trace["tractive_force_n"][moving] == pytest.approx(force_n, rel=1e-9)
    assert trace["wheel_power_w"][moving] == pytest.approx(wheel_w, rel=1e-9)
    assert trace["battery_power_w"][moving] == pytest.approx(dc_w, rel=1e-9)
    assert trace["battery_current_a"][moving] == pytest.approx(current_a, rel=1e-9)
    capacity_ah = focus.battery.capacity_kwh * 1000 / focus.battery.open_circuit_voltage_v
    expected_soc_pct = focus.battery.initial_soc_pct - current_a * duration_s / (capacity_ah * 3600) * 100
    assert summary["final_soc_pct"] == pytest.approx(expected_soc_pct, rel=1e-9)
    assert summary["distance_km"] == pytest.approx(speed_mps * duration_s / 1000, rel=1e-12)


@pytest.mark.parametrize("grade_frac", [0.0, 0.05])
def test_pid_alone_settles_on_the_steady_state(focus, grade_frac):
    # a PI(D) loop on a constant target: the integral takes up the road load, the error vanishes
    _, trace = run_one(focus, constant_cycle(20.0, 400.0, grade_frac), "forward")
    force_n, _, _, current_a = _steady_chain(focus, 20.0, grade_frac)
    settled = slice(-500, None)  # the last 50 s
    assert trace["speed_mps"][settled] == pytest.approx(20.0, abs=1e-6)
    assert trace["tractive_force_n"][settled] == pytest.approx(force_n, rel=1e-6)
    assert trace["battery_current_a"][settled] == pytest.approx(current_a, rel=1e-6)


def test_battery_at_constant_power_follows_eq16(focus):
    # constant speed gives constant terminal power; eq. (16) gives the current, V = Voc - I R,
    # and eq. (17) the SOC after t seconds
    _, trace = run_one(focus, constant_cycle(25.0, 600.0), "backward")
    power_w = trace["battery_power_w"][1:]
    assert np.ptp(power_w) < 1e-6 * power_w.mean()
    b = focus.battery
    expected_i = (
        b.open_circuit_voltage_v - math.sqrt(b.open_circuit_voltage_v**2 - 4 * b.internal_resistance_ohm * power_w[0])
    ) / (2 * b.internal_resistance_ohm)
    assert trace["battery_current_a"][1:] == pytest.approx(expected_i, rel=1e-12)
    assert trace["battery_voltage_v"][1:] == pytest.approx(
        b.open_circuit_voltage_v - expected_i * b.internal_resistance_ohm
    )
    assert trace["battery_loss_w"][1:] == pytest.approx(expected_i**2 * b.internal_resistance_ohm)
    assert battery.current_a(power_w[0], b.open_circuit_voltage_v, b.internal_resistance_ohm) == pytest.approx(
        expected_i
    )


def test_coast_down_matches_the_analytic_solution(focus):
    """No drive, no brakes: m_eq dv/dt = -(A + B v^2) with A = m g C_r and B = 1/2 rho C_d A_f, so
    v(t) = sqrt(A/B) tan(atan(v0 sqrt(B/A)) - sqrt(A B) t / m_eq) until it stops."""
    coasting = variant(
        focus,
        **{
            "driver.kp_per_mps": 0.0,
            "driver.ki_per_m": 0.0,
            "driver.kd_s_per_m": 0.0,
            "driver.feedforward": False,
            "simulation.time_step_s": 0.01,
        },
    )
    v0 = 30.0
    cycle = constant_cycle(v0, 200.0)  # the target is irrelevant: the driver's gains are zero
    summary, trace = run_one(coasting, cycle, "forward")
    rl = focus.road_load
    a_n = focus.body.mass_kg * GRAVITY_MPS2 * rl.rolling_resistance_coefficient
    b_n_per_v2 = 0.5 * rl.air_density_kg_m3 * rl.drag_coefficient * rl.frontal_area_m2
    from evcli.engine.assembly import assemble

    m_eq = float(assemble([focus])[0].body.equivalent_mass_kg[0])
    t = trace["time_s"]
    phase = math.atan(v0 * math.sqrt(b_n_per_v2 / a_n)) - math.sqrt(a_n * b_n_per_v2) * t / m_eq
    analytic = np.where(phase > 0, math.sqrt(a_n / b_n_per_v2) * np.tan(np.maximum(phase, 0.0)), 0.0)
    assert np.max(np.abs(trace["speed_mps"] - analytic)) < 0.01  # m/s, explicit Euler at dt = 0.01 s
    assert trace["speed_mps"][-1] < 20.0  # it really slowed down
    assert np.all(trace["motor_torque_nm"] == 0.0) and np.all(trace["friction_brake_power_w"] == 0.0)
    # the kinetic energy lost is exactly the road-load work
    assert summary["wheel_energy_kwh"] == pytest.approx(0.0, abs=1e-12)
    lost_kwh = -summary["kinetic_change_kwh"]
    assert lost_kwh == pytest.approx(summary["aero_work_kwh"] + summary["rolling_work_kwh"], rel=1e-9)
