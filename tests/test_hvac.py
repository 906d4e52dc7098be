"""The cabin's heating and cooling (`hvac`): a steady heat balance, drawn with the auxiliaries."""

from __future__ import annotations

import pytest

from evcli.engine.assembly import assemble
from evcli.inputs.cycles import resolve_cycle
from evcli.physics.hvac import hvac_power_w
from evcli.studies.range import range_test
from tests.conftest import FOCUS_YAML, invoke, run_one

# a compact car's cabin, for the tests: UA 100 W/K, 400 W of sun, a resistive heater, an A/C of COP 2.5
CABIN = {
    "cabin_setpoint_c": 21.0,
    "cabin_heat_loss_w_per_k": 100.0,
    "solar_gain_w": 400.0,
    "heating_cop": 1.0,
    "cooling_cop": 2.5,
    "max_power_w": 6000.0,
}


def with_hvac(spec, ambient_c: float, **changes):
    data = spec.model_dump()
    data["hvac"] = {**CABIN, "ambient_temp_c": ambient_c, **changes}
    return type(spec).model_validate(data)


def test_the_heat_balance_by_hand():
    """-7 C: 100 W/K x 28 K - 400 W = 2,400 W of heat, by a heater of COP 1: 2,400 W. 35 C:
    100 x 14 + 400 = 1,800 W to remove at COP 2.5: 720 W. 17 C: the sun's 400 W balances the
    shell's 4 K x 100 W/K: 0 W. -40 C with a 3 kW heater: 3,000 W, its rating."""
    args = (21.0, 100.0, 400.0, 1.0, 2.5)
    assert hvac_power_w(-7.0, *args, 6000.0) == pytest.approx(2400.0)
    assert hvac_power_w(35.0, *args, 6000.0) == pytest.approx(720.0)
    assert hvac_power_w(17.0, *args, 6000.0) == pytest.approx(0.0)
    assert hvac_power_w(-40.0, *args, 3000.0) == pytest.approx(3000.0)


def test_the_hvac_is_drawn_with_the_auxiliaries(focus):
    """At -7 C the auxiliaries draw the config's constant load plus 2,400 W, in both engines,
    for the whole cycle."""
    spec = with_hvac(focus, -7.0)
    vehicle, _, _ = assemble([spec])
    assert float(vehicle.auxiliaries.power_w[0]) == pytest.approx(focus.auxiliaries.power_w + 2400.0)
    udds = resolve_cycle("udds")
    for method in ("backward", "forward"):
        summary, _ = run_one(spec, udds, method)
        expected_kwh = (focus.auxiliaries.power_w + 2400.0) * udds.duration_s / 3.6e6
        assert summary["aux_energy_kwh"] == pytest.approx(expected_kwh, rel=1e-9), method


def test_winter_and_summer_ranges_are_shorter_than_the_mild_days(focus):
    """The V of the load over the outside temperature: the range is longest where the sun's
    gain balances the shell's loss (17 C here), shorter in the cold and in the heat."""
    udds = [resolve_cycle("udds")]
    ranges = {
        t: range_test(with_hvac(focus, t), "focus", udds, methods=("backward",)).engines["backward"].range_km
        for t in (-7.0, 17.0, 35.0)
    }
    assert ranges[-7.0] < ranges[35.0] < ranges[17.0]


def test_a_sweep_over_the_outside_temperature(tmp_path, focus):
    config = tmp_path / "winter.yaml"
    config.write_text(
        FOCUS_YAML.read_text()
        + "hvac:\n"
        + "".join(f"  {k}: {v}\n" for k, v in {**CABIN, "ambient_temp_c": -7.0}.items())
    )
    vary = ["--vary", "hvac.ambient_temp_c=-20,0,20"]
    result = invoke("sweep", config, "--cycle", "udds", "--method", "backward", *vary, "-o", tmp_path / "s")
    assert result.exit_code == 0, result.output
    text = (tmp_path / "s" / "sweep.csv").read_text()
    assert text.count("\n") == 4  # a header and three variants
