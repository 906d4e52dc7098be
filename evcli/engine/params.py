"""Vehicle specs -> the engines' parameter arrays (the one place spec units become SI).

The conversion works on *columns*: a mapping from each dotted spec path (as ``evsim validate``
prints it) to an array of N values. A list of specs gives such columns, and so does a sweep
(its base spec broadcast, with the varied paths replaced), without building N spec objects.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from evcli import units
from evcli.errors import SimulationError
from evcli.physics import battery
from evcli.physics.road_load import equivalent_mass_kg
from evcli.physics.vehicle import VehicleParams
from evcli.spec import VehicleSpec, flatten_spec


def spec_columns(specs: Sequence[VehicleSpec]) -> dict[str, np.ndarray]:
    """The dotted-path columns of N specs (numeric and boolean fields)."""
    if not specs:
        raise SimulationError("a batch needs at least one vehicle")
    flat = [flatten_spec(s) for s in specs]
    keys = [k for k, v in flat[0].items() if isinstance(v, bool | int | float)]
    return {k: np.array([f[k] for f in flat]) for k in keys}


def vehicle_params(specs: Sequence[VehicleSpec]) -> VehicleParams:
    """Stack N specs into one batch of parameter arrays of shape (N,)."""
    return params_from_columns(spec_columns(specs))


def params_from_columns(columns: Mapping[str, np.ndarray]) -> VehicleParams:
    """Parameter arrays of shape (N,) from dotted-path columns of N values (spec units)."""

    def col(path: str) -> np.ndarray:
        return np.asarray(columns[path], dtype=float)

    mass_kg = col("body.mass_kg")
    radius_m = col("wheels.radius_m")
    ratio = col("transmission.gear_ratio")
    voc_v = col("battery.open_circuit_voltage_v")
    r_ohm = col("battery.internal_resistance_ohm")
    return VehicleParams(
        mass_kg=mass_kg,
        equivalent_mass_kg=equivalent_mass_kg(
            mass_kg, col("wheels.inertia_kg_m2"), col("motor.inertia_kg_m2"), ratio, radius_m
        ),
        drag_coefficient=col("road_load.drag_coefficient"),
        frontal_area_m2=col("road_load.frontal_area_m2"),
        rolling_resistance_coefficient=col("road_load.rolling_resistance_coefficient"),
        air_density_kg_m3=col("road_load.air_density_kg_m3"),
        wheel_radius_m=radius_m,
        gear_ratio=ratio,
        transmission_efficiency=units.pct_to_frac(col("transmission.efficiency_pct")),
        max_torque_nm=col("motor.max_torque_nm"),
        max_power_w=col("motor.max_power_kw") * units.W_PER_KW,
        copper_loss_coeff=col("motor.copper_loss_coeff_w_per_nm2"),
        iron_loss_coeff=col("motor.iron_loss_coeff_w_per_rad_s"),
        windage_loss_coeff=col("motor.windage_loss_coeff_w_per_rad3_s3"),
        constant_loss_w=col("motor.constant_loss_w"),
        inverter_efficiency=units.pct_to_frac(col("motor.inverter_efficiency_pct")),
        regen_fade_zero_speed_mps=units.kmh_to_mps(col("regen.fade_zero_speed_kmh")),
        regen_fade_full_speed_mps=units.kmh_to_mps(col("regen.fade_full_speed_kmh")),
        max_brake_force_n=mass_kg * col("brakes.max_deceleration_mps2"),
        capacity_ah=col("battery.capacity_kwh") * units.W_PER_KW / voc_v,
        open_circuit_voltage_v=voc_v,
        internal_resistance_ohm=r_ohm,
        max_discharge_power_w=battery.max_discharge_power_w(voc_v, col("battery.min_voltage_v"), r_ohm),
        max_charge_power_w=col("battery.max_charge_power_kw") * units.W_PER_KW,
        initial_soc_frac=units.pct_to_frac(col("battery.initial_soc_pct")),
        soc_min_frac=units.pct_to_frac(col("battery.soc_min_pct")),
        soc_max_frac=units.pct_to_frac(col("battery.soc_max_pct")),
        aux_power_w=col("auxiliaries.power_w"),
        kp_per_mps=col("driver.kp_per_mps"),
        ki_per_m=col("driver.ki_per_m"),
        kd_s_per_m=col("driver.kd_s_per_m"),
        feedforward=np.asarray(columns["driver.feedforward"], dtype=bool),
    )


def common_time_step_s(specs: Sequence[VehicleSpec]) -> float:
    """The one time step of a batch; vehicles of one loop must share it."""
    steps = {s.simulation.time_step_s for s in specs}
    if len(steps) != 1:
        raise SimulationError(f"vehicles of one batch must share simulation.time_step_s (got {sorted(steps)})")
    return steps.pop()
