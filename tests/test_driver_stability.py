"""A forward run at a step its driver's closed loop is not stable at is refused, naming the
largest stable step; below it, the forward energy does not depend on the step."""

from __future__ import annotations

import pytest

from evcli.engine.assembly import assemble
from evcli.engine.driver_stability import largest_stable_step_s, pedal_authority_mps2, spectral_radius
from evcli.errors import ConfigError
from evcli.inputs.cycles import resolve_cycle
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, invoke, variant


def test_the_proportional_loop_by_hand(focus):
    """With k_i = k_d = 0 the loop's one eigenvalue is 1 - dt b k_p: stable below dt = 2 / (b k_p),
    b the larger pedal authority (the brake's: 8 m/s^2 x m / m_eq)."""
    p_only = variant(focus, **{"driver.ki_per_m": 0.0, "driver.kd_s_per_m": 0.0})
    vehicle, driver, _ = assemble([p_only])
    drive, brake = (float(b[0]) for b in pedal_authority_mps2(vehicle))
    m_eq = float(vehicle.body.equivalent_mass_kg[0])
    assert brake == pytest.approx(8.0 * focus.body.mass_kg / m_eq)
    assert drive == pytest.approx(250.0 * 7.82 * 0.97 / 0.321 / m_eq)  # T_max G eta / r over m_eq
    expected_s = 2.0 / (max(drive, brake) * 0.5)
    assert float(largest_stable_step_s(vehicle, driver)[0]) == pytest.approx(expected_s, rel=1e-6)
    assert float(spectral_radius(driver, brake, 0.1)[0]) == pytest.approx(abs(1.0 - 0.1 * brake * 0.5))


def test_forward_energy_agrees_at_every_stable_step(focus):
    """The must-show: the Focus's forward UDDS energy at 0.05, 0.1, 0.2 and 0.4 s within 1 % of
    one another (0.405 s is its largest stable step); 0.5 and 1.0 s are refused, naming it."""
    udds = resolve_cycle("udds")
    energy = {}
    for dt in (0.05, 0.1, 0.2, 0.4):
        outcome = run_vehicle(variant(focus, **{"simulation.time_step_s": dt}), "focus", udds, ("forward",))
        energy[dt] = outcome.summary("forward")["net_battery_energy_kwh"]
        assert outcome.valid
    assert max(energy.values()) / min(energy.values()) - 1 < 0.01, energy
    for dt in (0.5, 1.0):
        with pytest.raises(ConfigError, match=r"time_step_s: .* s is beyond the largest step .* \(0\.405 s\)"):
            run_vehicle(variant(focus, **{"simulation.time_step_s": dt}), "focus", udds)


def test_a_backward_run_takes_any_step(focus):
    """The backward method has no driver: a coarse step is fine for it."""
    coarse = variant(focus, **{"simulation.time_step_s": 1.0})
    outcome = run_vehicle(coarse, "focus", resolve_cycle("udds"), ("backward",))
    assert outcome.valid


@pytest.mark.parametrize("command", ["run", "validate"])
def test_the_cli_refuses_an_unstable_step_in_one_line(tmp_path, command):
    config = tmp_path / "coarse.yaml"
    config.write_text(FOCUS_YAML.read_text().replace("time_step_s: 0.1", "time_step_s: 1.0"))
    assert "time_step_s: 1.0" in config.read_text()
    args = [command, config] + (["--cycle", "udds", "-o", tmp_path / "out"] if command == "run" else [])
    result = invoke(*args)
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and "coarse.yaml" in result.stderr and "0.405 s" in result.stderr
    assert not (tmp_path / "out").exists()


def test_a_sweep_lists_its_unstable_variants(tmp_path):
    result = invoke("sweep", FOCUS_YAML, "--cycle", "ece15", "--vary", "simulation.time_step_s=0.1,0.3,0.6",
                    "-o", tmp_path / "s")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "variant 2 is invalid" in result.stderr and "0.405 s" in result.stderr
    rows = (tmp_path / "s" / "sweep.csv").read_text().splitlines()
    assert len(rows) == 4


def test_a_derivative_gain_too_large_for_any_step(focus):
    """k_d b > 2: the error of the step before alone overturns the loop, whatever the step."""
    twitchy = variant(focus, **{"driver.kd_s_per_m": 1.0})
    vehicle, driver, _ = assemble([twitchy])
    assert float(largest_stable_step_s(vehicle, driver)[0]) == 0.0
    with pytest.raises(ConfigError, match="unstable on this vehicle at every step"):
        run_vehicle(twitchy, "focus", resolve_cycle("ece15"))
    brake = float(pedal_authority_mps2(vehicle)[1][0])
    assert brake * twitchy.driver.kd_s_per_m > 2.0  # the premise: k_d b > 2
    assert float(spectral_radius(driver, brake, 1e-3)[0]) > 1.0
