"""The cabin's temperature (section ``cabin``; not in the paper): a cabin that warms up.

Kind ``lumped`` is one heat capacity C (the air and the interior) losing heat to the outside
through the shell and the ventilation (UA) and gaining the sun's Q_solar, heated or cooled by the
HVAC's thermal power P (``physics.heat``):

    C dT/dt = P + Q_solar - UA (T - T_amb)

The heating's COP may follow the outside air (a heat pump's falls in the cold): ``heating_cop`` at
0 C, ``heating_cop_per_k`` a kelvin, never below 1 (:func:`heating_cop`). The controller is
proportional, with the power limit: it asks P = K (T_set - T) (heat below the
set-point, cooling above), which the HVAC delivers up to its electrical rating, drawing
P / COP_heating or -P / COP_cooling from the battery, a load with the auxiliaries. P is read at
the temperature a step starts from and held over it. A proportional controller settles where
K (T_set - T) + Q_solar = UA (T - T_amb), short of the set-point by
(UA (T_set - T_amb) - Q_solar) / (K + UA); the steady ``hvac`` section's load is this cabin's
draw held at its set-point (K without bound). Kind ``none`` models no cabin.
"""

import numpy as np

from evcli import units
from evcli.physics import by_kind, heat, jitable
from evcli.physics.components import LumpedCabin, NoCabin

# initial_state(cabin): the cabin's state at the start of a run (either kind's ``start_k``)
initial_state = heat.initial_state


MIN_HEATING_COP = 1.0  # a heat pump below this in the cold heats by its backup resistance instead


@jitable
def _none_hvac(c, temperature_k, step_ambient_k):
    zero = temperature_k * 0.0
    return zero, zero


@jitable
def heating_cop(c, ambient_k):
    """The heating's COP in outside air at ``ambient_k``: ``heating_cop`` at 0 C, rising (or, in
    the cold, falling) by ``heating_cop_per_k`` a kelvin, a heat pump's data fitted by a line; never
    below MIN_HEATING_COP  [-]."""
    return np.maximum(c.heating_cop + c.heating_cop_per_k * (ambient_k - units.ZERO_CELSIUS_K), MIN_HEATING_COP)


@jitable
def _lumped_hvac(c, temperature_k, step_ambient_k):
    """(thermal power into the cabin [W, < 0 cooling], electrical draw [W, >= 0]) of the
    proportional controller at a cabin temperature, within the electrical rating, the heating's
    COP that of the step's outside air."""
    cop = heating_cop(c, heat.ambient_of_step_k(step_ambient_k, c.ambient_k))
    asked_w = c.gain_w_per_k * (c.setpoint_k - temperature_k)
    heating_w = np.minimum(np.maximum(asked_w, 0.0), c.max_power_w * cop)
    cooling_w = np.minimum(np.maximum(-asked_w, 0.0), c.max_power_w * c.cooling_cop)
    electrical_w = heating_w * (1.0 / cop) + cooling_w * (1.0 / c.cooling_cop)
    return heating_w - cooling_w, electrical_w


# hvac_w(cabin, temperature_k, step_ambient_k): (thermal power into the cabin, electrical draw) at
# a cabin temperature, in the step's outside air (the cycle's, or NaN: the conditions') [W]
hvac_w = by_kind({NoCabin: _none_hvac, LumpedCabin: _lumped_hvac})


@jitable
def _none_after(c, s, thermal_w, time_step_s, step_ambient_k):
    return s


@jitable
def _lumped_after(c, s, thermal_w, time_step_s, step_ambient_k):
    """C dT/dt = P + Q_solar - UA (T - T_amb) over a step, P held (``physics.heat``)."""
    return heat.state_after(s, thermal_w + c.solar_gain_w, c.heat_loss_w_per_k, c.heat_capacity_j_per_k,
                            step_ambient_k, c.ambient_k, time_step_s)  # fmt: skip


# state_after(cabin, state, thermal_w, time_step_s, step_ambient_k): the cabin's state after a step
# with the HVAC's thermal power held at thermal_w, in the step's outside air (heat.ThermalState)
state_after = by_kind({NoCabin: _none_after, LumpedCabin: _lumped_after})
