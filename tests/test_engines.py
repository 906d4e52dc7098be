"""Invariants of both engines on the bundled cycles: the ledger closes, forward agrees with
backward, forward converges in dt, batches equal single runs."""

import numpy as np
import pytest

from evcli.engine.assembly import assemble
from evcli.engine.simulation import cycle_grid, simulate
from evcli.inputs.cycles import bundled_cycle_names, resolve_cycle
from tests.conftest import constant_cycle, hilly_cycle, run_one, variant


@pytest.fixture(scope="module")
def focus_runs(focus):
    """Summaries of focus on every bundled cycle, both methods."""
    return {
        (name, method): run_one(focus, resolve_cycle(name), method, keep_traces=False)[0]
        for name in bundled_cycle_names()
        for method in ("backward", "forward")
    }


@pytest.mark.parametrize("name", bundled_cycle_names())
@pytest.mark.parametrize("method", ["backward", "forward"])
def test_energy_ledger_closes(focus_runs, name, method):
    s = focus_runs[(name, method)]
    assert abs(s["ledger_residual_kwh"]) < 1e-3 * s["battery_energy_out_kwh"]
    assert abs(s["ledger_residual_pct"]) < 0.1
    # and the wheel side: wheel energy = kinetic change + road-load work (+ what was not delivered)
    assert abs(s["mechanical_residual_kwh"]) < 1e-3 * s["wheel_traction_energy_kwh"]
    for loss in (
        "motor_loss_kwh",
        "inverter_loss_kwh",
        "transmission_loss_kwh",
        "battery_loss_kwh",
        "friction_brake_kwh",
    ):
        assert s[loss] >= 0.0


@pytest.mark.parametrize("name", ["udds", "hwfet", "nedc", "wltc_class3b"])
def test_forward_agrees_with_backward_and_tracks_the_cycle(focus_runs, name):
    back, fwd = focus_runs[(name, "backward")], focus_runs[(name, "forward")]
    assert fwd["net_battery_energy_kwh"] == pytest.approx(back["net_battery_energy_kwh"], rel=0.02)
    assert fwd["epa_band_inside_pct"] >= 99.0
    assert fwd["distance_km"] == pytest.approx(back["distance_km"], rel=0.005)


def test_consumption_is_in_the_plausibility_band(focus_runs):
    # docs/model.md: a compact BEV uses about 10-14 kWh/100 km on UDDS, more on HWFET and WLTC 3b
    udds = focus_runs[("udds", "backward")]["consumption_kwh_per_100km"]
    assert 10.0 <= udds <= 14.0
    for other in ("hwfet", "wltc_class3b", "us06"):
        assert focus_runs[(other, "backward")]["consumption_kwh_per_100km"] > udds


def test_forward_converges_in_the_time_step(focus):
    udds = resolve_cycle("udds")
    coarse = run_one(focus, udds, "forward", keep_traces=False)[0]["net_battery_energy_kwh"]
    half = variant(focus, **{"simulation.time_step_s": focus.simulation.time_step_s / 2})
    fine = run_one(half, udds, "forward", keep_traces=False)[0]["net_battery_energy_kwh"]
    assert abs(coarse - fine) < 0.005 * fine


def _summaries(specs, cycle, method, executor="compiled"):
    vehicle, driver, time_step_s = assemble(specs)
    return simulate(method, vehicle, driver, cycle_grid(method, cycle, time_step_s), False, executor).summary


@pytest.mark.parametrize("executor", ["compiled", "numpy"])
@pytest.mark.parametrize("method", ["backward", "forward"])
def test_batch_of_identical_vehicles_equals_the_single_run(focus, method, executor):
    cycle = resolve_cycle("ece15")
    single = _summaries([focus], cycle, method, executor)
    batch = _summaries([focus] * 5, cycle, method, executor)
    for key, value in single.items():
        assert np.array_equal(batch[key], np.repeat(value, 5), equal_nan=True), key


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_batch_of_different_masses_gives_each_its_own_result(focus, method):
    cycle = resolve_cycle("udds")
    specs = [variant(focus, **{"body.mass_kg": m}) for m in (1200.0, 1700.0, 2400.0)]
    batch = _summaries(specs, cycle, method)
    for i, spec in enumerate(specs):
        single = _summaries([spec], cycle, method)
        for key, value in single.items():
            atol = 1e-12 if "residual" in key else 1e-15
            np.testing.assert_allclose(batch[key][i], value[0], rtol=1e-12, atol=atol, err_msg=key)
    # and mass matters: heavier uses more
    assert batch["net_battery_energy_kwh"][0] < batch["net_battery_energy_kwh"][1] < batch["net_battery_energy_kwh"][2]


def test_a_weak_vehicle_falls_short_and_says_so(focus):
    weak = variant(focus, **{"motor.max_power_kw": 20.0})
    back, back_trace = run_one(weak, resolve_cycle("us06"), "backward")
    fwd, fwd_trace = run_one(weak, resolve_cycle("us06"), "forward")
    assert back["shortfall_time_s"] > 0 and back["shortfall_max_n"] > 0 and back["shortfall_energy_kwh"] > 0
    assert fwd["epa_band_inside_pct"] < 99.0 and fwd["distance_short_km"] > 0
    # neither engine puts more than P_max * eta_g on the road (eqs. 9 and 11); forward's speed is
    # limited by that, backward's by definition follows the cycle and books the rest as shortfall
    wheel_limit_w = 20_000.0 * weak.transmission.efficiency_pct / 100
    assert back_trace["wheel_power_w"].max() <= wheel_limit_w * (1 + 1e-9)
    assert fwd_trace["wheel_power_w"].max() <= wheel_limit_w * 1.01  # limit read at the step's start speed


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_a_full_battery_takes_no_charge_above_its_ceiling(focus, method):
    # 20 m/s down a 5 % slope regenerates ~9 kW: from 94 % the battery reaches its 95 % ceiling,
    # then it takes no more charge and the friction brakes hold the speed
    nearly_full = variant(focus, **{"battery.initial_soc_pct": 94.0})
    s, trace = run_one(nearly_full, constant_cycle(20.0, 900.0, grade_frac=-0.05), method)
    soc = trace["soc_pct"]
    assert soc.max() <= 95.0 + 1e-9
    full = soc >= 95.0 - 1e-9
    assert full.any() and not full[0]
    after = np.flatnonzero(full)[0] + 1
    assert np.all(trace["battery_power_w"][after:] >= -1e-6)  # no charging once full
    assert np.all(trace["friction_brake_power_w"][after + 10 :] > 0.0)
    assert np.all(trace["friction_brake_power_w"][1 : after - 10] < 1e-6)  # before: regen took it all
    assert abs(s["ledger_residual_pct"]) < 1e-6


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_batch_results_are_bit_for_bit_those_of_single_runs(focus, method):
    # a mixed batch: one vehicle runs flat out of battery, the others do not
    cycle = resolve_cycle("wltc")
    specs = [
        focus,
        variant(focus, **{"battery.capacity_kwh": 2.0}),
        variant(focus, **{"body.mass_kg": 2100.0}),
        variant(focus, **{"driver.feedforward": False}),
    ]
    batch = _summaries(specs * 3, cycle, method)
    for i, spec in enumerate(specs):
        single = _summaries([spec], cycle, method)
        for key, value in single.items():
            assert np.array_equal(batch[key][i::4], np.repeat(value, 3), equal_nan=True), (i, key)


def test_a_hill_start_in_a_batch_is_that_of_a_single_run(focus):
    """On a grade, a weak vehicle rolls back at a hill start while a strong one pulls away: the
    strong one's distance (where its grade is read) is its own, as in a single run."""
    specs = [focus, variant(focus, **{"motor.max_power_kw": 18.0, "motor.max_torque_nm": 90.0})]
    batch = _summaries(specs, hilly_cycle(), "forward")
    for i, spec in enumerate(specs):
        single = _summaries([spec], hilly_cycle(), "forward")
        for key, value in single.items():
            assert np.array_equal(batch[key][i : i + 1], value, equal_nan=True), (i, key)
