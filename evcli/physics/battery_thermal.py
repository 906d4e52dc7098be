"""The battery's temperature (section ``battery_thermal``): what the pack's heat does to it over a
step, and what its temperature does to the pack.

Kind ``none`` keeps the pack at one temperature with its figures as configured (every config
before this section existed). Kind ``lumped`` is one heat capacity C exchanging heat with the
ambient through a conductance G, heated by its own resistive loss Q = I^2 R (the loss the ledger
books as the battery's):

    C dT/dt = Q - G (T - T_amb)

Q is constant over a step, so the step is integrated exactly (``physics.heat``). Its temperature
scales the pack's internal resistance by a table over temperature and its charge acceptance by a
map over temperature and SOC (linear between their points, held beyond), so a cold pack loses
more and takes less regeneration, and a full one less again.
"""


import numpy as np

from evcli.physics import by_kind, heat, jitable, tables
from evcli.physics.components import InternalResistanceBattery, IsothermalBattery, LumpedThermalBattery

# --- its state: the start, and a step (heat.ThermalState) -----------------------------------------


# initial_state(thermal): the pack's state at the start of a run (either kind's ``start_k``)
initial_state = heat.initial_state


@jitable
def _isothermal_after(t, s, heat_w, time_step_s, step_ambient_k):
    return s


@jitable
def _lumped_after(t, s, heat_w, time_step_s, step_ambient_k):
    """The exact solution of C dT/dt = Q - G (T - T_amb) over a step, Q constant (``physics.heat``)."""
    return heat.state_after(s, heat_w, t.conductance_w_per_k, t.heat_capacity_j_per_k, step_ambient_k, t.ambient_k,
                            time_step_s)  # fmt: skip


# state_after(thermal, state, heat_w, time_step_s, step_ambient_k): the pack's state after a step
# in which it generates heat_w [W], in the step's outside air (the cycle's, or NaN: the conditions')
state_after = by_kind({IsothermalBattery: _isothermal_after, LumpedThermalBattery: _lumped_after})


@jitable
def _isothermal_stored_j(t, start_k, end_k):
    return start_k * 0.0


@jitable
def _lumped_stored_j(t, start_k, end_k):
    return t.heat_capacity_j_per_k * (end_k - start_k)


# heat_stored_j(thermal, start_k, end_k): the heat a step left in the pack, C (T_end - T_start) [J]
# (what it generated and did not give to the ambient; an isothermal pack gives all of it)
heat_stored_j = by_kind({IsothermalBattery: _isothermal_stored_j, LumpedThermalBattery: _lumped_stored_j})


# --- its thermal management: a heater and a chiller -----------------------------------------------

MANAGEMENT_BAND_K = 2.0  # assumed: heater and chiller reach full power 2 K past their set-points (proportional)


@jitable
def _isothermal_management(t, temperature_k):
    zero = temperature_k * 0.0
    return zero, zero


@jitable
def _lumped_management(t, temperature_k):
    """(heat into the pack [W, < 0 cooling], electrical draw [W, >= 0]) of its heater (resistive,
    COP 1) below ``heater_below_k`` and its chiller above ``chiller_above_k``, each proportional
    over MANAGEMENT_BAND_K up to its rating, at a pack temperature."""
    band = 1.0 / MANAGEMENT_BAND_K
    heating_w = t.heater_power_w * np.minimum(np.maximum((t.heater_below_k - temperature_k) * band, 0.0), 1.0)
    chilling_w = t.chiller_power_w * np.minimum(np.maximum((temperature_k - t.chiller_above_k) * band, 0.0), 1.0)
    return heating_w - chilling_w * t.chiller_cop, heating_w + chilling_w


# management_w(thermal, temperature_k): (heat into the pack, electrical draw) of its thermal
# management at the temperature a step starts from, held over the step [W] (none: zeros)
management_w = by_kind({IsothermalBattery: _isothermal_management, LumpedThermalBattery: _lumped_management})


# --- the pack at its temperature ------------------------------------------------------------------


@jitable
def _charge_along_soc(table, row, i, k, u):
    """The charge-acceptance map at its temperature point ``i``, linear between its SOC points
    ``k`` and ``k + 1`` at share ``u``  [-]."""
    return table[row, i, k] + u * (table[row, i, k + 1] - table[row, i, k])


@jitable
def _lumped_factors(t, temperature_k, soc_frac):
    """(resistance factor, charge-acceptance factor) at a temperature and a SOC: the resistance's
    table linear over temperature, the acceptance's map bilinear over temperature and SOC  [-]."""
    i, share = tables.segment(t.temperature_axis_k, t.row, temperature_k)  # one search for both tables
    k, u = tables.segment(t.charge_limit_soc_axis_frac, t.row, soc_frac)
    colder = _charge_along_soc(t.charge_limit_frac, t.row, i, k, u)
    return (
        tables.in_segment(t.resistance_factor, t.row, i, share),
        colder + share * (_charge_along_soc(t.charge_limit_frac, t.row, i + 1, k, u) - colder),
    )


@jitable
def _isothermal_battery(t, b, temperature_k, soc_frac):
    return b


@jitable
def _lumped_battery(t, b, temperature_k, soc_frac):
    """The battery at the pack's temperature: its resistances times the table's factor, eq.
    (15)'s discharge limit with them (V_min (V_oc - V_min) / R scales as 1 / R), its charge
    acceptance times the map's factor at that temperature and SOC."""
    resistance, charge = _lumped_factors(t, temperature_k, soc_frac)
    return InternalResistanceBattery(
        capacity_ah=b.capacity_ah,
        open_circuit_voltage_v=b.open_circuit_voltage_v,
        internal_resistance_ohm=b.internal_resistance_ohm * resistance,
        charge_resistance_ohm=b.charge_resistance_ohm * resistance,
        max_discharge_power_w=b.max_discharge_power_w * (1.0 / resistance),
        max_charge_power_w=b.max_charge_power_w * charge,
        initial_soc_frac=b.initial_soc_frac,
        soc_min_frac=b.soc_min_frac,
        soc_max_frac=b.soc_max_frac,
    )


# at_temperature(thermal, battery, temperature_k, soc_frac): a battery at a SOC (an
# InternalResistanceBattery record, ``battery.at_soc``) as it is at a pack temperature (an
# isothermal pack: as it is)
at_temperature = by_kind({IsothermalBattery: _isothermal_battery, LumpedThermalBattery: _lumped_battery})


# --- the regeneration a cold pack refuses ---------------------------------------------------------


def _isothermal_unlimited(t):
    return None


def _lumped_unlimited(t):
    """The pack with its charge acceptance at its rating at every temperature and SOC (its
    resistance as it is), or None where its map never takes anything from the rating."""
    if np.all(t.charge_limit_frac >= 1.0):
        return None
    return t._replace(charge_limit_frac=np.ones_like(t.charge_limit_frac))


# at_rated_acceptance(thermal): the thermal record whose pack accepts its rated charge power at
# every temperature and SOC, the twin a run is driven again with to learn the regeneration its
# charge-acceptance map refused; None for a kind (or a map) that refuses none (numpy only)
at_rated_acceptance = by_kind({IsothermalBattery: _isothermal_unlimited, LumpedThermalBattery: _lumped_unlimited})
