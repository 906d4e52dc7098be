"""The powertrain shared by both methods: the limits of a vehicle at a speed, how a wheel-force
request is met, and what it costs from wheel to battery.

These functions take a vehicle's component records (``engine.records.Vehicle``: one value per
vehicle in numpy, one vehicle's scalars in a compiled loop) and call the component equations of
this package; the step rules of ``engine.step`` call them and nothing else. Positive =
propulsion / discharge.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from evcli.physics import battery, brakes, by_kind, jitable, loss_map_motor, motor, select, transmission
from evcli.physics.components import CoastdownRoadLoad, LossConstantsMotor, LossMapMotor, PhysicalRoadLoad

ROUNDING_REL = 1e-12  # relative differences below this are floating-point rounding


class ForceSplit(NamedTuple):
    """How a wheel-force request is met  [N, N m]."""

    wanted_torque_nm: float  # the motor torque the request would take, before any limit
    traction_limit_nm: float  # the motoring torque limit at the limit speed
    motor_torque_nm: float
    motor_wheel_force_n: float  # what the motor puts on the road through the transmission
    friction_brake_force_n: float  # >= 0, opposing motion
    shortfall_force_n: float  # >= 0: traction requested but not delivered


class Flows(NamedTuple):
    """Every power of the chain over a step  [W, A, V, N, rad/s, N m]; losses >= 0."""

    tractive_force_n: float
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
    force_shortfall_n: float


# --- the motor as a component: three questions, each answered by the motor's kind --------------


@jitable
def motor_speed_rad_s(vehicle, speed_mps):
    """Motor speed at a vehicle speed, eq. (13)  [rad/s]."""
    return transmission.motor_speed_rad_s(speed_mps, vehicle.transmission.gear_ratio, vehicle.wheels.radius_m)


@jitable
def _loss_constants_torque_limit_nm(m, speed_rad_s):
    return motor.torque_limit_nm(speed_rad_s, m.max_torque_nm, m.max_power_w)


@jitable
def _loss_constants_loss_w(m, torque_nm, speed_rad_s):
    return motor.loss_power_w(
        torque_nm, speed_rad_s, m.copper_loss_coeff, m.iron_loss_coeff, m.windage_loss_coeff, m.constant_loss_w
    )


@jitable
def _loss_constants_torque_for_power_nm(m, electrical_power_w, speed_rad_s):
    return motor.torque_for_electrical_power_nm(
        electrical_power_w,
        speed_rad_s,
        m.copper_loss_coeff,
        m.iron_loss_coeff,
        m.windage_loss_coeff,
        m.constant_loss_w,
    )


# motor_torque_limit_nm(m, speed_rad_s): the torque envelope at a speed (eqs. 9-10)  [N m]
motor_torque_limit_nm = by_kind(
    {LossConstantsMotor: _loss_constants_torque_limit_nm, LossMapMotor: loss_map_motor.torque_limit_nm}
)
# motor_loss_w(m, torque_nm, speed_rad_s): the loss at an operating point (eq. 7)  [W]
motor_loss_w = by_kind({LossConstantsMotor: _loss_constants_loss_w, LossMapMotor: loss_map_motor.loss_w})
# motor_torque_for_power_nm(m, electrical_power_w, speed_rad_s): eq. (8) inverted  [N m]
motor_torque_for_power_nm = by_kind(
    {
        LossConstantsMotor: _loss_constants_torque_for_power_nm,
        LossMapMotor: loss_map_motor.torque_for_electrical_power_nm,
    }
)


# --- the motor in the vehicle: what of its loss a coast-down road load already carries ----------


@jitable
def _no_spin_loss_w(road_load, m, speed_rad_s):
    return 0.0


@jitable
def _spin_loss_w(road_load, m, speed_rad_s):
    return motor_loss_w(m, 0.0 * speed_rad_s, speed_rad_s)


# spin_loss_in_road_load_w(road_load, m, speed_rad_s): the motor's loss at zero torque that the
# road load already holds  [W]. A coast-down road load is measured with the drivetrain turning:
# its B and C terms carry the motor's loss at zero torque (and the gears' drag, which the
# fixed-ratio transmission does not charge: its loss is a share of the torque), so the battery
# pays only the motor's loss above it
spin_loss_in_road_load_w = by_kind({PhysicalRoadLoad: _no_spin_loss_w, CoastdownRoadLoad: _spin_loss_w})


@jitable
def drivetrain_motor_loss_w(vehicle, torque_nm, speed_rad_s):
    """The motor's loss the battery pays at an operating point: its loss less what the road load
    already holds (>= 0)  [W]."""
    spin_w = spin_loss_in_road_load_w(vehicle.road_load, vehicle.motor, speed_rad_s)
    return np.maximum(motor_loss_w(vehicle.motor, torque_nm, speed_rad_s) - spin_w, 0.0)


@jitable
def drivetrain_torque_for_power_nm(vehicle, electrical_power_w, speed_rad_s):
    """The torque at which the motor draws an electrical (AC) power, with the loss of
    :func:`drivetrain_motor_loss_w`: eq. (8) inverted at that power plus what the road load holds  [N m]."""
    spin_w = spin_loss_in_road_load_w(vehicle.road_load, vehicle.motor, speed_rad_s)
    return motor_torque_for_power_nm(vehicle.motor, electrical_power_w + spin_w, speed_rad_s)


# --- limits ---------------------------------------------------------------------------------------


@jitable
def dc_loads_w(vehicle):
    """What the battery feeds besides the motor's AC side: the auxiliaries and the drive-on loss
    (the inverter's and its electronics' standby, drawn moving or not)  [W]."""
    return vehicle.auxiliaries.power_w + vehicle.motor.drive_on_loss_w


@jitable
def traction_ac_budget_w(vehicle):
    """AC power the motor may draw: eq. (15)'s limit less the DC loads, through the inverter  [W]."""
    dc_budget_w = np.maximum(vehicle.battery.max_discharge_power_w - dc_loads_w(vehicle), 0.0)
    return motor.inverter_ac_power_w(dc_budget_w, vehicle.motor.inverter_efficiency)


@jitable
def traction_torque_limit_nm(vehicle, speed_mps):
    """Largest motoring torque at a speed: motor envelope (eqs. 9-10) and battery power (eq. 15,
    the DC loads fed first)  [N m, >= 0]."""
    speed_rad_s = motor_speed_rad_s(vehicle, speed_mps)
    envelope_nm = motor_torque_limit_nm(vehicle.motor, speed_rad_s)
    battery_nm = drivetrain_torque_for_power_nm(vehicle, traction_ac_budget_w(vehicle), speed_rad_s)
    return np.maximum(np.minimum(envelope_nm, battery_nm), 0.0)


@jitable
def regen_torque_limit_nm(vehicle, speed_mps, power_speed_mps, charge_limit_w):
    """Largest regenerating torque magnitude  [N m, >= 0]: the motor envelope x low-speed fade at
    ``speed_mps``, and the battery's charge acceptance ``charge_limit_w`` [W, >= 0] at
    ``power_speed_mps``, the speed at which the step's power is evaluated (the auxiliaries are
    fed first)."""
    envelope_nm = motor_torque_limit_nm(vehicle.motor, motor_speed_rad_s(vehicle, speed_mps))
    fade = brakes.regen_fade_factor(speed_mps, vehicle.regen.fade_zero_speed_mps, vehicle.regen.fade_full_speed_mps)
    dc_floor_w = -(charge_limit_w + dc_loads_w(vehicle))
    ac_floor_w = motor.inverter_ac_power_w(dc_floor_w, vehicle.motor.inverter_efficiency)
    battery_nm = -drivetrain_torque_for_power_nm(vehicle, ac_floor_w, motor_speed_rad_s(vehicle, power_speed_mps))
    return np.maximum(np.minimum(envelope_nm * fade, battery_nm), 0.0)


@jitable
def torque_limits_nm(vehicle, limit_speed_mps, power_speed_mps, charge_limit_w):
    """(traction, regen) torque limits  [N m, >= 0], both read at ``limit_speed_mps``, the
    regenerating battery power at ``power_speed_mps``, as :func:`split_wheel_force` takes them."""
    traction_nm = traction_torque_limit_nm(vehicle, limit_speed_mps)
    return traction_nm, regen_torque_limit_nm(vehicle, limit_speed_mps, power_speed_mps, charge_limit_w)


# --- the force split and the flows ----------------------------------------------------------------


@jitable(inline="always")
def split_wheel_force(vehicle, request_n, traction_limit_nm, regen_limit_nm):
    """Meet a wheel-force request: motor first within its limits (``traction_limit_nm`` and
    ``regen_limit_nm``, both >= 0: :func:`traction_torque_limit_nm`, :func:`regen_torque_limit_nm`);
    friction brakes for the rest of a braking request; a traction request beyond the limits is a
    shortfall  [N]."""
    t = vehicle.transmission
    radius_m = vehicle.wheels.radius_m
    wanted_nm = transmission.motor_torque_from_wheel_force_nm(request_n, t.gear_ratio, radius_m, t.efficiency)
    torque_nm = select(
        request_n >= 0.0, np.minimum(wanted_nm, traction_limit_nm), np.maximum(wanted_nm, -regen_limit_nm)
    )
    motor_force_n = transmission.wheel_force_from_motor_torque_n(torque_nm, t.gear_ratio, radius_m, t.efficiency)
    friction_n = select(request_n < 0.0, np.maximum(motor_force_n - request_n, 0.0), 0.0)
    # a shortfall only where a limit really bound (not where eq. 11 and its inverse differ by an ulp)
    limited = (request_n > 0.0) & (torque_nm < wanted_nm * (1.0 - ROUNDING_REL))
    shortfall_n = select(limited, np.maximum(request_n - motor_force_n, 0.0), 0.0)
    return ForceSplit(wanted_nm, traction_limit_nm, torque_nm, motor_force_n, friction_n, shortfall_n)


@jitable
def powertrain_flows(vehicle, split, mean_speed_mps):
    """Every power from wheel to battery for a step travelled at ``mean_speed_mps``  [W, A, V]."""
    b = vehicle.battery
    speed_rad_s = motor_speed_rad_s(vehicle, mean_speed_mps)
    tractive_force_n = split.motor_wheel_force_n - split.friction_brake_force_n
    mech_w = split.motor_torque_nm * speed_rad_s
    loss_w = drivetrain_motor_loss_w(vehicle, split.motor_torque_nm, speed_rad_s)
    ac_w = motor.electrical_power_w(split.motor_torque_nm, speed_rad_s, loss_w)
    dc_w = motor.inverter_dc_power_w(ac_w, vehicle.motor.inverter_efficiency)
    aux_w = vehicle.auxiliaries.power_w
    drive_on_w = vehicle.motor.drive_on_loss_w
    terminal_w = dc_w + drive_on_w + aux_w
    resistance_ohm = select(terminal_w >= 0.0, b.internal_resistance_ohm, b.charge_resistance_ohm)
    current_a = battery.current_a(terminal_w, b.open_circuit_voltage_v, resistance_ohm)
    return Flows(
        tractive_force_n=tractive_force_n,
        wheel_power_w=tractive_force_n * mean_speed_mps,
        motor_speed_rad_s=speed_rad_s,
        motor_torque_nm=split.motor_torque_nm,
        motor_mech_power_w=mech_w,
        motor_elec_power_w=ac_w,
        motor_loss_w=loss_w,
        inverter_loss_w=dc_w - ac_w + drive_on_w,  # the drive-on loss booked with the inverter's
        transmission_loss_w=mech_w - split.motor_wheel_force_n * mean_speed_mps,
        friction_brake_power_w=split.friction_brake_force_n * mean_speed_mps,
        regen_power_w=np.maximum(-dc_w, 0.0),
        aux_power_w=aux_w,
        battery_current_a=current_a,
        battery_voltage_v=battery.terminal_voltage_v(current_a, b.open_circuit_voltage_v, resistance_ohm),
        battery_power_w=terminal_w,
        battery_loss_w=battery.resistive_loss_w(current_a, resistance_ohm),
        battery_chemical_power_w=current_a * b.open_circuit_voltage_v,
        force_shortfall_n=split.shortfall_force_n,
    )


@jitable
def equivalent_pedal_frac(vehicle, request_n, wanted_torque_nm, traction_limit_nm):
    """The pedal a request amounts to: torque asked over the traction limit when driving, force
    asked over the full-brake force when braking, clipped to [-1, 1]  [-]."""
    drive = select(traction_limit_nm > 0.0, wanted_torque_nm / np.maximum(traction_limit_nm, 1e-12), 1.0)
    pedal = select(request_n > 0.0, drive, request_n / vehicle.brakes.max_force_n)
    return np.minimum(np.maximum(pedal, -1.0), 1.0)
