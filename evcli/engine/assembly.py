"""Vehicle specs -> component records: the one place spec units become SI, and the one place
that knows the spec classes.

Assembly works on *columns*: a mapping from each dotted spec path (as ``evsim validate`` prints
it) to N values. A list of specs gives such columns, and so does a sweep (its base spec
broadcast, with the varied paths replaced), without building N spec objects. Each component
kind has one assembly case in ``ASSEMBLY``: it reads its section's columns and returns the
record the physics of that kind reads (its NamedTuple in ``records``, a column a field).
Vehicles of one batch share their kinds (:func:`kind_groups` splits a list of specs that do not).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from evcli import units
from evcli.control.lqr import speed_loop_gains
from evcli.engine.driver_stability import pedal_authority_mps2
from evcli.engine.records import PidDriver, Vehicle
from evcli.errors import SimulationError
from evcli.inputs.spec import KIND_SECTIONS, VehicleSpec, flatten_spec
from evcli.physics import battery, fastsim_curve, hvac, rated_motor, tables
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
from evcli.physics.road_load import equivalent_mass_kg

Columns = Mapping[str, np.ndarray]


def spec_columns(specs: Sequence[VehicleSpec]) -> dict[str, np.ndarray]:
    """The dotted-path columns of N specs: numeric and boolean fields (N,), and tables (a curve or
    a map: (N, points...), the specs' tables of one shape: :func:`kind_groups`)."""
    if not specs:
        raise SimulationError("a batch needs at least one vehicle")
    flat = [flatten_spec(s) for s in specs]
    keys = [k for k, v in flat[0].items() if isinstance(v, bool | int | float | list)]
    return {k: np.array([f[k] for f in flat]) for k in keys}


def is_table(column: np.ndarray) -> bool:
    """Whether a column of :func:`spec_columns` is a table (one curve or map per vehicle)."""
    return column.ndim > 1


def _layout(spec: VehicleSpec) -> tuple:
    """The fields a spec gives (optional ones may be left out) and the shapes of its tables:
    vehicles of one batch share them."""
    return tuple((path, np.shape(value)) for path, value in flatten_spec(spec).items())


def spec_kinds(spec: VehicleSpec) -> dict[str, str]:
    """The kind of each component that has kinds, by section."""
    return {section: getattr(spec, section).kind for section in KIND_SECTIONS if getattr(spec, section) is not None}


def kind_groups(specs: Sequence[VehicleSpec]) -> list[np.ndarray]:
    """Indices of the specs that share all their kinds, the fields they leave out, the shapes of
    their tables and their time step, in first-seen order: each group is one batch."""
    groups: dict[tuple, list[int]] = {}
    for index, spec in enumerate(specs):
        key = (tuple(spec_kinds(spec).items()), _layout(spec), spec.simulation.time_step_s)
        groups.setdefault(key, []).append(index)
    return [np.array(indices) for indices in groups.values()]


def _col(columns: Columns, path: str) -> np.ndarray:
    return np.asarray(columns[path], dtype=float)


# --- one assembly case per component kind -----------------------------------------------------------


def _physical_road_load(c: Columns) -> PhysicalRoadLoad:
    return PhysicalRoadLoad(
        drag_coefficient=_col(c, "road_load.drag_coefficient"),
        frontal_area_m2=_col(c, "road_load.frontal_area_m2"),
        rolling_resistance_coefficient=_col(c, "road_load.rolling_resistance_coefficient"),
        air_density_kg_m3=_col(c, "road_load.air_density_kg_m3"),
    )


def _coastdown_road_load(c: Columns) -> CoastdownRoadLoad:
    if "road_load.a_n" in c:
        return CoastdownRoadLoad(
            a_n=_col(c, "road_load.a_n"),
            b_n_per_mps=_col(c, "road_load.b_n_per_mps"),
            c_n_per_mps2=_col(c, "road_load.c_n_per_mps2"),
        )
    return CoastdownRoadLoad(  # lbf, lbf/mph and lbf/mph^2, as EPA and dynamometer documents give them
        a_n=_col(c, "road_load.a_lbf") * units.N_PER_LBF,
        b_n_per_mps=_col(c, "road_load.b_lbf_per_mph") * (units.N_PER_LBF * units.MPH_PER_MPS),
        c_n_per_mps2=_col(c, "road_load.c_lbf_per_mph2") * (units.N_PER_LBF * units.MPH_PER_MPS**2),
    )


def _fixed_ratio_transmission(c: Columns) -> FixedRatioTransmission:
    return FixedRatioTransmission(
        gear_ratio=_col(c, "transmission.gear_ratio"),
        efficiency=units.pct_to_frac(_col(c, "transmission.efficiency_pct")),
    )


def _loss_constants_motor(c: Columns) -> LossConstantsMotor:
    return LossConstantsMotor(
        max_torque_nm=_col(c, "motor.max_torque_nm"),
        max_power_w=_col(c, "motor.max_power_kw") * units.W_PER_KW,
        copper_loss_coeff=_col(c, "motor.copper_loss_coeff_w_per_nm2"),
        iron_loss_coeff=_col(c, "motor.iron_loss_coeff_w_per_rad_s"),
        windage_loss_coeff=_col(c, "motor.windage_loss_coeff_w_per_rad3_s3"),
        constant_loss_w=_col(c, "motor.constant_loss_w"),
        inverter_efficiency=units.pct_to_frac(_col(c, "motor.inverter_efficiency_pct")),
        drive_on_loss_w=_col(c, "motor.drive_on_loss_w"),
    )


def _map_inverter_efficiency(c: Columns) -> np.ndarray:
    """A map motor's inverter efficiency [-]: 1 where the map holds the inverter's losses."""
    in_map = np.asarray(c["motor.inverter_in_map"], dtype=bool)
    if np.all(in_map):
        return np.ones(in_map.shape)
    return units.pct_to_frac(_col(c, "motor.inverter_efficiency_pct"))


def _map_motor(c: Columns, motoring_w: np.ndarray, generating_w: np.ndarray) -> LossMapMotor:
    """The record of a map motor of either kind, from its loss maps (N, speeds, torques) [W]."""
    scale = _col(c, "motor.loss_scale")[:, None, None]
    speed_rad_s = _col(c, "motor.speed_rpm") / units.RPM_PER_RAD_S
    return LossMapMotor(
        inverter_efficiency=_map_inverter_efficiency(c),
        speed_axis_rad_s=np.ascontiguousarray(speed_rad_s),
        max_torque_curve_nm=np.ascontiguousarray(_col(c, "motor.max_torque_nm")),
        torque_axis_nm=np.ascontiguousarray(_col(c, "motor.torque_nm")),
        loss_map_w=np.ascontiguousarray(motoring_w * scale),
        generating_loss_map_w=np.ascontiguousarray(generating_w * scale),
        row=np.arange(len(speed_rad_s)),
        drive_on_loss_w=_col(c, "motor.drive_on_loss_w"),
    )


def _loss_map_motor(c: Columns) -> LossMapMotor:
    generating = "motor.generating_loss_w" if "motor.generating_loss_w" in c else "motor.loss_w"
    return _map_motor(c, _col(c, "motor.loss_w"), _col(c, generating))


def _efficiency_map_motor(c: Columns) -> LossMapMotor:
    """An efficiency map as the loss map it amounts to (the loss-map motor's record and physics)."""
    speed_rad_s = _col(c, "motor.speed_rpm") / units.RPM_PER_RAD_S
    power_w = speed_rad_s[:, :, None] * _col(c, "motor.torque_nm")[:, None, :]  # T w at each point
    motoring = units.pct_to_frac(_col(c, "motor.efficiency_pct"))
    generating_path = "motor.generating_efficiency_pct" if "motor.generating_efficiency_pct" in c else None
    generating = units.pct_to_frac(_col(c, generating_path)) if generating_path else motoring
    motoring_w, generating_w = power_w * (1.0 / motoring - 1.0), power_w * (1.0 - generating)
    for loss_w in (motoring_w, generating_w):  # no power, no efficiency: the next point's loss
        loss_w[:, :, 0] = motoring_w[:, :, 1]
        loss_w[:, 0, :] = loss_w[:, 1, :]
    return _map_motor(c, motoring_w, generating_w)


def _rated_motor(c: Columns) -> LossConstantsMotor:
    """A rated motor as the loss-constants motor its shares of peak power amount to (eq. 7)."""
    max_torque_nm, max_power_w = _col(c, "motor.max_torque_nm"), _col(c, "motor.max_power_kw") * units.W_PER_KW
    scale = _col(c, "motor.loss_scale")
    copper, iron, windage = rated_motor.loss_coefficients_from_ratings(
        max_torque_nm, max_power_w, _col(c, "motor.copper_loss_pu"), _col(c, "motor.iron_loss_pu"),
        _col(c, "motor.windage_loss_pu"),
    )  # fmt: skip
    return LossConstantsMotor(
        max_torque_nm=max_torque_nm,
        max_power_w=max_power_w,
        copper_loss_coeff=copper * scale,
        iron_loss_coeff=iron * scale,
        windage_loss_coeff=windage * scale,
        constant_loss_w=np.zeros_like(max_torque_nm),
        inverter_efficiency=units.pct_to_frac(_col(c, "motor.inverter_efficiency_pct")),
        drive_on_loss_w=_col(c, "motor.drive_on_loss_w"),
    )


def _fastsim_curve_motor(c: Columns) -> LossMapMotor:
    """A FASTSim-curve motor as the loss map its curve amounts to (``physics.fastsim_curve``): speeds
    0 to its top speed, torques 0 to its peak, the envelope min(T_max, P_max / w); the inverter in it."""
    max_torque_nm, max_power_w = _col(c, "motor.max_torque_nm"), _col(c, "motor.max_power_kw") * units.W_PER_KW
    top_rad_s = _col(c, "motor.max_speed_rpm") / units.RPM_PER_RAD_S
    speed_rad_s = top_rad_s[:, None] * np.linspace(0.0, 1.0, fastsim_curve.SPEED_POINTS)[None, :]
    torque_nm = max_torque_nm[:, None] * np.linspace(0.0, 1.0, fastsim_curve.TORQUE_POINTS)[None, :]
    with np.errstate(divide="ignore"):
        envelope_nm = np.minimum(max_torque_nm[:, None], max_power_w[:, None] / speed_rad_s)
    motoring_w, generating_w = fastsim_curve.loss_maps_w(speed_rad_s, torque_nm, max_power_w)
    scale = _col(c, "motor.loss_scale")[:, None, None]
    return LossMapMotor(
        inverter_efficiency=np.ones(len(max_torque_nm)),
        speed_axis_rad_s=np.ascontiguousarray(speed_rad_s),
        max_torque_curve_nm=np.ascontiguousarray(envelope_nm),
        torque_axis_nm=np.ascontiguousarray(torque_nm),
        loss_map_w=np.ascontiguousarray(motoring_w * scale),
        generating_loss_map_w=np.ascontiguousarray(generating_w * scale),
        row=np.arange(len(max_torque_nm)),
        drive_on_loss_w=_col(c, "motor.drive_on_loss_w"),
    )


def _internal_resistance_battery(c: Columns) -> InternalResistanceBattery:
    voc_v, r_ohm = _col(c, "battery.open_circuit_voltage_v"), _col(c, "battery.internal_resistance_ohm")
    return InternalResistanceBattery(
        capacity_ah=_col(c, "battery.capacity_kwh") * units.W_PER_KW / voc_v,
        open_circuit_voltage_v=voc_v,
        internal_resistance_ohm=r_ohm,
        charge_resistance_ohm=r_ohm,
        max_discharge_power_w=battery.max_discharge_power_w(voc_v, _col(c, "battery.min_voltage_v"), r_ohm),
        max_charge_power_w=_col(c, "battery.max_charge_power_kw") * units.W_PER_KW,
        initial_soc_frac=units.pct_to_frac(_col(c, "battery.initial_soc_pct")),
        soc_min_frac=units.pct_to_frac(_col(c, "battery.soc_min_pct")),
        soc_max_frac=units.pct_to_frac(_col(c, "battery.soc_max_pct")),
    )


def _constant_charger(c: Columns) -> Charger:
    return Charger(efficiency=units.pct_to_frac(_col(c, "charger.efficiency_pct")))


def _power_table_charger(c: Columns) -> Charger:
    power_kw = _col(c, "charger.power_kw")
    efficiency = tables.curve_at(
        power_kw, _col(c, "charger.efficiency_pct"), np.arange(len(power_kw)), _col(c, "charger.charging_power_kw")
    )
    return Charger(efficiency=units.pct_to_frac(efficiency))


def _soc_table_battery(c: Columns) -> SocTableBattery:
    soc_frac = units.pct_to_frac(_col(c, "battery.soc_pct"))
    scale = _col(c, "battery.resistance_scale")[:, None]
    return SocTableBattery(
        capacity_ah=_col(c, "battery.capacity_ah"),
        soc_axis_frac=np.ascontiguousarray(soc_frac),
        open_circuit_voltage_curve_v=np.ascontiguousarray(_col(c, "battery.open_circuit_voltage_v")),
        discharge_resistance_curve_ohm=np.ascontiguousarray(_col(c, "battery.discharge_resistance_ohm") * scale),
        charge_resistance_curve_ohm=np.ascontiguousarray(_col(c, "battery.charge_resistance_ohm") * scale),
        min_voltage_v=_col(c, "battery.min_voltage_v"),
        max_charge_power_w=_col(c, "battery.max_charge_power_kw") * units.W_PER_KW,
        initial_soc_frac=units.pct_to_frac(_col(c, "battery.initial_soc_pct")),
        soc_min_frac=units.pct_to_frac(_col(c, "battery.soc_min_pct")),
        soc_max_frac=units.pct_to_frac(_col(c, "battery.soc_max_pct")),
        row=np.arange(len(soc_frac)),
    )


def _isothermal_battery(c: Columns) -> IsothermalBattery:
    return IsothermalBattery(start_k=_col(c, "conditions.battery_start_c") + units.ZERO_CELSIUS_K)


def _lumped_thermal_battery(c: Columns) -> LumpedThermalBattery:
    temperature_k = _col(c, "battery_thermal.temperature_c") + units.ZERO_CELSIUS_K
    charge_pct, soc_pct = _charge_limit_map_pct(c)
    return LumpedThermalBattery(
        start_k=_col(c, "conditions.battery_start_c") + units.ZERO_CELSIUS_K,
        ambient_k=_col(c, "conditions.ambient_c") + units.ZERO_CELSIUS_K,
        heat_capacity_j_per_k=_col(c, "battery_thermal.heat_capacity_j_per_k"),
        conductance_w_per_k=_col(c, "battery_thermal.conductance_w_per_k"),
        temperature_axis_k=np.ascontiguousarray(temperature_k),
        resistance_factor=np.ascontiguousarray(_col(c, "battery_thermal.resistance_scale")),
        charge_limit_frac=np.ascontiguousarray(units.pct_to_frac(charge_pct)),
        charge_limit_soc_axis_frac=np.ascontiguousarray(units.pct_to_frac(soc_pct)),
        # a heater or chiller the config leaves out has no rating, so its set-point is never read
        heater_power_w=_col(c, "battery_thermal.heater_power_w"),
        heater_below_k=_optional_col(c, "battery_thermal.heater_below_c", 0.0) + units.ZERO_CELSIUS_K,
        chiller_power_w=_col(c, "battery_thermal.chiller_power_w"),
        chiller_above_k=_optional_col(c, "battery_thermal.chiller_above_c", 0.0) + units.ZERO_CELSIUS_K,
        chiller_cop=_optional_col(c, "battery_thermal.chiller_cop", 1.0),
        row=np.arange(len(temperature_k)),
    )


def _optional_col(c: Columns, path: str, unused: float) -> np.ndarray:
    """A field the config may leave out (None), as a column: ``unused`` where it does (a value the
    physics never reads then)."""
    if path not in c:
        return np.full(len(next(iter(c.values()))), unused)
    return _col(c, path)


def _charge_limit_map_pct(c: Columns) -> tuple[np.ndarray, np.ndarray]:
    """(the charge acceptance (N, temperatures, SOCs) [%], its SOC axis (N, SOCs) [%]): a table over
    temperature alone is the same at every SOC, a row of two over the whole window."""
    charge_pct = _col(c, "battery_thermal.charge_limit_pct")
    if "battery_thermal.charge_limit_soc_pct" in c:
        return charge_pct, _col(c, "battery_thermal.charge_limit_soc_pct")
    whole_window_pct = np.broadcast_to([0.0, 100.0], (len(charge_pct), 2))
    return np.repeat(charge_pct[:, :, None], 2, axis=2), whole_window_pct


def _no_cabin(c: Columns) -> NoCabin:
    return NoCabin(start_k=_col(c, "conditions.cabin_start_c") + units.ZERO_CELSIUS_K)


def _lumped_cabin(c: Columns) -> LumpedCabin:
    return LumpedCabin(
        start_k=_col(c, "conditions.cabin_start_c") + units.ZERO_CELSIUS_K,
        ambient_k=_col(c, "conditions.ambient_c") + units.ZERO_CELSIUS_K,
        heat_capacity_j_per_k=_col(c, "cabin.heat_capacity_j_per_k"),
        heat_loss_w_per_k=_col(c, "cabin.heat_loss_w_per_k"),
        solar_gain_w=_col(c, "cabin.solar_gain_w"),
        setpoint_k=_col(c, "cabin.setpoint_c") + units.ZERO_CELSIUS_K,
        gain_w_per_k=_col(c, "cabin.gain_w_per_k"),
        heating_cop=_col(c, "cabin.heating_cop"),
        heating_cop_per_k=_col(c, "cabin.heating_cop_per_k"),
        cooling_cop=_col(c, "cabin.cooling_cop"),
        max_power_w=_col(c, "cabin.max_power_w"),
    )


def _pid_driver(c: Columns, vehicle: Vehicle) -> PidDriver:
    return PidDriver(
        kp_per_mps=_col(c, "driver.kp_per_mps"),
        ki_per_m=_col(c, "driver.ki_per_m"),
        kd_s_per_m=_col(c, "driver.kd_s_per_m"),
        feedforward=np.asarray(c["driver.feedforward"], dtype=bool).astype(float),
    )


def _lqr_driver(c: Columns, vehicle: Vehicle) -> PidDriver:
    """The LQR's gains for the vehicle it drives (its accelerator's authority), as the PI record
    the drive takes (``control.lqr.speed_loop_gains``)."""
    drive_mps2, _ = pedal_authority_mps2(vehicle)
    kp, ki = speed_loop_gains(
        drive_mps2,
        _col(c, "driver.error_weight_per_mps2"),
        _col(c, "driver.integral_weight_per_m2"),
        _col(c, "driver.pedal_weight_per_frac2"),
    )
    return PidDriver(
        kp_per_mps=kp,
        ki_per_m=ki,
        kd_s_per_m=np.zeros_like(kp),
        feedforward=np.asarray(c["driver.feedforward"], dtype=bool).astype(float),
    )


# each kind's case: the columns of N vehicles -> their record (a driver's: the columns and the
# records of the vehicles it drives, for a driver designed for its vehicle)
ASSEMBLY: dict[str, dict[str, Callable[..., tuple]]] = {
    "road_load": {"physical": _physical_road_load, "coastdown": _coastdown_road_load},
    "transmission": {"fixed_ratio": _fixed_ratio_transmission},
    "motor": {
        "loss_constants": _loss_constants_motor,
        "loss_map": _loss_map_motor,
        "efficiency_map": _efficiency_map_motor,
        "rated": _rated_motor,
        "fastsim_curve": _fastsim_curve_motor,
    },
    "battery": {"internal_resistance": _internal_resistance_battery, "soc_table": _soc_table_battery},
    "battery_thermal": {"none": _isothermal_battery, "lumped": _lumped_thermal_battery},
    "cabin": {"none": _no_cabin, "lumped": _lumped_cabin},
    "driver": {"pid": _pid_driver, "lqr": _lqr_driver},
    "charger": {"constant": _constant_charger, "power_table": _power_table_charger},
}
assert set(ASSEMBLY) == set(KIND_SECTIONS), "every section with kinds needs its assembly cases"


def _assemble(section: str, kinds: Mapping[str, str], columns: Columns) -> tuple:
    return ASSEMBLY[section][kinds[section]](columns)


def vehicle_records(columns: Columns, kinds: Mapping[str, str]) -> Vehicle:
    """The component records of N vehicles of the given kinds from dotted-path columns."""
    mass_kg = _col(columns, "body.mass_kg")
    radius_m = _col(columns, "wheels.radius_m")
    ratio = _col(columns, "transmission.gear_ratio")
    return Vehicle(
        body=Body(
            mass_kg=mass_kg,
            equivalent_mass_kg=equivalent_mass_kg(
                mass_kg, _col(columns, "wheels.inertia_kg_m2"), _col(columns, "motor.inertia_kg_m2"), ratio, radius_m
            ),
        ),
        road_load=_assemble("road_load", kinds, columns),
        wheels=Wheels(radius_m=radius_m),
        transmission=_assemble("transmission", kinds, columns),
        motor=_assemble("motor", kinds, columns),
        regen=Regen(
            fade_zero_speed_mps=units.kmh_to_mps(_col(columns, "regen.fade_zero_speed_kmh")),
            fade_full_speed_mps=units.kmh_to_mps(_col(columns, "regen.fade_full_speed_kmh")),
        ),
        brakes=Brakes(max_force_n=mass_kg * _col(columns, "brakes.max_deceleration_mps2")),
        battery=_assemble("battery", kinds, columns),
        battery_thermal=_assemble("battery_thermal", kinds, columns),
        cabin=_assemble("cabin", kinds, columns),
        auxiliaries=Auxiliaries(power_w=_col(columns, "auxiliaries.power_w") + _hvac_power_w(columns)),
        charger=_assemble("charger", kinds, columns) if "charger" in kinds else Charger(np.full(len(mass_kg), np.nan)),
    )


def _hvac_power_w(c: Columns) -> np.ndarray | float:
    """The cabin's heating or cooling load of each vehicle (0 without an hvac section)  [W]."""
    if "hvac.ambient_temp_c" not in c:
        return 0.0
    return hvac.hvac_power_w(
        _col(c, "hvac.ambient_temp_c"),
        _col(c, "hvac.cabin_setpoint_c"),
        _col(c, "hvac.cabin_heat_loss_w_per_k"),
        _col(c, "hvac.solar_gain_w"),
        _col(c, "hvac.heating_cop"),
        _col(c, "hvac.cooling_cop"),
        _col(c, "hvac.max_power_w"),
    )


def driver_records(columns: Columns, kinds: Mapping[str, str], vehicle: Vehicle | None = None) -> tuple:
    """The driver records of N vehicles (the driver is not part of the vehicle, but an LQR's
    gains are designed for it: ``vehicle``, their records, assembled here if not given)."""
    vehicle = vehicle_records(columns, kinds) if vehicle is None else vehicle
    return ASSEMBLY["driver"][kinds["driver"]](columns, vehicle)


def assemble(specs: Sequence[VehicleSpec]) -> tuple[Vehicle, tuple, float]:
    """(vehicle records, driver records, time step [s]) of N specs that share their kinds and
    time step (see :func:`kind_groups`)."""
    kinds = spec_kinds(specs[0]) if specs else {}
    if any(spec_kinds(s) != kinds for s in specs):
        raise SimulationError("vehicles of one batch must share their component kinds (see kind_groups)")
    columns = spec_columns(specs)
    vehicle = vehicle_records(columns, kinds)
    return vehicle, driver_records(columns, kinds, vehicle), common_time_step_s(specs)


def common_time_step_s(specs: Sequence[VehicleSpec]) -> float:
    """The one time step of a batch; vehicles of one loop must share it."""
    steps = {s.simulation.time_step_s for s in specs}
    if len(steps) != 1:
        raise SimulationError(f"vehicles of one batch must share simulation.time_step_s (got {sorted(steps)})")
    return steps.pop()
