"""The shapes that travel through a run: a vehicle's component records, the driver's, the state
carried from step to step, the schedule of one step, and the trace row a step produces.

A component record is a numpy structured array with one entry per vehicle (built by
``engine.assembly``, the one place spec units become SI). The compiled executor indexes it per
vehicle (numba then sees one vehicle's scalars); the numpy executor hands every field over as one
contiguous array (:func:`as_columns`). The physics reads fields by name either way, so the same
source serves both.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import NamedTuple

import numpy as np

from evcli.physics.powertrain import Flows


class Vehicle(NamedTuple):
    """One record per component (spec section) the physics reads."""

    body: object  # mass_kg, equivalent_mass_kg
    road_load: object  # drag_coefficient, frontal_area_m2, rolling_resistance_coefficient, air_density_kg_m3
    wheels: object  # radius_m
    transmission: object  # gear_ratio, efficiency
    motor: object  # max_torque_nm, max_power_w, copper/iron/windage_loss_coeff, constant_loss_w, inverter_efficiency
    regen: object  # fade_zero_speed_mps, fade_full_speed_mps
    brakes: object  # max_force_n
    battery: object  # capacity_ah, open_circuit_voltage_v, internal_resistance_ohm, max_discharge/charge_power_w, SOCs
    auxiliaries: object  # power_w


class State(NamedTuple):
    """What a vehicle carries from one step to the next  [SI]."""

    speed_mps: float
    acceleration_mps2: float  # of the last step (the forward step predicts its mid-step speed with it)
    distance_m: float
    charge_used_as: float  # charge drawn from the battery since the start, eq. (17)
    soc_frac: float
    pid_integral_m: float
    pid_previous_error_mps: float
    driving: float  # 1.0 while the vehicle drives; 0.0 once its battery reached its SOC floor


class ScheduleStep(NamedTuple):
    """The schedule over one step k (from grid row k to row k + 1)  [s, m/s, m/s^2, -]."""

    end_time_s: float
    start_speed_mps: float  # the target at the start of the step (what the driver sees)
    end_speed_mps: float
    mean_speed_mps: float  # of the schedule over the step
    acceleration_mps2: float
    grade_frac: float  # the schedule's mean grade over the step
    band_low_mps: float  # EPA speed band at the end of the step
    band_high_mps: float


class Row(NamedTuple):
    """One row of a trace: the state at the end of a step and every force and power over it."""

    time_s: float
    target_speed_mps: float
    speed_mps: float
    speed_error_mps: float
    acceleration_mps2: float
    distance_m: float
    grade_pct: float
    pedal_command_frac: float
    accelerator_pos_frac: float
    brake_pos_frac: float
    aero_force_n: float
    rolling_force_n: float
    grade_force_n: float
    inertia_force_n: float
    tractive_force_n: float
    force_shortfall_n: float
    wheel_power_w: float
    motor_speed_rad_s: float
    motor_torque_nm: float
    motor_mech_power_w: float
    motor_elec_power_w: float
    motor_loss_w: float
    inverter_loss_w: float
    transmission_loss_w: float
    friction_brake_power_w: float
    regen_power_w: float
    aux_power_w: float
    battery_current_a: float
    battery_voltage_v: float
    battery_power_w: float
    battery_loss_w: float
    battery_chemical_power_w: float
    soc_pct: float


TRACE_COLUMNS = list(Row._fields)
assert set(Flows._fields) <= set(TRACE_COLUMNS)


def record(**fields) -> np.ndarray:
    """A structured array of N entries from named (N,) columns (every field float64)."""
    columns = {name: np.asarray(values, dtype=float) for name, values in fields.items()}
    count = len(next(iter(columns.values())))
    out = np.empty(count, dtype=[(name, np.float64) for name in columns])
    for name, values in columns.items():
        out[name] = values
    return out


def as_columns(records: np.ndarray) -> SimpleNamespace:
    """A record array's fields as contiguous (N,) arrays, read by attribute (the numpy executor)."""
    return SimpleNamespace(**{name: np.ascontiguousarray(records[name]) for name in records.dtype.names})
