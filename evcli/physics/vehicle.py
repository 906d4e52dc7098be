"""Vehicle parameters as arrays: one entry per vehicle of a batch, all SI."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class VehicleParams:
    """Parameters of N vehicles, each field a float array of shape (N,)  [SI units in the names]."""

    mass_kg: np.ndarray
    equivalent_mass_kg: np.ndarray  # mass plus rotating inertia reflected to the wheel
    drag_coefficient: np.ndarray
    frontal_area_m2: np.ndarray
    rolling_resistance_coefficient: np.ndarray
    air_density_kg_m3: np.ndarray
    wheel_radius_m: np.ndarray
    gear_ratio: np.ndarray
    transmission_efficiency: np.ndarray
    max_torque_nm: np.ndarray
    max_power_w: np.ndarray
    copper_loss_coeff: np.ndarray  # k_c [W/(N m)^2]
    iron_loss_coeff: np.ndarray  # k_i [W/(rad/s)]
    windage_loss_coeff: np.ndarray  # k_w [W/(rad/s)^3]
    constant_loss_w: np.ndarray
    inverter_efficiency: np.ndarray
    regen_fade_zero_speed_mps: np.ndarray
    regen_fade_full_speed_mps: np.ndarray
    max_brake_force_n: np.ndarray
    capacity_ah: np.ndarray
    open_circuit_voltage_v: np.ndarray
    internal_resistance_ohm: np.ndarray
    max_discharge_power_w: np.ndarray  # paper eq. (15)
    max_charge_power_w: np.ndarray
    initial_soc_frac: np.ndarray
    soc_min_frac: np.ndarray
    soc_max_frac: np.ndarray
    aux_power_w: np.ndarray
    kp_per_mps: np.ndarray
    ki_per_m: np.ndarray
    kd_s_per_m: np.ndarray
    feedforward: np.ndarray  # bool

    @property
    def count(self) -> int:
        """Number of vehicles N."""
        return int(self.mass_kg.shape[0])

    def motor_loss_coeffs(self) -> tuple:
        """(k_c, k_i, k_w, C) in the order the motor functions take them."""
        return (self.copper_loss_coeff, self.iron_loss_coeff, self.windage_loss_coeff, self.constant_loss_w)

    def take(self, index) -> VehicleParams:
        """The vehicles at ``index`` (an int array or slice) as a new batch."""
        return VehicleParams(**{f.name: getattr(self, f.name)[index] for f in fields(self)})
