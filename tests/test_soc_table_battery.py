"""The SOC-table battery (battery kind ``soc_table``): flat tables are the paper's constant
battery, eq. (15)'s power limit follows the tables at each step's SOC, the voltage sags toward
empty, the ledger closes within the closed-form error of taking V_oc at each step's start, and
both executors agree (tests/test_executors.py)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from evcli.engine.assembly import assemble
from evcli.engine.step import vehicle_at_step
from evcli.engine.totals import POWER_LIMIT_BAND
from evcli.inputs.cycles import resolve_cycle
from evcli.physics import battery, powertrain
from evcli.physics.battery_thermal import initial_state as pack_state0
from tests.conftest import (
    EXAMPLE_SOC_TABLE,
    focus_with_soc_table,
    invoke,
    run_one,
    variant,
)

FLAT = {
    "open_circuit_voltage_v": [350.0] * 7,
    "discharge_resistance_ohm": [0.1] * 7,
    "charge_resistance_ohm": [0.1] * 7,
}


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_flat_tables_are_the_constant_battery(focus, method):
    constant_summary, constant_trace = run_one(focus, resolve_cycle("udds"), method)
    summary, trace = run_one(focus_with_soc_table(focus, **FLAT), resolve_cycle("udds"), method)
    for name, expected in constant_summary.items():
        np.testing.assert_allclose(summary[name], expected, rtol=1e-12, atol=1e-12, equal_nan=True, err_msg=name)
    for column, expected in constant_trace.items():
        np.testing.assert_allclose(trace[column], expected, rtol=1e-12, atol=1e-9, err_msg=column)


def test_eq15_follows_the_tables(focus):
    """At 20 % SOC (between 10 % and 30 %, halfway): V_oc = 337.5 V and R = 0.12 ohm, so eq. (15)
    allows 250 (337.5 - 250) / 0.12 = 182.29 kW; at 95 %: V_oc = 395 V, R = 0.10 ohm, 362.5 kW."""
    b = assemble([focus_with_soc_table(focus)])[0].battery
    for soc_frac, voc_v, resistance_ohm in ((0.2, 337.5, 0.12), (0.95, 395.0, 0.10)):
        now = battery.at_soc(b, np.array([soc_frac]))
        np.testing.assert_allclose(now.open_circuit_voltage_v, voc_v, rtol=1e-12)
        np.testing.assert_allclose(now.max_discharge_power_w, 250.0 * (voc_v - 250.0) / resistance_ohm, rtol=1e-12)


@pytest.mark.parametrize(("method", "band"), [("backward", 1e-9), ("forward", POWER_LIMIT_BAND)])
def test_the_battery_never_gives_more_than_eq15_at_its_soc(focus, method, band):
    """A weak pack (three times the example's resistance, a 295 V floor: eq. (15) allows about
    50 kW at 40 % SOC, less than the motor's 107 kW) started at 40 % on US06: at every step the
    battery power stays within eq. (15) at the SOC the step started from, and it reaches it. The
    backward step reads the limit at the speed it travels at, exactly; the forward step at its
    start speed and its predicted mid-step speed, which it then leaves by a little when it
    accelerates (within POWER_LIMIT_BAND, as for the constant battery)."""
    weak = [3.0 * r for r in EXAMPLE_SOC_TABLE["discharge_resistance_ohm"]]
    spec = variant(
        focus_with_soc_table(focus, discharge_resistance_ohm=weak),
        **{"battery.min_voltage_v": 295.0, "battery.initial_soc_pct": 40.0},
    )
    _, trace = run_one(spec, resolve_cycle("us06"), method)
    b = assemble([spec])[0].battery
    limit_w = battery.at_soc(b, trace["soc_pct"][:-1] / 100.0).max_discharge_power_w
    assert np.all(trace["battery_power_w"][1:] <= limit_w * (1 + band))
    assert np.max(trace["battery_power_w"][1:] / limit_w) > 0.99


def test_the_voltage_sags_toward_empty(focus):
    vehicle = assemble([focus_with_soc_table(focus)])[0]
    request_n = np.full(5, 3000.0)
    voltages = []
    for soc_frac in (0.9, 0.6, 0.3, 0.15, 0.05):
        v = vehicle_at_step(vehicle, soc_frac, pack_state0(vehicle.battery_thermal).temperature_k, 293.15, 0.0, np.nan)
        split = powertrain.split_wheel_force(v, request_n, *powertrain.torque_limits_nm(v, 20.0, 20.0, 1e9))
        voltages.append(powertrain.powertrain_flows(v, split, 20.0).battery_voltage_v[0])
    assert np.all(np.diff(voltages) < 0.0)


def test_the_energy_between_two_socs_integrates_the_table(focus):
    """From empty to full, by the trapezoid rule on the table (exact for its linear segments):
    0.1 x 315 + 0.2 x 337.5 + 0.2 x 350 + 0.2 x 361.5 + 0.2 x 379 + 0.1 x 395 = 356.6 V, times
    the charge capacity."""
    spec = focus_with_soc_table(focus)
    b = assemble([spec])[0].battery
    expected_kwh = 356.6 * spec.battery.capacity_ah / 1000.0
    np.testing.assert_allclose(battery.energy_between_kwh(b, 0.0, 1.0), expected_kwh, rtol=1e-12)
    halves = battery.energy_between_kwh(b, 0.0, 0.55) + battery.energy_between_kwh(b, 0.55, 1.0)
    np.testing.assert_allclose(halves, expected_kwh, rtol=1e-12)


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_the_ledger_closes_within_the_error_of_v_oc_at_the_steps_start(focus, method):
    """Each step books the chemical energy I V_oc(SOC_k) dt at its starting SOC; the SOC side
    integrates V_oc over the SOC the step crossed. Their difference over a step is at most
    1/2 max|dV_oc/dSOC| (I dt)^2 / Q, so the residual over the cycle is at most that summed."""
    spec = focus_with_soc_table(focus)
    summary, trace = run_one(spec, resolve_cycle("udds"), method)
    time_step_s = float(np.diff(trace["time_s"])[0])
    table = EXAMPLE_SOC_TABLE
    steepest_v = np.max(np.diff(table["open_circuit_voltage_v"]) / (np.diff(table["soc_pct"]) / 100.0))
    charge_as = spec.battery.capacity_ah * 3600.0
    bound_kwh = 0.5 * steepest_v * np.sum((trace["battery_current_a"][1:] * time_step_s) ** 2) / charge_as / 3.6e6
    assert abs(summary["ledger_residual_kwh"]) <= bound_kwh
    assert abs(summary["ledger_residual_kwh"]) > 0.0  # the tables are not flat: there is something to bound


def test_a_soc_table_config_runs_with_its_report(focus, tmp_path):
    path = tmp_path / "table.yaml"
    path.write_text(yaml.safe_dump(focus_with_soc_table(focus).model_dump(mode="json")))
    result = invoke("run", path, "--cycle", "udds", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    report = " ".join((tmp_path / "out" / "report.md").read_text().split())
    assert "V_oc 300-400 V, R 0.1-0.16 ohm discharging, 0.11-0.176 ohm charging, over SOC (soc_table)" in report


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"soc_pct": [0.0, 10.0, 30.0, 50.0, 70.0, 90.0, 95.0]}, "soc_pct must run from 0 to 100"),
        ({"charge_resistance_ohm": [0.1] * 6}, "charge_resistance_ohm has 6 values; it needs one per soc_pct (7)"),
        ({"min_voltage_v": 160.0}, "at 10 % V_oc is 330 V"),
    ],
)
def test_a_bad_soc_table_is_one_line(focus, tmp_path, changes, message):
    data = focus_with_soc_table(focus).model_dump(mode="json")
    data["battery"].update(changes)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    result = invoke("validate", path)
    assert result.exit_code == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_resistance_scale_multiplies_both_tables(focus):
    """battery.resistance_scale (what a sweep varies the tables by): at 2, the resistance at any
    SOC doubles, charging and discharging, and so does eq. (15)'s denominator."""
    spec = focus_with_soc_table(focus)
    scaled = variant(spec, **{"battery.resistance_scale": 2.0})
    soc = np.array([0.2, 0.55, 0.95])
    base, doubled = (battery.at_soc(assemble([s])[0].battery, soc) for s in (spec, scaled))
    np.testing.assert_allclose(doubled.internal_resistance_ohm, 2.0 * base.internal_resistance_ohm, rtol=1e-12)
    np.testing.assert_allclose(doubled.charge_resistance_ohm, 2.0 * base.charge_resistance_ohm, rtol=1e-12)
    np.testing.assert_allclose(doubled.max_discharge_power_w, 0.5 * base.max_discharge_power_w, rtol=1e-12)
