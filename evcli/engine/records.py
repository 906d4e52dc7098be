"""The shapes that travel through a run: a vehicle's component records, the driver's, the state
carried from step to step, the schedule of one step, and the trace row a step produces.

Each is a NamedTuple. A component record built by ``engine.assembly`` (the one place spec units
become SI) holds a column per field, one value per vehicle: the numpy executor hands it to the
physics as it is, and the compiled executor takes one vehicle's entry of every column
(``engine.lanes``), so numba sees that vehicle's scalars in the same record. The physics reads
fields by name either way, so the same source serves both.
"""

from __future__ import annotations

from typing import NamedTuple

from evcli.physics.powertrain import Flows

# --- the component records: one field per parameter the physics reads, SI units; each field
# holds one value per vehicle ((N,) arrays from assembly), or one vehicle's scalars in a compiled
# loop (``lanes.lane``). A kind of a component has a record of its own.


class Body(NamedTuple):
    mass_kg: float
    equivalent_mass_kg: float  # with the rotating parts, paper eq. (21)


class PhysicalRoadLoad(NamedTuple):  # road_load kind "physical"
    drag_coefficient: float
    frontal_area_m2: float
    rolling_resistance_coefficient: float
    air_density_kg_m3: float


class Wheels(NamedTuple):
    radius_m: float


class FixedRatioTransmission(NamedTuple):  # transmission kind "fixed_ratio"
    gear_ratio: float
    efficiency: float  # [-]


class LossConstantsMotor(NamedTuple):  # motor kind "loss_constants", paper eqs. (6)-(10)
    max_torque_nm: float
    max_power_w: float
    copper_loss_coeff: float  # k_c [W/(N m)^2]
    iron_loss_coeff: float  # k_i [W/(rad/s)]
    windage_loss_coeff: float  # k_w [W/(rad/s)^3]
    constant_loss_w: float
    inverter_efficiency: float  # [-]


class Regen(NamedTuple):
    fade_zero_speed_mps: float
    fade_full_speed_mps: float


class Brakes(NamedTuple):
    max_force_n: float


class InternalResistanceBattery(NamedTuple):  # battery kind "internal_resistance", eqs. (15)-(17)
    capacity_ah: float
    open_circuit_voltage_v: float
    internal_resistance_ohm: float
    max_discharge_power_w: float  # eq. (15)
    max_charge_power_w: float
    initial_soc_frac: float
    soc_min_frac: float
    soc_max_frac: float


class Auxiliaries(NamedTuple):
    power_w: float


class PidDriver(NamedTuple):  # driver kind "pid", paper eq. (1)
    kp_per_mps: float
    ki_per_m: float
    kd_s_per_m: float
    feedforward: float  # 1.0: add the schedule's own demand as a pedal; 0.0: PID alone


class Vehicle(NamedTuple):
    """One record per component (spec section) the physics reads."""

    body: Body
    road_load: PhysicalRoadLoad
    wheels: Wheels
    transmission: FixedRatioTransmission
    motor: LossConstantsMotor
    regen: Regen
    brakes: Brakes
    battery: InternalResistanceBattery
    auxiliaries: Auxiliaries


def vehicle_count(records: tuple) -> int:
    """N, the vehicles of a record (or of a Vehicle of records) of (N,) columns."""
    first = records[0]
    return vehicle_count(first) if isinstance(first, tuple) else len(first)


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
