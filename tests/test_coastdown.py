"""The coast-down road load (road_load kind ``coastdown``): F = A + B v + C v^2 at any speed, the
documents' lbf units converted by hand, a car coasting with its drivetrain turning follows the
coast-down curve exactly (and pays no motor loss for it: the coefficients hold it), both executors
agree (tests/test_executors.py), and a config of the kind runs with a report that says which terms
its rows come from."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from evcli.engine.assembly import assemble
from evcli.physics import road_load
from tests.conftest import (
    FOCUS_EPA_COASTDOWN,
    constant_cycle,
    focus_on_its_coastdown,
    invoke,
    run_one,
    variant,
)


def test_the_documents_units_convert_as_by_hand(focus):
    """1 lbf = 4.4482216 N; 1 lbf/mph = 4.4482216 / 0.44704 = 9.950388 N/(m/s); 1 lbf/mph^2 =
    9.950388 / 0.44704 = 22.25839 N/(m/s)^2: the Focus's 23.05 lbf, 0.3647 lbf/mph and
    0.01897 lbf/mph^2 are 102.5315 N, 3.628906 N/(m/s) and 0.4222416 N/(m/s)^2."""
    r = assemble([focus_on_its_coastdown(focus)])[0].road_load
    np.testing.assert_allclose(
        [r.a_n[0], r.b_n_per_mps[0], r.c_n_per_mps2[0]], [102.5315, 3.628906, 0.4222416], rtol=2e-6
    )


def test_si_and_lbf_coefficients_are_one_road_load(focus):
    lbf = assemble([focus_on_its_coastdown(focus)])[0].road_load
    si = assemble([focus_on_its_coastdown(focus, a_n=102.5315, b_n_per_mps=3.628906, c_n_per_mps2=0.4222416)])[0]
    np.testing.assert_allclose(np.ravel(si.road_load), np.ravel(lbf), rtol=2e-6)


def test_the_force_is_a_plus_b_v_plus_c_v2_at_any_speed(focus):
    spec = focus_on_its_coastdown(focus, a_n=150.0, b_n_per_mps=-2.0, c_n_per_mps2=0.45)
    r = assemble([spec])[0].road_load
    speed_mps = np.linspace(0.01, 60.0, 6000)
    aero_n, rolling_n = road_load.resistance_terms_n(r, 1700.0, speed_mps, 1.0, True)
    np.testing.assert_allclose(aero_n + rolling_n, 150.0 - 2.0 * speed_mps + 0.45 * speed_mps**2, rtol=1e-13)


def test_a_coasting_car_follows_the_coast_down_curve_and_pays_no_motor_loss(focus):
    """Pedal at zero (a driver with no gains): no torque, no brakes, the drivetrain turning. Each
    step then decelerates by the coast-down force over the equivalent mass, taken at the step's
    start speed (the forward step's rule), exactly; and the motor, at zero torque, costs the
    battery nothing, since its loss at zero torque is in the coefficients: the battery gives the
    auxiliaries alone."""
    coasting = variant(
        focus_on_its_coastdown(focus),
        **{"driver.kp_per_mps": 0.0, "driver.ki_per_m": 0.0, "driver.kd_s_per_m": 0.0, "driver.feedforward": False},
    )
    _, trace = run_one(coasting, constant_cycle(30.0, 40.0), "forward")
    vehicle = assemble([coasting])[0]
    r, equivalent_mass_kg = vehicle.road_load, vehicle.body.equivalent_mass_kg[0]
    a_n, b, c = r.a_n[0], r.b_n_per_mps[0], r.c_n_per_mps2[0]
    time_step_s = coasting.simulation.time_step_s
    speed_mps = [30.0]
    for _ in range(len(trace["speed_mps"]) - 1):  # the forward step's own arithmetic, by hand
        v = speed_mps[-1]
        force_n = c * (v * v) + (a_n + (b + 0.0 * v) * v) + 0.0
        speed_mps.append(v + (0.0 - force_n) * (1.0 / equivalent_mass_kg) * time_step_s)
    np.testing.assert_allclose(trace["speed_mps"], speed_mps, rtol=1e-12)
    # and it did slow down, as much as by hand: F / m_eq is 591 N / 1761 kg = 0.34 m/s^2 at 30 m/s
    # and 344 N / 1761 kg = 0.20 m/s^2 at 20 m/s, about 0.26 m/s^2 on average: some 10 m/s in 40 s
    assert 19.0 < trace["speed_mps"][-1] < 21.0
    assert np.all(trace["motor_torque_nm"] == 0.0) and np.all(trace["motor_loss_w"] == 0.0)
    np.testing.assert_allclose(trace["battery_power_w"][1:], coasting.auxiliaries.power_w, rtol=1e-12)


def _config_file(tmp_path, road_load_block: dict, focus) -> object:
    data = focus.model_dump(mode="json")
    data["road_load"] = road_load_block
    path = tmp_path / "coastdown.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_coast_down_config_runs_and_its_report_names_the_terms(focus, tmp_path):
    path = _config_file(tmp_path, {"kind": "coastdown", **FOCUS_EPA_COASTDOWN}, focus)
    result = invoke("run", path, "--cycle", "udds", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    report = " ".join((tmp_path / "out" / "report.md").read_text().split())
    assert "| Road load (coast-down) | A = 102.5 N, B = 3.629 N/(m/s), C = 0.4222 N/(m/s)^2;" in report
    assert "+ coast-down C v^2 work" in report and "+ coast-down A + B v work" in report


@pytest.mark.parametrize(
    ("block", "message"),
    [
        ({"a_lbf": 23.05, "b_lbf_per_mph": 0.3647}, "road_load: give one whole set of coefficients"),
        ({**FOCUS_EPA_COASTDOWN, "a_n": 100.0}, "road_load: give one whole set of coefficients"),
        ({"a_n": 10.0, "b_n_per_mps": -5.0, "c_n_per_mps2": 0.3}, "A + B v + C v^2 falls below 0"),
        ({"kind": "coastdwn", **FOCUS_EPA_COASTDOWN}, "road_load.kind: unknown kind 'coastdwn'; did you mean"),
        ({**FOCUS_EPA_COASTDOWN, "c_lbf_per_mph2": 0.0}, "road_load.c_lbf_per_mph2: must be > 0"),
    ],
)
def test_a_bad_coast_down_is_one_line_naming_the_field(focus, tmp_path, block, message):
    path = _config_file(tmp_path, {"kind": "coastdown", **block}, focus)
    result = invoke("validate", path)
    assert result.exit_code == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr
