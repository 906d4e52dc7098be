"""One heat capacity exchanging heat with the air around it (not in the paper): the pack of
``battery_thermal`` and the cabin of ``cabin`` are each one.

    C dT/dt = Q - G (T - T_amb)

with Q the heat put in (held over a step) and G the conductance to the ambient. Over a step the
solution is exact: T tends to T_eq = T_amb + Q / G by the factor exp(-G dt / C); without exchange
(G = 0) T rises by Q dt / C. So n steps of a constant Q are one step of n dt, to rounding.
"""

from typing import NamedTuple

import numpy as np

from evcli.physics import jitable, select


class ThermalState(NamedTuple):
    """What one heat capacity carries from step to step: its temperature  [K]."""

    temperature_k: float


@jitable
def initial_state(record):
    """The state at the start of a run of a component with a temperature: every such record (the
    pack's, the cabin's, of either kind) holds it as ``start_k``."""
    return ThermalState(record.start_k)


@jitable
def ambient_of_step_k(step_ambient_k, own_ambient_k):
    """The outside air of a step: the cycle's own where it gives one (not NaN), else the
    component's (the conditions')  [K]."""
    return select(step_ambient_k == step_ambient_k, step_ambient_k, own_ambient_k)


@jitable
def state_after(state, heat_w, conductance_w_per_k, heat_capacity_j_per_k, step_ambient_k, own_ambient_k,
                time_step_s):  # fmt: skip
    """The state after a step of a heat capacity with ``heat_w`` [W] put in, exchanging with the
    step's outside air (the cycle's, or NaN: its own, ``own_ambient_k``): :func:`temperature_after_k`."""
    ambient_k = ambient_of_step_k(step_ambient_k, own_ambient_k)
    return ThermalState(temperature_after_k(state.temperature_k, heat_w, conductance_w_per_k, heat_capacity_j_per_k,
                                            ambient_k, time_step_s))  # fmt: skip


@jitable
def temperature_after_k(temperature_k, heat_w, conductance_w_per_k, heat_capacity_j_per_k, ambient_k, time_step_s):
    """The temperature after a step of ``time_step_s`` with the heat ``heat_w`` put in  [K]."""
    exchanging = conductance_w_per_k > 0.0
    decay = np.exp(-conductance_w_per_k * time_step_s * (1.0 / heat_capacity_j_per_k))
    equilibrium_k = ambient_k + heat_w * (1.0 / select(exchanging, conductance_w_per_k, 1.0))
    toward_k = equilibrium_k + (temperature_k - equilibrium_k) * decay
    return select(exchanging, toward_k, temperature_k + heat_w * time_step_s * (1.0 / heat_capacity_j_per_k))
