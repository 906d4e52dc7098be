"""Brakes and regeneration, paper eqs. (2)-(4).

Braking is handled as a force at the wheel (eq. 2, N_f / r_d, summed over the wheels). A braking
demand (negative wheel force) goes first to the motor as regeneration, within the motor's torque
envelope, its low-speed fade and the battery's charge acceptance; the friction brakes take the
rest. Regen efficiency is eta_rb = E_recovered / E_available (eq. 3), with E_available the
integral of the negative wheel power (eq. 4).
"""

import numpy as np

from evcli.physics import jitable


@jitable
def regen_fade_factor(speed_mps, fade_zero_speed_mps, fade_full_speed_mps):
    """Share of the regen limit available at a speed: 0 below the zero speed, 1 above the full
    speed, linear between  [-]."""
    span_mps = np.maximum(fade_full_speed_mps - fade_zero_speed_mps, 1e-9)
    return np.minimum(np.maximum((speed_mps - fade_zero_speed_mps) / span_mps, 0.0), 1.0)


@jitable
def available_braking_power_w(wheel_power_w):
    """The power available for recovery, the integrand of paper eq. (4): the negative part of the
    wheel power, as a value >= 0  [W]."""
    return np.maximum(-wheel_power_w, 0.0)


def regen_efficiency(recovered_energy, available_energy):
    """Regenerative braking efficiency, paper eq. (3): recovered / available, in any one energy
    unit  [-]; NaN (not defined, shown as n/a) where no braking energy was available."""
    recovered, available = np.asarray(recovered_energy, dtype=float), np.asarray(available_energy, dtype=float)
    undefined = np.full(np.broadcast(recovered, available).shape, np.nan)
    return np.divide(recovered, available, out=undefined, where=available > 0)
