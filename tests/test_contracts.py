"""Contract tests: every component kind held to the physical invariants its place in the chain
needs (signs, losses >= 0, limits respected, continuity at the limits, energy closing through the
chain), and properties over random vehicles (the SOC stays in its window, the ledger closes,
consumption rises with mass and drag).

Each section with kinds is tested for every kind the spec knows (``spec.KINDS``): a new kind
without an example config in ``EXAMPLES`` fails here until it has one.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from evcli import units
from evcli.control.pid import pid_pedal
from evcli.engine.assembly import ASSEMBLY, driver_records, spec_columns, spec_kinds, vehicle_records
from evcli.engine.records import Vehicle as VehicleRecords
from evcli.engine.step import vehicle_at_step
from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import KINDS
from evcli.physics import brakes, powertrain, road_load, transmission
from evcli.physics.battery_thermal import initial_state as pack_state0
from tests.conftest import (
    KIND_EXAMPLES,
    invoke,
    run_one,
    variant,
)

# an example spec of each kind of each section (tests/conftest.py)
EXAMPLES = KIND_EXAMPLES
KIND_CASES = [
    pytest.param(section, kind, id=f"{section}:{kind}") for section, members in KINDS.items() for kind in members
]

SPEEDS_MPS = np.linspace(0.0, 60.0, 601)
# each motor kind's envelope in closed form: eqs. (9)-(10); the map's curve, linear between its
# points (np.interp) and zero above its top speed
ENVELOPES = {
    "loss_constants": lambda m, w: np.minimum(m.max_torque_nm, m.max_power_w / np.maximum(w, 1e-6)),
    "loss_map": lambda m, w: np.where(
        w > m.speed_axis_rad_s[0, -1], 0.0, np.interp(w, m.speed_axis_rad_s[0], m.max_torque_curve_nm[0])
    ),
}
ENVELOPES["efficiency_map"] = ENVELOPES["loss_map"]  # run as the loss map it amounts to
ENVELOPES["fastsim_curve"] = ENVELOPES["loss_map"]  # the map of its curve, min(T_max, P_max / w) at its speeds
ENVELOPES["rated"] = ENVELOPES["loss_constants"]  # run as the loss-constants motor its shares amount to
TOP_SPEED_RAD_S = {kind: 10_000.0 / units.RPM_PER_RAD_S for kind in ("loss_map", "efficiency_map")}  # its last speed
TOP_SPEED_RAD_S["fastsim_curve"] = 12_000.0 / units.RPM_PER_RAD_S  # tests/conftest.FASTSIM_CURVE_FOCUS_MOTOR


def _vehicle_of(section: str, kind: str) -> VehicleRecords:
    """The example vehicle of a kind, its records of columns (as the numpy executor reads them)."""
    spec = EXAMPLES[(section, kind)]()
    assert spec_kinds(spec)[section] == kind
    records = vehicle_records(spec_columns([spec]), spec_kinds(spec))
    return records


def test_every_kind_has_an_example_and_an_assembly_case():
    for section, members in KINDS.items():
        for kind in members:
            assert (section, kind) in EXAMPLES, f"{section}.kind {kind} has no example config for its contract tests"
            assert spec_kinds(EXAMPLES[section, kind]())[section] == kind, f"the example of {section}.kind {kind}"
            assert kind in ASSEMBLY[section], f"{section}.kind {kind} has no assembly case"


@pytest.mark.parametrize(("section", "kind"), [c for c in KIND_CASES if c.values[0] == "motor"])
def test_motor_limits_losses_and_inverse(section, kind):
    v = _vehicle_of(section, kind)
    m = v.motor
    speed_rad_s = powertrain.motor_speed_rad_s(v, SPEEDS_MPS)
    limit_nm = powertrain.motor_torque_limit_nm(m, speed_rad_s)
    # the kind's envelope, never negative nor rising with speed, continuous up to the motor's top
    # speed (no jump at the base speed)
    np.testing.assert_allclose(limit_nm, ENVELOPES[kind](m, speed_rad_s), rtol=1e-12, atol=1e-9)
    assert np.all(limit_nm >= 0.0)
    assert np.all(np.diff(limit_nm) <= 1e-9)
    below_top = speed_rad_s < TOP_SPEED_RAD_S.get(kind, np.inf)
    assert np.max(np.abs(np.diff(limit_nm[below_top]))) < 0.05 * np.max(limit_nm)
    # losses >= 0 everywhere in the envelope, motoring and generating
    for share in (-1.0, -0.5, 0.0, 0.5, 1.0):
        assert np.all(powertrain.motor_loss_w(m, share * limit_nm, speed_rad_s) >= 0.0)
    # the torque for an electrical power inverts eq. (8) on the motoring side of the envelope
    torque_nm = 0.7 * limit_nm
    ac_w = torque_nm * speed_rad_s + powertrain.motor_loss_w(m, torque_nm, speed_rad_s)
    np.testing.assert_allclose(
        powertrain.motor_torque_for_power_nm(m, ac_w, speed_rad_s), torque_nm, rtol=1e-9, atol=1e-6
    )


@pytest.mark.parametrize(("section", "kind"), [c for c in KIND_CASES if c.values[0] == "transmission"])
def test_transmission_loses_and_inverts(section, kind):
    v = _vehicle_of(section, kind)
    request_n = np.linspace(-8000.0, 8000.0, 161)
    split = powertrain.split_wheel_force(v, request_n, *powertrain.torque_limits_nm(v, 15.0, 15.0, 1e9))
    flows = powertrain.powertrain_flows(v, split, 15.0)
    assert np.all(flows.transmission_loss_w >= -1e-9)  # >= 0, motoring and regenerating
    t, radius_m = v.transmission, v.wheels.radius_m
    torque_nm = transmission.motor_torque_from_wheel_force_nm(request_n, t.gear_ratio, radius_m, t.efficiency)
    back_n = transmission.wheel_force_from_motor_torque_n(torque_nm, t.gear_ratio, radius_m, t.efficiency)
    np.testing.assert_allclose(back_n, request_n, rtol=1e-12)


@pytest.mark.parametrize(("section", "kind"), [c for c in KIND_CASES if c.values[0] == "road_load"])
def test_road_load_signs(section, kind):
    v = _vehicle_of(section, kind)
    mass_kg = v.body.mass_kg
    (cos_up, sin_up), (_, sin_down) = road_load.grade_cos_sin(0.08), road_load.grade_cos_sin(-0.08)
    aero_n, rolling_n = road_load.resistance_terms_n(v.road_load, mass_kg, SPEEDS_MPS, cos_up, True)
    assert aero_n[0] == 0.0 and np.all(np.diff(aero_n) > 0.0)  # resists, rising with speed
    assert np.all(rolling_n > 0.0) and np.all(aero_n + rolling_n > 0.0)  # resists at every speed
    assert road_load.grade_force_n(mass_kg, sin_up) > 0.0 > road_load.grade_force_n(mass_kg, sin_down)
    _, standing_n = road_load.resistance_terms_n(v.road_load, mass_kg, 0.0 * SPEEDS_MPS, cos_up, False)
    assert np.all(standing_n == 0.0)  # a reaction at a standstill, never a push


@pytest.mark.parametrize(("section", "kind"), [c for c in KIND_CASES if c.values[0] in ("battery", "battery_thermal")])
def test_battery_chain_closes_and_respects_eq15(section, kind):
    request_n = np.linspace(-6000.0, 6000.0, 121)
    for soc_frac, speed_mps in itertools.product((0.25, 0.6, 0.9), (3.0, 15.0, 35.0)):
        vehicle = _vehicle_of(section, kind)
        pack_k = pack_state0(vehicle.battery_thermal).temperature_k
        v = vehicle_at_step(vehicle, soc_frac, pack_k, 293.15, 0.0, np.nan)  # the battery as it is at that SOC
        b = v.battery
        limits_nm = powertrain.torque_limits_nm(v, speed_mps, speed_mps, b.max_charge_power_w)
        split = powertrain.split_wheel_force(v, request_n, *limits_nm)
        f = powertrain.powertrain_flows(v, split, speed_mps)
        # within eq. (15) (traction limited there) and the charge rating
        assert np.all(f.battery_power_w <= b.max_discharge_power_w * (1 + 1e-9))
        assert np.all(f.battery_power_w >= -(b.max_charge_power_w + 1e-6))
        assert np.all(f.battery_voltage_v >= 0.5 * b.open_circuit_voltage_v)
        # current follows power; the resistive loss is >= 0
        assert np.all(np.sign(f.battery_current_a) == np.sign(f.battery_power_w))
        assert np.all(f.battery_loss_w >= 0.0)
        # every loss >= 0 and the chain closes: chemical = wheel + every loss + aux, step by step
        for loss in (f.motor_loss_w, f.inverter_loss_w, f.friction_brake_power_w):
            assert np.all(loss >= -1e-9)
        chain_w = (
            (f.wheel_power_w + f.friction_brake_power_w + f.transmission_loss_w + f.motor_loss_w + f.inverter_loss_w)
            + f.battery_loss_w
            + f.aux_power_w
        )
        np.testing.assert_allclose(f.battery_chemical_power_w, chain_w, rtol=1e-9, atol=1e-6)
        # a braking request is met in full: regeneration plus friction
        braking = request_n < 0
        np.testing.assert_allclose(
            (split.motor_wheel_force_n - split.friction_brake_force_n)[braking], request_n[braking], rtol=1e-12
        )


def test_regen_fade_is_a_continuous_share():
    speeds = np.linspace(0.0, 10.0, 1001)
    fade = brakes.regen_fade_factor(speeds, 1.5, 4.0)
    assert fade[0] == 0.0 and fade[-1] == 1.0 and np.all((fade >= 0) & (fade <= 1))
    assert np.all(np.diff(fade) >= 0) and np.max(np.diff(fade)) < 0.01  # no jump at either end


@pytest.mark.parametrize(("section", "kind"), [c for c in KIND_CASES if c.values[0] == "driver"])
def test_driver_pedal_stays_in_range_and_does_not_wind_up(section, kind):
    spec = EXAMPLES[(section, kind)]()
    driver = driver_records(spec_columns([spec]), spec_kinds(spec))
    errors = np.linspace(-30.0, 30.0, 61)
    pedal, integral = pid_pedal(driver, errors, np.zeros_like(errors), np.zeros_like(errors), 0.0, 0.1)
    assert np.all(np.abs(pedal) <= 1.0)
    assert np.all(np.sign(pedal) == np.sign(errors))  # from rest, the pedal follows the error's sign
    saturated = np.abs(pedal) == 1.0
    assert saturated.any() and np.all(integral[saturated] == 0.0)  # anti-windup


# --- properties over random vehicles ---------------------------------------------------------------

VEHICLES = st.fixed_dictionaries(
    {
        "body.mass_kg": st.floats(900.0, 3000.0),
        "road_load.drag_coefficient": st.floats(0.2, 0.45),
        "road_load.rolling_resistance_coefficient": st.floats(0.006, 0.015),
        "battery.capacity_kwh": st.floats(1.0, 100.0),
        "battery.initial_soc_pct": st.floats(22.0, 94.0),
        "motor.max_power_kw": st.floats(30.0, 250.0),
        "auxiliaries.power_w": st.floats(0.0, 2000.0),
    }
)
RANDOM = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@RANDOM
@given(changes=VEHICLES, method=st.sampled_from(["backward", "forward"]))
def test_random_vehicles_keep_the_soc_window_and_close_the_ledger(focus, changes, method):
    spec = variant(focus, **changes)
    summary, trace = run_one(spec, resolve_cycle("us06"), method)
    soc = trace["soc_pct"]
    assert soc.max() <= spec.battery.soc_max_pct + 1e-9
    assert soc[:-1].min() >= spec.battery.soc_min_pct  # only the last row may pass the floor, where the drive ends
    assert abs(summary["ledger_residual_pct"]) < 0.1
    assert abs(summary["mechanical_residual_kwh"]) <= 1e-3 * max(summary["wheel_traction_energy_kwh"], 1e-3)


@RANDOM
@given(changes=VEHICLES, method=st.sampled_from(["backward", "forward"]))
def test_consumption_rises_with_mass_and_drag(focus, changes, method):
    spec = variant(focus, **{**changes, "battery.capacity_kwh": 100.0, "battery.initial_soc_pct": 90.0})
    udds = resolve_cycle("udds")
    base = run_one(spec, udds, method, keep_traces=False)[0]["net_battery_energy_kwh"]
    for path, factor in (("body.mass_kg", 1.1), ("road_load.drag_coefficient", 1.1)):
        heavier = variant(spec, **{path: getattr(spec, path.split(".")[0]).model_dump()[path.split(".")[1]] * factor})
        assert run_one(heavier, udds, method, keep_traces=False)[0]["net_battery_energy_kwh"] > base, path


def test_one_batch_runs_vehicles_of_every_kind(tmp_path):
    """`evsim batch` over the example of every kind together (each group of shared kinds is one
    engine call): every run valid on UDDS, the paper's own check included (it reads the motor's
    and the battery's numbers, which other kinds hold as tables or not at all)."""
    import json

    import yaml

    paths = []
    for (section, kind), example in EXAMPLES.items():
        path = tmp_path / f"{section}-{kind}.yaml"
        path.write_text(yaml.safe_dump(example().model_dump(mode="json")))
        paths.append(path)
    result = invoke("batch", *paths, "--cycles", "udds", "--out", tmp_path / "out", "--jobs", "1")
    assert result.exit_code == 0, result.output
    runs = json.loads((tmp_path / "out" / "batch.json").read_text())["runs"]
    assert len(runs) == len(EXAMPLES) and all(run["valid"] for run in runs)
    # every kind's report says what it is and carries the rows it adds
    for (section, kind), example in EXAMPLES.items():
        spec = example()
        report = (tmp_path / "out" / f"{section}-{kind}-udds" / "report.md").read_text()
        component = getattr(spec, section)
        if hasattr(component, "report_text") and section in ("battery_thermal", "cabin"):
            assert component.report_text(spec.conditions) in report, (section, kind)
        for _, label, _, _ in getattr(component, "SUMMARY_ROWS", ()):
            assert label in report, (section, kind, label)
