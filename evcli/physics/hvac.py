"""The cabin's heating and cooling as an electrical load that depends on the weather (not in the
paper; the ``hvac`` section of a config).

The cabin is held at its set-point against a steady heat balance: it loses ``UA (T_set - T_amb)``
to the outside air through its shell (Newton's law of cooling, ``UA`` the shell's conductance)
and gains ``Q_solar`` from the sun. What the balance leaves is made up by a heater (a heat
deficit, over its coefficient of performance: 1 for a resistive heater, 2-3 for a heat pump) or
removed by the air conditioning (a surplus, over its COP), up to the system's electrical rating.
So the load is a V over the outside temperature with its point where the sun's gain balances the
shell's loss: the shape measured for BEVs over the seasons, consumption lowest in mild weather
and rising towards both cold and heat (Yuksel and Michalek, "Effects of regional temperature on
electric vehicle efficiency, range, and emissions in the United States", Environ. Sci. Technol.
49 (2015) 3974-3980). Steady state only: the warm-up of a cold cabin is not modelled.
"""

from __future__ import annotations

import numpy as np


def hvac_power_w(
    ambient_c, setpoint_c, heat_loss_w_per_k, solar_gain_w, heating_cop, cooling_cop, max_power_w
):  # fmt: skip
    """Electrical power of the heating and cooling that hold the cabin at ``setpoint_c`` with
    the outside at ``ambient_c``  [W, >= 0]."""
    deficit_w = heat_loss_w_per_k * (setpoint_c - ambient_c) - solar_gain_w  # > 0: heat, < 0: cool
    power_w = np.maximum(deficit_w, 0.0) / heating_cop + np.maximum(-deficit_w, 0.0) / cooling_cop
    return np.minimum(power_w, max_power_w)
