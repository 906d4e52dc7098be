"""The LQR driver (`driver.kind: lqr`): its gains from the Riccati equation, checked against the
paper's published gain and against the double integrator's closed form; driving the Focus."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from evcli.control.lqr import lqr_gain, speed_loop_gains
from evcli.engine.assembly import assemble
from evcli.engine.driver_stability import pedal_authority_mps2
from evcli.inputs.cycles import resolve_cycle
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, invoke

LQR = {"kind": "lqr", "error_weight_per_mps2": 0.25, "integral_weight_per_m2": 0.04, "pedal_weight_per_frac2": 1.0}


def with_lqr(spec, **weights):
    data = spec.model_dump()
    data["driver"] = {**LQR, "feedforward": False, **weights}
    return type(spec).model_validate(data)


def test_the_papers_lqr_gain():
    """The paper's Figure 5 system (A = [1, 0; 2, 0], B = [1; 0], C = [0, 1]) with Q = 1000 C'C
    and R = 1 gives its published K = [12.2912, 31.6228]."""
    a = np.array([[1.0, 0.0], [2.0, 0.0]])
    b = np.array([[1.0], [0.0]])
    c = np.array([[0.0, 1.0]])
    k = lqr_gain(a, b, 1000.0 * c.T @ c, np.eye(1))
    np.testing.assert_allclose(k, [[12.2912, 31.6228]], atol=5e-5)


def test_the_speed_loop_gains_by_closed_form():
    """For x = (integral of e, e), x' = (e, -b u): k_i = sqrt(q_i / r), k_p = sqrt(q_e / r + 2 k_i / b)
    (the double integrator's Riccati solution with the input scaled by b), which the drive takes,
    is what the Riccati solver of the Hamiltonian's eigenvectors gives for the same system."""
    b = np.array([2.0, 3.355, 5.0])
    kp, ki = speed_loop_gains(b, 0.25, 0.04, 2.0)
    np.testing.assert_allclose(ki, np.sqrt(0.04 / 2.0), rtol=1e-10)
    np.testing.assert_allclose(kp, np.sqrt(0.25 / 2.0 + 2.0 * np.sqrt(0.04 / 2.0) / b), rtol=1e-10)
    for authority, p, i in zip(b, kp, ki, strict=True):
        a = np.array([[0.0, 1.0], [0.0, 0.0]])
        k = lqr_gain(a, np.array([[0.0], [-authority]]), np.diag([0.04, 0.25]), np.array([[2.0]]))
        np.testing.assert_allclose([-k[0, 1], -k[0, 0]], [p, i], rtol=1e-9)


@pytest.mark.parametrize(
    "weights",
    [
        {"error_weight_per_mps2": 1e6, "integral_weight_per_m2": 1e6, "pedal_weight_per_frac2": 1e-300},
        {"error_weight_per_mps2": 1.0, "integral_weight_per_m2": 1.0, "pedal_weight_per_frac2": 5e-324},
    ],
)
def test_an_lqr_whose_gains_are_beyond_any_step_is_refused_in_one_line(tmp_path, weights):
    """Weights within bounds whose gains no step can hold (main: "Singular matrix", exit 3, or
    NumPy's warnings then exit 3): refused as an unstable loop, naming its gains, not a PID's
    field the LQR has not got."""
    data = yaml.safe_load(FOCUS_YAML.read_text())
    data["driver"] = {"kind": "lqr", **weights, "feedforward": True}
    (tmp_path / "car.yaml").write_text(yaml.safe_dump(data))
    result = invoke("run", tmp_path / "car.yaml", "--cycle", "ece15", "-o", tmp_path / "out")
    assert result.exit_code == 2, result.output
    errors = [line for line in result.stderr.splitlines() if not line.startswith("evsim: note:")]
    assert len(errors) == 1 and "unstable" in errors[0] and "kd_s_per_m" not in errors[0]
    assert "an LQR's error weights" in result.stderr and not (tmp_path / "out").exists()


def test_the_lqr_drives_the_focus(focus):
    """The Focus with an LQR driver follows UDDS (a valid result) and its gains are those of the
    closed form for its accelerator's authority."""
    spec = with_lqr(focus)
    vehicle, driver, _ = assemble([spec])
    b = float(pedal_authority_mps2(vehicle)[0][0])
    assert float(driver.kp_per_mps[0]) == pytest.approx(np.sqrt(0.25 + 2.0 * 0.2 / b), rel=1e-10)
    assert float(driver.ki_per_m[0]) == pytest.approx(0.2, rel=1e-10)
    outcome = run_vehicle(spec, "lqr", resolve_cycle("udds"))
    assert outcome.valid, outcome.problems
    forward, backward = outcome.summary("forward"), outcome.summary("backward")
    # a PI of about the PID's gains (kp 0.61 against 0.5, the same ki): the PID's own gap on UDDS is 0.8 %
    assert forward["net_battery_energy_kwh"] == pytest.approx(backward["net_battery_energy_kwh"], rel=0.02)


def test_an_lqr_config_validates_and_reports(tmp_path):
    text = FOCUS_YAML.read_text()
    start = text.index("driver:")
    end = text.index("\n\n", start) if "\n\n" in text[start:] else len(text)
    block = "driver:\n" + "".join(f"  {k}: {v}\n" for k, v in {**LQR, "feedforward": "false"}.items())
    config = tmp_path / "lqr.yaml"
    config.write_text(text[:start] + block + text[end:])
    result = invoke("run", config, "--cycle", "ece15", "-o", tmp_path / "r")
    assert result.exit_code == 0, result.output
    assert "LQR (Q error 0.25" in (tmp_path / "r" / "report.md").read_text()
