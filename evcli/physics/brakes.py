"""Brakes and regeneration, paper eqs. (2)-(4).

A braking demand (negative wheel force) goes first to the motor as regeneration, within the
motor's torque envelope, its low-speed fade and the battery's charge acceptance; the friction
brakes take the rest. Regen efficiency is eta_rb = E_recovered / E_available (eq. 3), with
E_available the integral of the negative wheel power (eq. 4).
"""

import numpy as np


def friction_brake_force_n(brake_torque_nm, wheel_radius_m):
    """Braking force of a brake torque, paper eq. (2): F = N_f / r_d  [N] (summed over wheels)."""
    return brake_torque_nm / wheel_radius_m


def regen_fade_factor(speed_mps, fade_zero_speed_mps, fade_full_speed_mps):
    """Share of the regen limit available at a speed: 0 below the zero speed, 1 above the full
    speed, linear between  [-]."""
    span_mps = np.maximum(fade_full_speed_mps - fade_zero_speed_mps, 1e-9)
    return np.clip((speed_mps - fade_zero_speed_mps) / span_mps, 0.0, 1.0)


def available_braking_energy_j(wheel_power_w, time_step_s):
    """Energy available for recovery, paper eq. (4): integral of the negative wheel power  [J] (>= 0)."""
    return float(np.sum(np.maximum(-wheel_power_w, 0.0)) * time_step_s)


def regen_efficiency(recovered_energy_j, available_energy_j):
    """Regenerative braking efficiency, paper eq. (3)  [-]; NaN-free: 0 when nothing is available."""
    return recovered_energy_j / available_energy_j if available_energy_j > 0.0 else 0.0
