"""A cabin that warms up (cabin kind "lumped", physics.cabin): its cooling with the HVAC off, its
steady state under the proportional controller, which is the steady hvac section's balance,
the HVAC's rating, and the ledger with the HVAC drawn among the auxiliaries."""

from __future__ import annotations

import numpy as np
import pytest

from evcli.physics.hvac import hvac_power_w
from tests.conftest import LUMPED_CABIN, constant_cycle, run_one, variant

STANDING = constant_cycle(0.0, 3600.0)


def test_a_cabin_with_its_hvac_off_cools_with_its_time_constant(focus):
    """With the HVAC's rating a nanowatt, a cabin at 30 C in 0 C air cools as
    T_amb + (T0 - T_amb) exp(-UA t / C): tau = 150 kJ/K / 50 W/K = 3000 s."""
    cabin = {**LUMPED_CABIN, "setpoint_c": 10.0, "max_power_w": 1e-9}
    spec = variant(focus, cabin=cabin, conditions={"ambient_c": 0.0, "cabin_start_c": 30.0})
    summary, trace = run_one(spec, STANDING, "backward")
    t_s = trace["time_s"]
    expected_c = 30.0 * np.exp(-50.0 * t_s / 1.5e5)
    assert np.allclose(trace["cabin_temperature_c"], expected_c, rtol=1e-9, atol=1e-8)
    assert summary["cabin_end_c"] == pytest.approx(30.0 * np.exp(-1.2), rel=1e-9)  # t = 3600 s = 1.2 tau


@pytest.mark.parametrize(("ambient_c", "solar_w"), [(-7.0, 0.0), (35.0, 400.0)])
def test_the_steady_cabin_is_the_steady_hvac_balance(focus, ambient_c, solar_w):
    """After an hour (tau = C / (K + UA) = 143 s) the cabin sits where K (T_set - T) + Q_solar =
    UA (T - T_amb), and draws what the steady hvac section draws to hold the cabin there; the
    offset from the set-point is UA (T_set - T_amb - Q_solar / UA) / (K + UA)."""
    cabin = {**LUMPED_CABIN, "solar_gain_w": solar_w}
    spec = variant(focus, cabin=cabin, conditions={"ambient_c": ambient_c})
    summary, trace = run_one(spec, STANDING, "backward")
    k, ua = cabin["gain_w_per_k"], cabin["heat_loss_w_per_k"]
    steady_c = (k * cabin["setpoint_c"] + solar_w + ua * ambient_c) / (k + ua)
    assert summary["cabin_end_c"] == pytest.approx(steady_c, rel=1e-9)
    steady_draw_w = hvac_power_w(ambient_c, steady_c, ua, solar_w, cabin["heating_cop"], cabin["cooling_cop"],
                                 cabin["max_power_w"])  # fmt: skip
    assert trace["hvac_power_w"][-1] == pytest.approx(float(steady_draw_w), rel=1e-8)


def test_the_hvac_keeps_to_its_rating_and_is_booked_with_the_auxiliaries(focus):
    """From a soaked -20 C cabin the heater asks 41 kW and gives its 5 kW rating; every step's
    draw is within it, is part of the auxiliaries' energy, and the ledger still closes."""
    spec = variant(focus, cabin=LUMPED_CABIN, conditions={"ambient_c": -20.0})
    summary, trace = run_one(spec, constant_cycle(10.0, 900.0), "forward")
    assert trace["hvac_power_w"].max() == pytest.approx(LUMPED_CABIN["max_power_w"], rel=1e-12)
    assert np.all(trace["hvac_power_w"] <= LUMPED_CABIN["max_power_w"] * (1 + 1e-12))
    no_cabin, _ = run_one(focus, constant_cycle(10.0, 900.0), "forward")
    assert summary["aux_energy_kwh"] == pytest.approx(no_cabin["aux_energy_kwh"] + summary["hvac_energy_kwh"], rel=1e-9)
    assert abs(summary["ledger_residual_pct"]) < 1e-6


def test_a_run_with_temperatures_draws_them(focus, tmp_path):
    """A run whose cabin (or pack) has a temperature draws temperatures.png, captioned in its
    report, beside the eight figures of every run."""
    import yaml

    from evcli.outputs.figures import RUN_FIGURES, THERMAL_FIGURES
    from tests.conftest import invoke

    config = tmp_path / "cold.yaml"
    spec = variant(focus, cabin=LUMPED_CABIN, conditions={"ambient_c": -7.0})
    config.write_text(yaml.safe_dump(spec.model_dump(mode="json")))
    assert invoke("run", config, "--cycle", "ece15", "--out", tmp_path / "out", "--plots").exit_code == 0
    assert sorted(p.name for p in (tmp_path / "out").glob("*.png")) == sorted([*RUN_FIGURES, *THERMAL_FIGURES])
    assert f"![{THERMAL_FIGURES['temperatures.png']}](temperatures.png)" in (tmp_path / "out" / "report.md").read_text()


def test_a_heat_pumps_cop_follows_the_outside_air(focus):
    """A heating COP of 2.5 at 0 C rising 0.05 a kelvin is 2.0 at -10 C: that cabin at -10 C gives,
    number for number, what a constant COP of 2.0 gives (the pack, the cabin, the energy), in both
    methods; at -40 C the line would give 0.5, and the heating draws at COP 1 (its floor)."""
    from evcli.engine.assembly import assemble
    from evcli.physics import cabin
    from tests.conftest import hilly_cycle

    pump = {**LUMPED_CABIN, "heating_cop": 2.5, "heating_cop_per_k": 0.05}
    cold = {"ambient_c": -10.0, "cabin_start_c": -10.0}
    by_line = variant(focus, cabin=pump, conditions=cold)
    constant = variant(focus, cabin={**LUMPED_CABIN, "heating_cop": 2.0}, conditions=cold)
    for method in ("backward", "forward"):
        line, _ = run_one(by_line, hilly_cycle(), method, keep_traces=False)
        flat, _ = run_one(constant, hilly_cycle(), method, keep_traces=False)
        for key in ("hvac_energy_kwh", "cabin_end_c", "net_battery_energy_kwh"):
            assert line[key] == pytest.approx(flat[key], rel=1e-12), (method, key)
    record = assemble([variant(focus, cabin=pump, conditions={"ambient_c": -40.0})])[0].cabin
    assert cabin.heating_cop(record, np.array([233.15]))[0] == 1.0
    thermal_w, drawn_w = cabin.hvac_w(record, np.array([253.15]), np.nan)  # 20 C below its 21 C set-point
    assert drawn_w[0] == pytest.approx(thermal_w[0] / 1.0, rel=1e-12) and thermal_w[0] > 0.0
