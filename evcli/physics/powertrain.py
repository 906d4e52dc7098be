"""The powertrain shared by both engines: how a wheel-force request is met, and what it costs.

``split_wheel_force`` decides, within every limit, the motor torque and the friction-brake force
for a requested wheel force; ``powertrain_flows`` turns those into every power of the chain from
wheel to battery. The backward engine calls them with the cycle's demand, the forward engine with
its driver's pedal; neither has its own copy. Positive = propulsion / discharge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcli.physics import battery, brakes, motor, transmission
from evcli.physics.vehicle import VehicleParams

ROUNDING_REL = 1e-12  # relative differences below this are floating-point rounding


@dataclass(frozen=True)
class ForceSplit:
    """How a wheel-force request is met  [N, N m]."""

    wanted_torque_nm: np.ndarray  # the motor torque the request would take, before any limit
    traction_limit_nm: np.ndarray  # the motoring torque limit at the limit speed
    motor_torque_nm: np.ndarray
    motor_wheel_force_n: np.ndarray  # what the motor puts on the road through the transmission
    friction_brake_force_n: np.ndarray  # >= 0, opposing motion
    shortfall_force_n: np.ndarray  # >= 0: traction requested but not delivered


def traction_torque_limit_nm(speed_mps, vehicle: VehicleParams, can_discharge):
    """Largest motoring torque at a speed: motor envelope (eqs. 9-10) and battery power (eq. 15)  [N m].

    The battery's limit leaves room for the auxiliary load first. ``can_discharge`` (bool) is False
    for a vehicle whose battery has reached its SOC floor: it then delivers no torque.
    """
    speed_rad_s = transmission.motor_speed_rad_s(speed_mps, vehicle.gear_ratio, vehicle.wheel_radius_m)
    limit_nm = motor.torque_limit_nm(speed_rad_s, vehicle.max_torque_nm, vehicle.max_power_w)
    if battery_limits_traction(vehicle, float(np.max(speed_mps))):
        battery_nm = motor.torque_for_electrical_power_nm(
            traction_ac_budget_w(vehicle), speed_rad_s, *vehicle.motor_loss_coeffs()
        )
        limit_nm = np.minimum(limit_nm, battery_nm)  # exact: where the battery does not bind, nothing changes
    return np.where(can_discharge, np.maximum(limit_nm, 0.0), 0.0)


def traction_ac_budget_w(vehicle: VehicleParams):
    """AC power the motor may draw: eq. (15)'s limit less the auxiliaries, through the inverter  [W]."""
    dc_budget_w = np.maximum(vehicle.max_discharge_power_w - vehicle.aux_power_w, 0.0)
    return motor.inverter_ac_power_w(dc_budget_w, vehicle.inverter_efficiency)


def battery_limits_traction(vehicle: VehicleParams, top_speed_mps: float) -> bool:
    """True if, for some vehicle and some speed up to ``top_speed_mps``, the motor at its envelope
    would draw more than the battery may give (eq. 15 less the auxiliaries)."""
    return bool(np.any(battery_limits_traction_each(vehicle, top_speed_mps)))


def battery_limits_traction_each(vehicle: VehicleParams, top_speed_mps: float) -> np.ndarray:
    """Per vehicle, (N,) bool: whether the battery's limit binds somewhere up to ``top_speed_mps``.

    Exact, not sampled: along the envelope the electrical power (eq. 8) rises with speed while the
    torque is limited, and is convex in w where the power is (P_max + k_c P_max^2/w^2 + k_i w +
    k_w w^3 + C), so its largest value is at the base speed or at the top speed.
    """
    top_rad_s = transmission.motor_speed_rad_s(top_speed_mps, vehicle.gear_ratio, vehicle.wheel_radius_m)
    base_rad_s = np.minimum(vehicle.max_power_w / vehicle.max_torque_nm, top_rad_s)
    budget_w = traction_ac_budget_w(vehicle)
    binds = np.zeros(vehicle.count, dtype=bool)
    for speed_rad_s in (base_rad_s, top_rad_s):
        torque_nm = motor.torque_limit_nm(speed_rad_s, vehicle.max_torque_nm, vehicle.max_power_w)
        binds |= motor.electrical_power_w(torque_nm, speed_rad_s, *vehicle.motor_loss_coeffs()) >= budget_w
    return binds


def regen_torque_limit_nm(speed_mps, power_speed_mps, vehicle: VehicleParams, charge_limit_w, aux_w):
    """Largest regenerating torque magnitude  [N m], returned as a value >= 0: the motor envelope x
    low-speed fade at ``speed_mps``, and the battery's charge acceptance ``charge_limit_w`` [W, >= 0]
    at ``power_speed_mps``, the speed at which the step's power is evaluated (the auxiliaries,
    ``aux_w``, are fed first)."""
    speed_rad_s = transmission.motor_speed_rad_s(speed_mps, vehicle.gear_ratio, vehicle.wheel_radius_m)
    envelope_nm = motor.torque_limit_nm(speed_rad_s, vehicle.max_torque_nm, vehicle.max_power_w)
    fade = brakes.regen_fade_factor(speed_mps, vehicle.regen_fade_zero_speed_mps, vehicle.regen_fade_full_speed_mps)
    dc_floor_w = -(charge_limit_w + aux_w)
    ac_floor_w = motor.inverter_ac_power_w(dc_floor_w, vehicle.inverter_efficiency)
    power_rad_s = transmission.motor_speed_rad_s(power_speed_mps, vehicle.gear_ratio, vehicle.wheel_radius_m)
    battery_nm = -motor.torque_for_electrical_power_nm(ac_floor_w, power_rad_s, *vehicle.motor_loss_coeffs())
    return np.maximum(np.minimum(envelope_nm * fade, battery_nm), 0.0)


def split_wheel_force(
    request_n, limit_speed_mps, mean_speed_mps, vehicle: VehicleParams, can_discharge, charge_limit_w
) -> ForceSplit:
    """Meet a wheel-force request: motor first within its limits; friction brakes for the rest of
    a braking request; a traction request beyond the limits is a shortfall  [N].

    ``limit_speed_mps`` is the speed at which the torque limits are read (the forward engine's
    current speed, the backward engine's mean speed over the step); ``mean_speed_mps`` is the speed
    the step is travelled at; ``charge_limit_w`` the charging power the battery accepts [W, >= 0].
    A battery that may not discharge feeds nothing: where regeneration would still draw power
    (losses above the recovered power, at low speed) the motor is off.
    """
    wanted_nm = transmission.motor_torque_from_wheel_force_nm(
        request_n, vehicle.gear_ratio, vehicle.wheel_radius_m, vehicle.transmission_efficiency
    )
    traction_nm = traction_torque_limit_nm(limit_speed_mps, vehicle, can_discharge)
    drive_nm = np.minimum(wanted_nm, traction_nm)
    aux_w = np.where(can_discharge, vehicle.aux_power_w, 0.0)
    regen_limit_nm = regen_torque_limit_nm(limit_speed_mps, mean_speed_mps, vehicle, charge_limit_w, aux_w)
    regen_nm = np.maximum(wanted_nm, -regen_limit_nm)
    torque_nm = np.where(request_n >= 0.0, drive_nm, regen_nm)
    if not np.all(can_discharge):
        speed_rad_s = transmission.motor_speed_rad_s(mean_speed_mps, vehicle.gear_ratio, vehicle.wheel_radius_m)
        drawing = motor.electrical_power_w(torque_nm, speed_rad_s, *vehicle.motor_loss_coeffs()) > 0.0
        torque_nm = np.where(~np.asarray(can_discharge) & drawing, 0.0, torque_nm)
    motor_force_n = transmission.wheel_force_from_motor_torque_n(
        torque_nm, vehicle.gear_ratio, vehicle.wheel_radius_m, vehicle.transmission_efficiency
    )
    friction_n = np.where(request_n < 0.0, np.maximum(motor_force_n - request_n, 0.0), 0.0)
    # a shortfall only where a limit really bound (not where eq. 11 and its inverse differ by an ulp)
    limited = (request_n > 0.0) & (torque_nm < wanted_nm * (1.0 - ROUNDING_REL))
    shortfall_n = np.where(limited, np.maximum(request_n - motor_force_n, 0.0), 0.0)
    return ForceSplit(wanted_nm, traction_nm, torque_nm, motor_force_n, friction_n, shortfall_n)


def powertrain_flows(split: ForceSplit, mean_speed_mps, vehicle: VehicleParams, can_discharge) -> dict[str, np.ndarray]:
    """Every power from wheel to battery for a step travelled at ``mean_speed_mps``  [W, A, V].

    Loss columns are >= 0. Where ``can_discharge`` is False (the battery has reached its SOC floor)
    the auxiliaries are off and so is the inverter unless the motor regenerates: a motor that is
    off freewheels, its spinning losses neglected.
    """
    speed_rad_s = transmission.motor_speed_rad_s(mean_speed_mps, vehicle.gear_ratio, vehicle.wheel_radius_m)
    tractive_force_n = split.motor_wheel_force_n - split.friction_brake_force_n
    mech_w = split.motor_torque_nm * speed_rad_s
    inverter_on = np.asarray(can_discharge) | (split.motor_torque_nm < 0.0)
    motor_loss_w = np.where(
        inverter_on, motor.loss_power_w(split.motor_torque_nm, speed_rad_s, *vehicle.motor_loss_coeffs()), 0.0
    )
    ac_w = mech_w + motor_loss_w
    dc_w = motor.inverter_dc_power_w(ac_w, vehicle.inverter_efficiency)
    aux_w = np.where(can_discharge, vehicle.aux_power_w, 0.0)
    terminal_w = dc_w + aux_w
    current_a = battery.current_a(terminal_w, vehicle.open_circuit_voltage_v, vehicle.internal_resistance_ohm)
    return {
        "tractive_force_n": tractive_force_n,
        "wheel_power_w": tractive_force_n * mean_speed_mps,
        "motor_speed_rad_s": speed_rad_s,
        "motor_torque_nm": split.motor_torque_nm,
        "motor_mech_power_w": mech_w,
        "motor_elec_power_w": ac_w,
        "motor_loss_w": motor_loss_w,
        "inverter_loss_w": dc_w - ac_w,
        "transmission_loss_w": mech_w - split.motor_wheel_force_n * mean_speed_mps,
        "friction_brake_power_w": split.friction_brake_force_n * mean_speed_mps,
        "regen_power_w": np.maximum(-dc_w, 0.0),
        "aux_power_w": aux_w,
        "battery_current_a": current_a,
        "battery_voltage_v": battery.terminal_voltage_v(
            current_a, vehicle.open_circuit_voltage_v, vehicle.internal_resistance_ohm
        ),
        "battery_power_w": terminal_w,
        "battery_loss_w": battery.resistive_loss_w(current_a, vehicle.internal_resistance_ohm),
        "battery_chemical_power_w": current_a * vehicle.open_circuit_voltage_v,
        "force_shortfall_n": split.shortfall_force_n,
    }
