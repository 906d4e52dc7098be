"""The component records: the parameters the physics reads, one NamedTuple per component kind,
a field per parameter, SI units.

A record built by ``engine.assembly`` (the one place spec units become SI) holds a column per
field, one value per vehicle; the compiled executor reads one vehicle's entry of every column
(``engine.lanes``). The physics reads fields by name either way, so one source serves both. A
field may also be a table (a curve, a map): every vehicle's table stacked, (N, ...), read
through the record's ``row`` (``physics.tables``). A question a component of several kinds
answers dispatches on the record's class (``physics.by_kind``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Body(NamedTuple):
    mass_kg: float
    equivalent_mass_kg: float  # with the rotating parts, paper eq. (21)


class Charger(NamedTuple):  # charger kinds "constant" and "power_table", at its charging power
    efficiency: float  # wall to battery [-]; NaN where the config gives no charger


class PhysicalRoadLoad(NamedTuple):  # road_load kind "physical"
    drag_coefficient: float
    frontal_area_m2: float
    rolling_resistance_coefficient: float
    air_density_kg_m3: float


class CoastdownRoadLoad(NamedTuple):  # road_load kind "coastdown": F = A + B v + C v^2
    a_n: float
    b_n_per_mps: float
    c_n_per_mps2: float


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
    drive_on_loss_w: float  # drawn at the DC side while the drive is energised, moving or not


class LossMapMotor(NamedTuple):  # motor kind "loss_map": the loss measured over speed x torque
    inverter_efficiency: float  # [-]
    speed_axis_rad_s: np.ndarray  # (N, speeds), ascending from 0; the last is the motor's top speed
    max_torque_curve_nm: np.ndarray  # (N, speeds): the torque envelope at each speed of the axis
    torque_axis_nm: np.ndarray  # (N, torques), ascending from 0: torque magnitudes
    loss_map_w: np.ndarray  # (N, speeds, torques): the motor's loss motoring, at torque magnitudes
    generating_loss_map_w: np.ndarray  # (N, speeds, torques): generating (the motoring map if none given)
    row: int  # this vehicle's row of the tables (physics.tables)
    drive_on_loss_w: float  # drawn at the DC side while the drive is energised, moving or not


class Regen(NamedTuple):
    fade_zero_speed_mps: float
    fade_full_speed_mps: float


class Brakes(NamedTuple):
    max_force_n: float


class InternalResistanceBattery(NamedTuple):  # battery kind "internal_resistance", eqs. (15)-(17)
    capacity_ah: float
    open_circuit_voltage_v: float
    internal_resistance_ohm: float  # discharging
    charge_resistance_ohm: float  # charging (the same, for this kind)
    max_discharge_power_w: float  # eq. (15)
    max_charge_power_w: float
    initial_soc_frac: float
    soc_min_frac: float
    soc_max_frac: float


class SocTableBattery(NamedTuple):  # battery kind "soc_table": eqs. (15)-(17) at each step's SOC
    capacity_ah: float
    soc_axis_frac: np.ndarray  # (N, points), 0 to 1
    open_circuit_voltage_curve_v: np.ndarray  # (N, points)
    discharge_resistance_curve_ohm: np.ndarray  # (N, points)
    charge_resistance_curve_ohm: np.ndarray  # (N, points)
    min_voltage_v: float  # eq. (15)
    max_charge_power_w: float
    initial_soc_frac: float
    soc_min_frac: float
    soc_max_frac: float
    row: int  # this vehicle's row of the tables (physics.tables)


class Auxiliaries(NamedTuple):
    power_w: float


class IsothermalBattery(NamedTuple):  # battery_thermal kind "none": the pack as configured, at one temperature
    start_k: float  # the pack's temperature (held); its figures are taken as they are at it


class LumpedThermalBattery(NamedTuple):  # battery_thermal kind "lumped": one heat capacity, one conductance
    start_k: float  # the pack's temperature at the start
    ambient_k: float  # the air it exchanges heat with
    heat_capacity_j_per_k: float  # m c of the pack
    conductance_w_per_k: float  # to the ambient (0: no exchange)
    temperature_axis_k: np.ndarray  # (N, points), ascending: the tables' temperatures
    resistance_factor: np.ndarray  # (N, points): the pack's resistance over the configured one [-]
    charge_limit_frac: np.ndarray  # (N, points, SOCs): the charge acceptance over the configured one [-]
    charge_limit_soc_axis_frac: np.ndarray  # (N, SOCs), ascending: the SOCs of charge_limit_frac's columns
    heater_power_w: float  # the pack heater's rating (resistive: its heat is its draw); 0: none
    heater_below_k: float  # it heats below this temperature
    chiller_power_w: float  # the chiller's electrical rating; 0: none
    chiller_above_k: float  # it cools above this temperature
    chiller_cop: float  # heat taken from the pack per watt drawn
    row: int  # this vehicle's row of the tables (physics.tables)


class NoCabin(NamedTuple):  # cabin kind "none": no cabin model (a steady hvac load, if any, is the auxiliaries')
    start_k: float  # the cabin's temperature, held (the conditions' start)


class LumpedCabin(NamedTuple):  # cabin kind "lumped": one heat capacity, held toward a set-point
    start_k: float
    ambient_k: float
    heat_capacity_j_per_k: float  # the cabin air and interior
    heat_loss_w_per_k: float  # UA of the shell and the ventilation, to the outside
    solar_gain_w: float
    setpoint_k: float
    gain_w_per_k: float  # the controller's: heat asked per kelvin below the set-point
    heating_cop: float  # at 0 C outside
    heating_cop_per_k: float  # its rise per kelvin of outside air (0: the same in any weather)
    cooling_cop: float
    max_power_w: float  # the heating's and cooling's electrical rating
