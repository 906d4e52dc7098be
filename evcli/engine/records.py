"""The shapes that travel through a run: a vehicle (its component records, ``physics.components``),
the driver's record, the state carried from step to step, the schedule of one step, and the trace
row a step produces. Each is a NamedTuple; like the component records, the driver's holds a
column per field (one value per vehicle), or one vehicle's entry in a compiled loop.
"""

from __future__ import annotations

from typing import NamedTuple

from evcli.control.pid import PidState
from evcli.physics.components import (
    Auxiliaries,
    Body,
    Brakes,
    Charger,
    CoastdownRoadLoad,
    FixedRatioTransmission,
    InternalResistanceBattery,
    IsothermalBattery,
    LossConstantsMotor,
    LossMapMotor,
    LumpedCabin,
    LumpedThermalBattery,
    NoCabin,
    PhysicalRoadLoad,
    Regen,
    SocTableBattery,
    Wheels,
)
from evcli.physics.heat import ThermalState
from evcli.physics.powertrain import Flows


class PidDriver(NamedTuple):  # driver kind "pid", paper eq. (1)
    kp_per_mps: float
    ki_per_m: float
    kd_s_per_m: float
    feedforward: float  # 1.0: add the schedule's own demand as a pedal; 0.0: PID alone


class Vehicle(NamedTuple):
    """One record per component (spec section) the physics reads, of the vehicle's kind."""

    body: Body
    road_load: PhysicalRoadLoad | CoastdownRoadLoad
    wheels: Wheels
    transmission: FixedRatioTransmission
    motor: LossConstantsMotor | LossMapMotor
    regen: Regen
    brakes: Brakes
    battery: InternalResistanceBattery | SocTableBattery
    battery_thermal: IsothermalBattery | LumpedThermalBattery
    cabin: NoCabin | LumpedCabin
    auxiliaries: Auxiliaries
    charger: Charger  # not in the drive: what a recharge from the wall costs (summary.py)


def vehicle_count(records: tuple) -> int:
    """N, the vehicles of a record (or of a Vehicle of records) of columns (its first field is a
    column, (N,), in every record)."""
    first = records[0]
    return vehicle_count(first) if isinstance(first, tuple) else len(first)


class State(NamedTuple):
    """What a vehicle carries from one step to the next  [SI]: its motion and charge, and the
    state of each component kind that holds one, of the type its kind declares."""

    speed_mps: float
    acceleration_mps2: float  # of the last step (the forward step predicts its mid-step speed with it)
    distance_m: float
    charge_used_as: float  # charge drawn from the battery since the start, eq. (17)
    soc_frac: float
    driving: float  # 1.0 while the vehicle drives; 0.0 once its battery reached its SOC floor
    driver: PidState  # the driver kind's (control.pid)
    battery_thermal: ThermalState  # the battery_thermal kind's (physics.battery_thermal)
    cabin: ThermalState  # the cabin kind's (physics.cabin)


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
    aux_power_w: float  # the cycle's own auxiliary load over the step, added to the config's
    ambient_k: float  # the cycle's own outside air over the step; NaN: none (the conditions')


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
    battery_temperature_c: float  # at the end of the step
    battery_heat_to_ambient_w: float  # of its loss and its heater's heat, what the pack gave the ambient over the step
    cabin_temperature_c: float  # at the end of the step
    hvac_power_w: float  # the cabin's heating or cooling, drawn with the auxiliaries (in aux_power_w)
    battery_management_power_w: float  # the pack's heater or chiller, drawn likewise (in aux_power_w)


TRACE_COLUMNS = list(Row._fields)
assert set(Flows._fields) <= set(TRACE_COLUMNS)
