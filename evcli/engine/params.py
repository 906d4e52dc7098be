"""Vehicle specs -> the engines' parameter arrays (the one place spec units become SI)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from evcli import units
from evcli.errors import SimulationError
from evcli.physics import battery
from evcli.physics.road_load import equivalent_mass_kg
from evcli.physics.vehicle import VehicleParams
from evcli.spec import VehicleSpec


def vehicle_params(specs: Sequence[VehicleSpec]) -> VehicleParams:
    """Stack N specs into one batch of parameter arrays of shape (N,)."""
    if not specs:
        raise SimulationError("a batch needs at least one vehicle")

    def col(get) -> np.ndarray:
        return np.array([float(get(s)) for s in specs])

    mass_kg = col(lambda s: s.body.mass_kg)
    radius_m = col(lambda s: s.wheels.radius_m)
    ratio = col(lambda s: s.transmission.gear_ratio)
    voc_v = col(lambda s: s.battery.open_circuit_voltage_v)
    r_ohm = col(lambda s: s.battery.internal_resistance_ohm)
    return VehicleParams(
        mass_kg=mass_kg,
        equivalent_mass_kg=equivalent_mass_kg(
            mass_kg, col(lambda s: s.wheels.inertia_kg_m2), col(lambda s: s.motor.inertia_kg_m2), ratio, radius_m
        ),
        drag_coefficient=col(lambda s: s.road_load.drag_coefficient),
        frontal_area_m2=col(lambda s: s.road_load.frontal_area_m2),
        rolling_resistance_coefficient=col(lambda s: s.road_load.rolling_resistance_coefficient),
        air_density_kg_m3=col(lambda s: s.road_load.air_density_kg_m3),
        wheel_radius_m=radius_m,
        gear_ratio=ratio,
        transmission_efficiency=units.pct_to_frac(col(lambda s: s.transmission.efficiency_pct)),
        max_torque_nm=col(lambda s: s.motor.max_torque_nm),
        max_power_w=col(lambda s: s.motor.max_power_kw) * units.W_PER_KW,
        copper_loss_coeff=col(lambda s: s.motor.copper_loss_coeff_w_per_nm2),
        iron_loss_coeff=col(lambda s: s.motor.iron_loss_coeff_w_per_rad_s),
        windage_loss_coeff=col(lambda s: s.motor.windage_loss_coeff_w_per_rad3_s3),
        constant_loss_w=col(lambda s: s.motor.constant_loss_w),
        inverter_efficiency=units.pct_to_frac(col(lambda s: s.motor.inverter_efficiency_pct)),
        regen_fade_zero_speed_mps=units.kmh_to_mps(col(lambda s: s.regen.fade_zero_speed_kmh)),
        regen_fade_full_speed_mps=units.kmh_to_mps(col(lambda s: s.regen.fade_full_speed_kmh)),
        max_brake_force_n=mass_kg * col(lambda s: s.brakes.max_deceleration_mps2),
        capacity_ah=col(lambda s: s.battery.capacity_kwh) * units.W_PER_KW / voc_v,
        open_circuit_voltage_v=voc_v,
        internal_resistance_ohm=r_ohm,
        max_discharge_power_w=battery.max_discharge_power_w(voc_v, col(lambda s: s.battery.min_voltage_v), r_ohm),
        max_charge_power_w=col(lambda s: s.battery.max_charge_power_kw) * units.W_PER_KW,
        initial_soc_frac=units.pct_to_frac(col(lambda s: s.battery.initial_soc_pct)),
        soc_min_frac=units.pct_to_frac(col(lambda s: s.battery.soc_min_pct)),
        soc_max_frac=units.pct_to_frac(col(lambda s: s.battery.soc_max_pct)),
        aux_power_w=col(lambda s: s.auxiliaries.power_w),
        kp_per_mps=col(lambda s: s.driver.kp_per_mps),
        ki_per_m=col(lambda s: s.driver.ki_per_m),
        kd_s_per_m=col(lambda s: s.driver.kd_s_per_m),
        feedforward=np.array([s.driver.feedforward for s in specs], dtype=bool),
    )


def common_time_step_s(specs: Sequence[VehicleSpec]) -> float:
    """The one time step of a batch; vehicles of one loop must share it."""
    steps = {s.simulation.time_step_s for s in specs}
    if len(steps) != 1:
        raise SimulationError(f"vehicles of one batch must share simulation.time_step_s (got {sorted(steps)})")
    return steps.pop()
