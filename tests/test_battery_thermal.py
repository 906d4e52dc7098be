"""A battery with a temperature (battery_thermal kind "lumped", physics.battery_thermal): the step's
exact solution of C dT/dt = I^2 R - G (T - T_amb), the pack heated at constant current, the heat
it stores, and what the cold does to it."""

from __future__ import annotations

import re

import numpy as np
import pytest

from evcli.physics import battery_thermal
from evcli.physics.components import LumpedThermalBattery
from evcli.physics.heat import ThermalState
from tests.conftest import BY_SOC, LUMPED_PACK, constant_cycle, hilly_cycle, run_one, variant

C_J_PER_K = 3.0e5
FLAT = {"temperature_c": [-40.0, 60.0], "resistance_scale": [1.0, 1.0], "charge_limit_pct": [100.0, 100.0]}


def _pack(conductance_w_per_k: float, ambient_k: float = 263.15) -> LumpedThermalBattery:
    axis = np.array([[233.15, 333.15]])
    return LumpedThermalBattery(293.15, ambient_k, C_J_PER_K, conductance_w_per_k, axis, np.ones((1, 2)),
                                np.ones((1, 2, 2)), np.array([[0.0, 1.0]]), 0.0, 273.15, 0.0, 273.15, 1.0,
                                0)  # fmt: skip


@pytest.mark.parametrize("conductance_w_per_k", [0.0, 25.0])
def test_a_step_is_the_exact_solution_so_steps_compose(conductance_w_per_k):
    """600 steps of 1 s with a constant heat Q equal the closed form at 600 s: T0 + Q t / C without
    exchange; T_eq + (T0 - T_eq) exp(-G t / C), T_eq = T_amb + Q / G, with it."""
    pack, heat_w = _pack(conductance_w_per_k), 400.0
    state = ThermalState(293.15)
    for _ in range(600):
        state = battery_thermal.state_after(pack, state, heat_w, 1.0, np.nan)  # no ambient of the cycle
    temperature_k = state.temperature_k
    if conductance_w_per_k == 0.0:
        expected_k = 293.15 + heat_w * 600.0 / C_J_PER_K  # +0.8 K
    else:
        equilibrium_k = 263.15 + heat_w / conductance_w_per_k
        expected_k = equilibrium_k + (293.15 - equilibrium_k) * np.exp(-conductance_w_per_k * 600.0 / C_J_PER_K)
    assert temperature_k == pytest.approx(expected_k, rel=1e-12)


@pytest.mark.parametrize("method", ["backward", "forward"])
@pytest.mark.parametrize("conductance_w_per_k", [0.0, 40.0])
def test_a_pack_at_constant_current_heats_as_its_closed_form(focus, method, conductance_w_per_k):
    """The Focus standing for 20 minutes draws its 300 W of auxiliaries at a constant current (one
    V_oc, one R: flat tables), so Q = I^2 R is constant: its pack ends where the closed form says,
    from 20 C in 5 C air, and the heat it stored is C times its rise."""
    pack = {**LUMPED_PACK, **FLAT, "conductance_w_per_k": conductance_w_per_k}
    spec = variant(focus, battery_thermal=pack, conditions={"ambient_c": 5.0, "battery_start_c": 20.0})
    summary, trace = run_one(spec, constant_cycle(0.0, 1200.0), method)
    current_a = trace["battery_current_a"][1:]
    assert np.ptp(current_a) == 0.0 and current_a[0] > 0.0
    heat_w = current_a[0] ** 2 * spec.battery.internal_resistance_ohm  # I^2 R
    t_s = 1200.0
    if conductance_w_per_k == 0.0:
        expected_c = 20.0 + heat_w * t_s / pack["heat_capacity_j_per_k"]
    else:
        equilibrium_c = 5.0 + heat_w / conductance_w_per_k
        decay = np.exp(-conductance_w_per_k * t_s / pack["heat_capacity_j_per_k"])
        expected_c = equilibrium_c + (20.0 - equilibrium_c) * decay
    assert summary["battery_end_c"] == pytest.approx(expected_c, rel=1e-9)
    stored_j = summary["battery_heat_stored_kwh"] * 3.6e6
    assert stored_j == pytest.approx(pack["heat_capacity_j_per_k"] * (expected_c - 20.0), rel=1e-6)


def test_the_heat_of_a_drive_is_stored_or_given_to_the_ambient(focus):
    """Over a hilly drive from -10 C: the pack's resistive loss is what it stored (C times its
    temperature rise, summed step by step) plus what it gave the ambient, to rounding."""
    spec = variant(focus, battery_thermal=LUMPED_PACK, conditions={"ambient_c": -10.0})
    summary, _trace = run_one(spec, hilly_cycle(), "forward")
    rise_k = summary["battery_end_c"] - summary["battery_start_c"]
    assert rise_k > 0.0
    stored_kwh = LUMPED_PACK["heat_capacity_j_per_k"] * rise_k / 3.6e6
    assert summary["battery_heat_stored_kwh"] == pytest.approx(stored_kwh, rel=1e-9)
    assert summary["battery_loss_kwh"] == pytest.approx(
        summary["battery_heat_stored_kwh"] + summary["battery_heat_to_ambient_kwh"], rel=1e-12
    )
    assert abs(summary["ledger_residual_pct"]) < 1e-6  # the electrical ledger still closes


def test_flat_tables_change_no_energy(focus):
    """A lumped pack whose resistance and charge acceptance do not change with its temperature
    gives, number for number, the energy of the isothermal pack: the temperature acts only through
    the tables."""
    lumped = variant(focus, battery_thermal={**LUMPED_PACK, **FLAT}, conditions={"ambient_c": -10.0})
    for method in ("backward", "forward"):
        plain, _ = run_one(focus, hilly_cycle(), method, keep_traces=False)
        thermal, _ = run_one(lumped, hilly_cycle(), method, keep_traces=False)
        assert thermal["net_battery_energy_kwh"] == plain["net_battery_energy_kwh"]
        assert thermal["battery_end_c"] != plain["battery_end_c"]


def test_a_cold_pack_charges_within_its_cold_limit_and_regenerates_less(focus):
    """At -10 C the example pack accepts 10 + (40 - 10) x 10/20 = 25 % of its rated 50 kW: at
    24 m/s down an 8 % descent (about 21 kW to regenerate) no step charges it beyond its limit at
    its temperature then, the limit binds, and it regenerates less than the same pack at 25 C,
    which accepts it all."""
    cold = variant(focus, battery_thermal=LUMPED_PACK, conditions={"ambient_c": -10.0})
    warm = variant(focus, battery_thermal=LUMPED_PACK, conditions={"ambient_c": 25.0})
    rated_w = focus.battery.max_charge_power_kw * 1000.0
    assert LUMPED_PACK["charge_limit_pct"][:2] == [10.0, 40.0]
    descent = constant_cycle(24.0, 300.0, grade_frac=-0.08)
    summary, trace = run_one(cold, descent, "backward")
    start_c = trace["battery_temperature_c"][:-1]  # each step reads its start temperature
    limit_w = rated_w * np.interp(start_c, LUMPED_PACK["temperature_c"], LUMPED_PACK["charge_limit_pct"]) / 100.0
    charging_w = -trace["battery_power_w"][1:]
    assert limit_w[0] == pytest.approx(0.25 * rated_w)
    assert np.all(charging_w <= limit_w * (1.0 + 1e-9))
    assert np.any(charging_w > 0.99 * limit_w)  # the limit binds on the descents
    warm_summary, _ = run_one(warm, descent, "backward", keep_traces=False)
    assert summary["regen_energy_kwh"] < warm_summary["regen_energy_kwh"]


def test_a_charge_limit_over_temperature_and_soc_is_read_bilinearly(focus):
    """With a row per temperature over SOC, each step's acceptance is the map's, linear along the
    SOC in the two rows about the pack's temperature and linear between them (np.interp twice, by
    hand), at the SOC and temperature the step starts from; a pack starting full at -10 C
    regenerates less than one starting at 70 % SOC."""
    pack = {**LUMPED_PACK, **BY_SOC}
    cold = variant(focus, battery_thermal=pack, conditions={"ambient_c": -10.0})
    full = cold.with_values({"battery.initial_soc_pct": 94.0})
    descent = constant_cycle(24.0, 300.0, grade_frac=-0.08)
    summary, trace = run_one(full, descent, "backward")
    start_c, start_soc = trace["battery_temperature_c"][:-1], trace["soc_pct"][:-1]
    rows = np.array(BY_SOC["charge_limit_pct"])
    along_soc = np.array([[np.interp(soc, BY_SOC["charge_limit_soc_pct"], row) for row in rows] for soc in start_soc])
    temperatures_c = LUMPED_PACK["temperature_c"]
    share_pct = np.array([np.interp(t, temperatures_c, by_t) for t, by_t in zip(start_c, along_soc, strict=True)])
    limit_w = focus.battery.max_charge_power_kw * 1000.0 * share_pct / 100.0
    assert share_pct[0] == pytest.approx(25.0 * (1.0 - 0.5 * 14.0 / 20.0))  # -10 C, 94 % SOC: 25 % x 0.65
    charging_w = -trace["battery_power_w"][1:]
    assert np.all(charging_w <= limit_w * (1.0 + 1e-9)) and np.any(charging_w > 0.99 * limit_w)
    lower = cold.with_values({"battery.initial_soc_pct": 70.0})
    lower_summary, _ = run_one(lower, descent, "backward", keep_traces=False)
    assert summary["regen_energy_kwh"] < lower_summary["regen_energy_kwh"]


def test_a_charge_map_needs_its_socs_and_a_value_for_each(focus):
    from evcli.errors import ConfigError
    from evcli.inputs.spec import spec_from_mapping

    data = focus.model_dump()
    for change, says in (
        ({"charge_limit_pct": BY_SOC["charge_limit_pct"]}, "give charge_limit_soc_pct"),
        ({"charge_limit_soc_pct": [0.0, 100.0]}, "needs a row per temperature_c"),
        ({**BY_SOC, "charge_limit_soc_pct": [0.0, 100.0]}, "charge_limit_pct[0] has 3 values; it needs one per"),
        ({**BY_SOC, "charge_limit_soc_pct": [0.0, 90.0, 80.0]}, "charge_limit_soc_pct must rise"),
    ):
        with pytest.raises(ConfigError, match=says.replace("[", r"\[").replace("]", r"\]")):
            spec_from_mapping({**data, "battery_thermal": {**LUMPED_PACK, **change}}, "pack.yaml")


def test_the_air_is_denser_on_a_cold_day_unless_the_config_gives_its_density(focus):
    """A physical road load without an air density takes dry air at the conditions' ambient
    (ideal gas at 101.325 kPa: 1.204 kg/m^3 x 293.15 K / T); one that gives it keeps it."""
    from evcli.inputs.spec import spec_from_mapping

    data = focus.model_dump()
    del data["road_load"]["air_density_kg_m3"]
    for ambient_c, density in ((20.0, 1.204), (-10.0, 1.204 * 293.15 / 263.15), (35.0, 1.204 * 293.15 / 308.15)):
        spec = spec_from_mapping({**data, "conditions": {"ambient_c": ambient_c}}, "cold.yaml")
        assert spec.road_load.air_density_kg_m3 == pytest.approx(density, rel=1e-12)
    given = variant(focus, conditions={"ambient_c": -10.0})
    assert given.road_load.air_density_kg_m3 == focus.road_load.air_density_kg_m3


def test_an_hvac_outside_air_other_than_the_conditions_is_warned_about(focus):
    from evcli.inputs.spec import plausibility_warnings

    cabin = {"ambient_temp_c": -7.0, "cabin_setpoint_c": 21.0, "cabin_heat_loss_w_per_k": 60.0, "solar_gain_w": 0.0,
             "heating_cop": 1.0, "cooling_cop": 2.5, "max_power_w": 5000.0}  # fmt: skip
    apart = variant(focus, hvac=cabin)  # the conditions' default 20 C
    assert any("hvac.ambient_temp_c (-7 C) differs from conditions.ambient_c (20 C)" in w
               for w in plausibility_warnings(apart, "x"))  # fmt: skip
    together = variant(focus, hvac=cabin, conditions={"ambient_c": -7.0})
    assert not any("differs from conditions" in w for w in plausibility_warnings(together, "x"))


def test_a_sweep_over_the_ambient_takes_the_defaults_that_follow_it(focus, tmp_path):
    """A config that leaves the air density and the pack's start temperature to their defaults:
    a sweep over conditions.ambient_c works both out again for each variant, and each variant's
    figures are those of the config with that ambient (with_values), to the table's 10 digits."""
    import evcli

    data = focus.model_dump()
    del data["road_load"]["air_density_kg_m3"]
    del data["conditions"]
    from evcli.inputs.spec import spec_from_mapping

    spec = spec_from_mapping({**data, "battery_thermal": LUMPED_PACK}, "cold.yaml")
    folder = evcli.sweep(spec, "ece15", ["conditions.ambient_c=-20,5,30"], tmp_path / "sweep", method="backward")
    table = evcli.read_sweep(folder)
    for ambient_c, row in zip((-20.0, 5.0, 30.0), table.itertuples(index=False), strict=True):
        single = evcli.simulate(spec.with_values({"conditions.ambient_c": ambient_c}), "ece15", method="backward")
        expected = single.summary("backward")
        swept = dict(zip(table.columns, row, strict=True))
        assert swept["backward.battery_start_c"] == ambient_c
        assert swept["backward.net_battery_energy_kwh"] == pytest.approx(expected["net_battery_energy_kwh"], rel=1e-9)
        assert swept["backward.aero_work_kwh"] == pytest.approx(expected["aero_work_kwh"], rel=1e-9)



def test_a_cycle_that_gives_its_outside_air_sets_the_temperatures_own(focus):
    """A cycle with an ambient_c column at a constant -10 C gives the pack and the cabin the
    temperatures the conditions' -10 C gives them, number for number; one that warms from -10 to
    +10 C over the drive ends with a warmer cabin than the constant -10 C (the heater at its
    rating in both). The air density stays the conditions' (the Focus gives its own)."""
    from dataclasses import replace

    from tests.conftest import LUMPED_CABIN

    spec = variant(focus, battery_thermal=LUMPED_PACK, cabin=LUMPED_CABIN, conditions={"ambient_c": 20.0,
                   "battery_start_c": -10.0, "cabin_start_c": -10.0})  # fmt: skip
    cold = variant(spec, conditions={"ambient_c": -10.0, "battery_start_c": -10.0, "cabin_start_c": -10.0})
    base = hilly_cycle()
    constant = replace(base, ambient_c=np.full_like(base.time_s, -10.0))
    for method in ("backward", "forward"):
        by_cycle, _ = run_one(spec, constant, method)
        by_conditions, _ = run_one(cold, base, method)
        for key in ("battery_end_c", "cabin_end_c", "hvac_energy_kwh", "net_battery_energy_kwh"):
            assert by_cycle[key] == pytest.approx(by_conditions[key], rel=1e-12), (method, key)
    warming = replace(base, ambient_c=np.linspace(-10.0, 10.0, base.time_s.size))
    warmer, _ = run_one(spec, warming, "backward")
    colder, _ = run_one(spec, constant, "backward")
    assert warmer["cabin_end_c"] > colder["cabin_end_c"] and warmer["hvac_energy_kwh"] <= colder["hvac_energy_kwh"]


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_the_regeneration_refused_is_what_a_pack_at_its_rating_would_take(focus, method):
    """The regeneration a cold pack's map refused is the regeneration of the same config with its
    map at 100 % everywhere (a config written so, run on its own) less its own; a pack whose map
    takes nothing from its rating, and the isothermal pack, refuse none."""
    descent = constant_cycle(24.0, 300.0, grade_frac=-0.08)
    cold = variant(focus, battery_thermal=LUMPED_PACK, conditions={"ambient_c": -10.0})
    unlimited = variant(cold, battery_thermal={**LUMPED_PACK, "charge_limit_pct": [100.0] * 4})
    summary, _ = run_one(cold, descent, method, keep_traces=False)
    rated, _ = run_one(unlimited, descent, method, keep_traces=False)
    assert summary["regen_available_kwh"] == rated["regen_energy_kwh"]
    refused_kwh = rated["regen_energy_kwh"] - summary["regen_energy_kwh"]
    assert refused_kwh > 0.0 and summary["regen_refused_kwh"] == refused_kwh
    assert summary["regen_refused_pct"] == pytest.approx(100.0 * refused_kwh / rated["regen_energy_kwh"], rel=1e-12)
    for none_refused in (rated, run_one(focus, descent, method, keep_traces=False)[0]):
        assert none_refused["regen_refused_kwh"] == 0.0 and none_refused["regen_refused_pct"] == 0.0
        assert none_refused["regen_available_kwh"] == none_refused["regen_energy_kwh"]


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_a_pack_heater_at_full_power_warms_the_pack_as_its_closed_form(focus, method):
    """A parked Focus at -10 C with a 2 kW resistive pack heater on below 15 C (full power 2 K
    below): for 10 minutes the pack stays below 13 C, so the heater gives 2 kW throughout and the
    battery a constant 2.3 kW (flat tables: a constant current, so a constant I^2 R); the pack
    follows C dT/dt = 2000 W + I^2 R - G (T - T_amb) to its exact exponential, the heater's
    0.3333 kWh are drawn with the auxiliaries and put into the pack, and the ledger closes."""
    pack = {**LUMPED_PACK, **FLAT, "heater_power_w": 2000.0, "heater_below_c": 15.0}
    spec = variant(focus, battery_thermal=pack, conditions={"ambient_c": -10.0})
    summary, trace = run_one(spec, constant_cycle(0.0, 600.0), method)
    current_a = trace["battery_current_a"][1:]
    assert np.ptp(current_a) == 0.0
    heat_w = 2000.0 + current_a[0] ** 2 * spec.battery.internal_resistance_ohm
    g, c = pack["conductance_w_per_k"], pack["heat_capacity_j_per_k"]
    equilibrium_c = -10.0 + heat_w / g
    expected_c = equilibrium_c + (-10.0 - equilibrium_c) * np.exp(-g * 600.0 / c)
    assert summary["battery_end_c"] == pytest.approx(expected_c, rel=1e-9) and expected_c < 13.0
    assert summary["battery_management_energy_kwh"] == pytest.approx(2000.0 * 600.0 / 3.6e6, rel=1e-12)
    assert summary["battery_management_heat_kwh"] == pytest.approx(2000.0 * 600.0 / 3.6e6, rel=1e-6)
    assert summary["aux_energy_kwh"] == pytest.approx((2000.0 + 300.0) * 600.0 / 3.6e6, rel=1e-12)
    assert abs(summary["ledger_residual_pct"]) < 1e-6


def test_a_pack_chiller_takes_its_cop_times_its_draw(focus):
    """A parked Focus in 40 C air, its pack at 45 C, a 1 kW chiller of COP 2.5 on above 30 C: it
    draws 1 kW throughout (the pack stays above 32 C) and takes 2.5 kW of heat, so the heat into
    the pack from its management is -2.5 x the energy it drew; the pack cools as the exponential
    toward T_amb + (I^2 R - 2500 W) / G."""
    pack = {**LUMPED_PACK, **FLAT, "chiller_power_w": 1000.0, "chiller_above_c": 30.0, "chiller_cop": 2.5}
    spec = variant(focus, battery_thermal=pack, conditions={"ambient_c": 40.0, "battery_start_c": 45.0})
    summary, trace = run_one(spec, constant_cycle(0.0, 600.0), "backward")
    drawn_kwh = 1000.0 * 600.0 / 3.6e6
    assert summary["battery_management_energy_kwh"] == pytest.approx(drawn_kwh, rel=1e-12)
    assert summary["battery_management_heat_kwh"] == pytest.approx(-2.5 * drawn_kwh, rel=1e-6)
    heat_w = trace["battery_current_a"][1] ** 2 * spec.battery.internal_resistance_ohm - 2500.0
    g, c = pack["conductance_w_per_k"], pack["heat_capacity_j_per_k"]
    equilibrium_c = 40.0 + heat_w / g
    expected_c = equilibrium_c + (45.0 - equilibrium_c) * np.exp(-g * 600.0 / c)
    assert summary["battery_end_c"] == pytest.approx(expected_c, rel=1e-9) and expected_c > 32.0


def test_a_heater_or_chiller_needs_its_set_point(focus):
    from evcli.errors import ConfigError
    from evcli.inputs.spec import spec_from_mapping

    data = focus.model_dump()
    for change, says in (
        ({"heater_power_w": 2000.0}, "heater_power_w = 2000 W needs heater_below_c"),
        ({"chiller_power_w": 800.0, "chiller_above_c": 35.0}, "chiller_power_w = 800 W needs chiller_cop"),
        ({"heater_power_w": 2000.0, "heater_below_c": 20.0, "chiller_power_w": 800.0, "chiller_above_c": 15.0,
          "chiller_cop": 2.0}, "chiller_above_c (15 C) must be above heater_below_c (20 C)"),
    ):  # fmt: skip
        with pytest.raises(ConfigError, match=re.escape(says)):
            spec_from_mapping({**data, "battery_thermal": {**LUMPED_PACK, **change}}, "pack.yaml")
