"""The time step, written once: one rule per method, in named phases, over one step of the
schedule, with the battery's state available to the next step.

- **limits**: what the powertrain may give at the vehicle's speed, and what the battery may take
  before its SOC passes the top of its window;
- **request**: the wheel force asked, from the schedule (backward, eq. 21) or from the driver's
  pedal (forward, eq. 1);
- **integration** (forward only): the net force moves the vehicle (eq. 21 solved for a);
- **force split**: the motor first, the friction brakes for the rest (eqs. 2, 9-12);
- **flows**: every power from wheel to battery (eqs. 6-8, 13, 16);
- **battery**: the charge drawn and the SOC (eq. 17); at the floor of the window the drive ends.

The step rules read the vehicle with its battery as it is at the SOC the step starts from
(:func:`vehicle_at_step`, which the executors take once a step), so everything the battery's state
decides (its voltage, resistance and eq. 15's limit) feeds into the step.

The functions work on one value per vehicle: numpy arrays in the numpy executor, one vehicle's
scalars in the compiled one (``executors.py``); both run this source. Like every jitable
function, the step rules are inlined into the drive loop by LLVM (``physics.jitable``), not by
numba: numba's own inlining (``inline="always"``) typed each step rule again inside the loop and
took a third of a first run's compile for no measurable gain (docs/performance.md). Arrays never
enter a step: a call that takes an array costs its reference counts.
"""

from __future__ import annotations

import numpy as np

from evcli import units
from evcli.control import pid
from evcli.engine.records import PidDriver, Row, ScheduleStep, State, Vehicle
from evcli.physics import battery, battery_thermal, by_kind, cabin, jitable, powertrain, road_load, select, transmission
from evcli.physics.components import Auxiliaries

# --- phases shared by both methods ----------------------------------------------------------------


@jitable
def battery_now(vehicle, soc_frac, temperature_k):
    """The battery as it is at a SOC and a pack temperature: an open-circuit voltage behind a
    resistance of that SOC (``battery.at_soc``), both resistances at that temperature and the
    charge acceptance at that temperature and SOC (``battery_thermal.at_temperature``)."""
    at_soc = battery.at_soc(vehicle.battery, soc_frac)
    return battery_thermal.at_temperature(vehicle.battery_thermal, at_soc, temperature_k, soc_frac)


@jitable
def thermal_draw_w(vehicle, battery_temperature_k, cabin_temperature_k, step_ambient_k):
    """The cabin's heating or cooling (``physics.cabin``) and the pack's heater or chiller
    (``physics.battery_thermal``) at the temperatures a step starts from, in the step's outside
    air (the cycle's, or NaN: the conditions'), drawn with the auxiliaries over the step
    [W, >= 0]."""
    hvac_w = cabin.hvac_w(vehicle.cabin, cabin_temperature_k, step_ambient_k)[1]
    return hvac_w + battery_thermal.management_w(vehicle.battery_thermal, battery_temperature_k)[1]


@jitable
def vehicle_at_step(vehicle, soc_frac, battery_temperature_k, cabin_temperature_k, cycle_aux_w, step_ambient_k):
    """The vehicle as it is at a step: its battery at a SOC and a temperature (:func:`battery_now`)
    and its auxiliaries drawing the cycle's own load ``cycle_aux_w`` and the thermal kinds' draw
    (:func:`thermal_draw_w`) besides the config's. The executors take it once a step, at the
    state the step starts from, and every phase of the step (the feed-forward and the totals too)
    reads it (eqs. 15-16)."""
    extra_w = cycle_aux_w + thermal_draw_w(vehicle, battery_temperature_k, cabin_temperature_k, step_ambient_k)
    return vehicle_with(vehicle, battery_now(vehicle, soc_frac, battery_temperature_k), extra_w)


@jitable
def vehicle_with(vehicle, battery_now, cycle_aux_w):
    """The vehicle with the battery record ``battery_now`` in place of its own, its auxiliaries
    drawing ``cycle_aux_w`` [W] more than the config's."""
    return Vehicle(
        body=vehicle.body,
        road_load=vehicle.road_load,
        wheels=vehicle.wheels,
        transmission=vehicle.transmission,
        motor=vehicle.motor,
        regen=vehicle.regen,
        brakes=vehicle.brakes,
        battery=battery_now,
        battery_thermal=vehicle.battery_thermal,
        cabin=vehicle.cabin,
        auxiliaries=Auxiliaries(vehicle.auxiliaries.power_w + cycle_aux_w),
        charger=vehicle.charger,
    )


@jitable
def charge_limit_w(vehicle, state, time_step_s):
    """Limits: the charging power the battery accepts this step, the smaller of its rating and
    what keeps the SOC within the top of its window  [W, >= 0]."""
    b = vehicle.battery
    window_w = battery.charge_acceptance_w(
        state.soc_frac, b.soc_max_frac, b.capacity_ah, b.open_circuit_voltage_v, b.charge_resistance_ohm, time_step_s
    )
    return np.minimum(window_w, b.max_charge_power_w)


@jitable
def road_loads_n(vehicle, speed_mps, grade_frac, moving):
    """Request: the road loads at a speed and grade, eqs. (18)-(20) or the coast-down terms:
    (aero, rolling, grade)  [N]."""
    mass_kg = vehicle.body.mass_kg
    cos_grade, sin_grade = road_load.grade_cos_sin(grade_frac)
    aero_n, rolling_n = road_load.resistance_terms_n(vehicle.road_load, mass_kg, speed_mps, cos_grade, moving)
    grade_n = select(moving, road_load.grade_force_n(mass_kg, sin_grade), 0.0)
    return aero_n, rolling_n, grade_n


@jitable
def schedule_request_n(vehicle, schedule):
    """Request: the wheel force the schedule demands over a step, eq. (21), with its road loads
    taken at the step's mean speed: (aero, rolling, grade, request)  [N]. At a standstill the
    brakes hold the car and nothing is asked of the powertrain."""
    moving = schedule.mean_speed_mps > 0.0
    aero_n, rolling_n, grade_n = road_loads_n(vehicle, schedule.mean_speed_mps, schedule.grade_frac, moving)
    inertia_n = road_load.inertia_force_n(vehicle.body.equivalent_mass_kg, schedule.acceleration_mps2)
    request_n = select(moving, inertia_n + aero_n + rolling_n + grade_n, 0.0)
    return aero_n, rolling_n, grade_n, request_n


@jitable
def feedforward_pedal_frac(vehicle, driver, schedule):
    """Request: the driver's feed-forward, the pedal that the schedule's own demand needs over a
    step (the backward request as a pedal), for a driver that uses it (0 for one that does not)
    [-]. The caller works it out only when some driver of the run uses feed-forward, and passes
    0 otherwise: a run without it then compiles without it."""
    _, _, _, request_n = schedule_request_n(vehicle, schedule)
    t = vehicle.transmission
    wanted_nm = transmission.motor_torque_from_wheel_force_nm(
        request_n, t.gear_ratio, vehicle.wheels.radius_m, t.efficiency
    )
    limit_nm = powertrain.traction_torque_limit_nm(vehicle, schedule.mean_speed_mps)
    return powertrain.equivalent_pedal_frac(vehicle, request_n, wanted_nm, limit_nm) * driver.feedforward


@jitable
def grade_along_course(distance_m, course_m, course_grade_frac):
    """The grade at a distance along the schedule's course: linear between its samples, held
    beyond its ends  [-]. (``np.interp``'s rule; written out, it compiles in a fraction of the
    time numba's general ``np.interp`` takes.)"""
    last = len(course_m) - 2
    i = np.minimum(np.maximum(np.searchsorted(course_m, distance_m, side="right") - 1, 0), last)
    start_m, end_m = course_m[i], course_m[i + 1]
    share = np.minimum(np.maximum((distance_m - start_m) / np.maximum(end_m - start_m, 1e-300), 0.0), 1.0)
    return course_grade_frac[i] + share * (course_grade_frac[i + 1] - course_grade_frac[i])


@jitable
def settle_battery(vehicle, state, flows, schedule, time_step_s):
    """Battery: (charge drawn [A s], SOC [-], still driving (1/0), the battery_thermal kind's
    state, the heat the pack gave the ambient [W], its thermal management's draw [W]) after a
    step, eq. (17) and ``physics.battery_thermal``: the pack takes its own loss and its heater's
    or chiller's heat. The step that takes the SOC below the floor of its window is the last one
    driven."""
    b = vehicle.battery
    charge_used_as = state.charge_used_as + flows.battery_current_a * time_step_s
    soc = battery.soc_frac(b.initial_soc_frac, charge_used_as, b.capacity_ah)
    driving = select(soc < b.soc_min_frac, 0.0, state.driving)
    thermal = vehicle.battery_thermal
    managed_w, management_draw_w = battery_thermal.management_w(thermal, state.battery_thermal.temperature_k)
    heat_w = flows.battery_loss_w + managed_w
    after = battery_thermal.state_after(thermal, state.battery_thermal, heat_w, time_step_s, schedule.ambient_k)
    stored_j = battery_thermal.heat_stored_j(thermal, state.battery_thermal.temperature_k, after.temperature_k)
    to_ambient_w = heat_w - stored_j * (1.0 / time_step_s)
    return charge_used_as, soc, driving, after, to_ambient_w, management_draw_w


@jitable
def settle_cabin(vehicle, state, schedule, time_step_s):
    """Cabin: (the cabin kind's state after a step, the HVAC's electrical draw over it [W]), the
    HVAC's power held at what the controller asked at the step's start (``physics.cabin``)."""
    thermal_w, electrical_w = cabin.hvac_w(vehicle.cabin, state.cabin.temperature_k, schedule.ambient_k)
    after = cabin.state_after(vehicle.cabin, state.cabin, thermal_w, time_step_s, schedule.ambient_k)
    return after, electrical_w


@jitable
def trace_row(schedule, state, acceleration_mps2, grade_frac, pedal_frac, loads, inertia_n, flows, heat):
    """The trace row of a step: the state after it and every force and power over it (``heat``:
    the pack's heat to the ambient, the HVAC's draw and the pack's thermal management's over the
    step [W])."""
    aero_n, rolling_n, grade_n = loads
    return Row(
        time_s=schedule.end_time_s,
        target_speed_mps=schedule.end_speed_mps,
        speed_mps=state.speed_mps,
        speed_error_mps=schedule.end_speed_mps - state.speed_mps,
        acceleration_mps2=acceleration_mps2,
        distance_m=state.distance_m,
        grade_pct=grade_frac * units.PCT_PER_FRAC,
        pedal_command_frac=pedal_frac,
        accelerator_pos_frac=np.maximum(pedal_frac, 0.0),
        brake_pos_frac=np.maximum(-pedal_frac, 0.0),
        aero_force_n=aero_n,
        rolling_force_n=rolling_n,
        grade_force_n=grade_n,
        inertia_force_n=inertia_n,
        tractive_force_n=flows.tractive_force_n,
        force_shortfall_n=flows.force_shortfall_n,
        wheel_power_w=flows.wheel_power_w,
        motor_speed_rad_s=flows.motor_speed_rad_s,
        motor_torque_nm=flows.motor_torque_nm,
        motor_mech_power_w=flows.motor_mech_power_w,
        motor_elec_power_w=flows.motor_elec_power_w,
        motor_loss_w=flows.motor_loss_w,
        inverter_loss_w=flows.inverter_loss_w,
        transmission_loss_w=flows.transmission_loss_w,
        friction_brake_power_w=flows.friction_brake_power_w,
        regen_power_w=flows.regen_power_w,
        aux_power_w=flows.aux_power_w,
        battery_current_a=flows.battery_current_a,
        battery_voltage_v=flows.battery_voltage_v,
        battery_power_w=flows.battery_power_w,
        battery_loss_w=flows.battery_loss_w,
        battery_chemical_power_w=flows.battery_chemical_power_w,
        soc_pct=state.soc_frac * units.PCT_PER_FRAC,
        battery_temperature_c=state.battery_thermal.temperature_k - units.ZERO_CELSIUS_K,
        battery_heat_to_ambient_w=heat[0],
        cabin_temperature_c=state.cabin.temperature_k - units.ZERO_CELSIUS_K,
        hvac_power_w=heat[1],
        battery_management_power_w=heat[2],
    )


# driver_state0(driver, zero): a driver kind's state at the start (a new driver kind adds its entry)
driver_state0 = by_kind({PidDriver: pid.initial_state})
# driver_pedal(driver, state, error_mps, feedforward_frac, time_step_s): (pedal, the driver's state after)
driver_pedal = by_kind({PidDriver: pid.pedal_step})


@jitable
def initial_state(vehicle, driver, start_speed_mps):
    """A vehicle at the start of a run: the schedule's first speed, full SOC as configured, and
    each kind's own initial state (the driver's, the pack's temperature, the cabin's)."""
    zero = vehicle.body.mass_kg * 0.0  # one value per vehicle, in either executor
    return State(
        speed_mps=zero + start_speed_mps,
        acceleration_mps2=zero,
        distance_m=zero,
        charge_used_as=zero,
        soc_frac=zero + vehicle.battery.initial_soc_frac,
        driving=zero + 1.0,
        driver=driver_state0(driver, zero),
        battery_thermal=battery_thermal.initial_state(vehicle.battery_thermal),
        cabin=cabin.initial_state(vehicle.cabin),
    )


@jitable
def initial_row(vehicle, state, start_time_s, target_speed_mps):
    """Row 0 of a trace: the initial state; every force and power zero, the voltage at V_oc."""
    zero = state.speed_mps * 0.0
    voc_v = battery.at_soc(vehicle.battery, state.soc_frac).open_circuit_voltage_v
    return Row(
        start_time_s + zero, target_speed_mps + zero, state.speed_mps, target_speed_mps - state.speed_mps,
        zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero,
        zero, zero, zero, zero, zero, zero, zero, voc_v + zero, zero, zero, zero,
        state.soc_frac * units.PCT_PER_FRAC, state.battery_thermal.temperature_k - units.ZERO_CELSIUS_K, zero,
        state.cabin.temperature_k - units.ZERO_CELSIUS_K, zero, zero,
    )  # fmt: skip


# --- the two step rules ---------------------------------------------------------------------------


@jitable
def backward_step(vehicle, state, schedule: ScheduleStep, time_step_s):
    """Backward (quasi-static): the schedule's speed sets the forces and the energy follows. The
    step is taken at its mean speed with its mean acceleration, so the schedule's kinetic energy
    is integrated exactly; a demand beyond the limits is booked as a shortfall (the speed stays
    the schedule's). Returns (state after the step, its trace row)."""
    # limits
    accept_w = charge_limit_w(vehicle, state, time_step_s)
    # request
    mean_mps = schedule.mean_speed_mps
    aero_n, rolling_n, grade_n, request_n = schedule_request_n(vehicle, schedule)
    # force split (the limits read at the mean speed) and flows
    traction_nm, regen_nm = powertrain.torque_limits_nm(vehicle, mean_mps, mean_mps, accept_w)
    split = powertrain.split_wheel_force(vehicle, request_n, traction_nm, regen_nm)
    flows = powertrain.powertrain_flows(vehicle, split, mean_mps)
    # battery
    charge_used_as, soc, driving, pack, to_ambient_w, managed_w = settle_battery(
        vehicle, state, flows, schedule, time_step_s
    )
    cabin_state, hvac_w = settle_cabin(vehicle, state, schedule, time_step_s)
    after = State(
        speed_mps=state.speed_mps * 0.0 + schedule.end_speed_mps,
        acceleration_mps2=state.acceleration_mps2 * 0.0 + schedule.acceleration_mps2,
        distance_m=state.distance_m + mean_mps * time_step_s,
        charge_used_as=charge_used_as,
        soc_frac=soc,
        driving=driving,
        driver=state.driver,  # nobody drives a backward run
        battery_thermal=pack,
        cabin=cabin_state,
    )
    pedal = powertrain.equivalent_pedal_frac(vehicle, request_n, split.wanted_torque_nm, split.traction_limit_nm)
    inertia_n = road_load.inertia_force_n(vehicle.body.equivalent_mass_kg, schedule.acceleration_mps2)
    loads = (aero_n, rolling_n, grade_n)
    return after, trace_row(
        schedule, after, schedule.acceleration_mps2, schedule.grade_frac, pedal, loads, inertia_n, flows,
        (to_ambient_w, hvac_w, managed_w),
    )


@jitable
def forward_step(vehicle, driver, state, schedule: ScheduleStep, grade_frac, feedforward, time_step_s):
    """Forward (closed loop): the driver works the pedal, the powertrain answers within its
    limits and the speed follows from the net force. Returns (state after the step, its row).

    ``grade_frac`` is the grade where the vehicle is (not where the schedule is: see
    :func:`grade_along_course`); ``feedforward`` the driver's feed-forward pedal
    (:func:`feedforward_pedal_frac`, or 0).
    """
    v = state.speed_mps
    half_dt_s = 0.5 * time_step_s
    # request: the driver's pedal on the speed error (eq. 1), with its feed-forward
    error_mps = schedule.start_speed_mps - v
    pedal, driver_after = driver_pedal(driver, state.driver, error_mps, feedforward, time_step_s)
    aero_n, rolling_n, grade_n = road_loads_n(vehicle, v, grade_frac, True)
    # limits: traction at the current speed, read again at the mid-step speed predicted from the
    # last step's acceleration (so the motor stays within P_max over the step); the charge acceptance
    traction_limit_nm = powertrain.traction_torque_limit_nm(vehicle, v)
    traction_nm = np.minimum(
        np.maximum(pedal, 0.0) * traction_limit_nm,
        powertrain.traction_torque_limit_nm(vehicle, v + state.acceleration_mps2 * half_dt_s),
    )
    accept_w = charge_limit_w(vehicle, state, time_step_s)
    t = vehicle.transmission
    drive_n = transmission.wheel_force_from_motor_torque_n(
        traction_nm, t.gear_ratio, vehicle.wheels.radius_m, t.efficiency
    )
    request_n = drive_n + np.minimum(pedal, 0.0) * vehicle.brakes.max_force_n
    # integration: eq. (21) solved for a; a vehicle that would stop within the step is held there
    acceleration = (request_n - (aero_n + rolling_n + grade_n)) * (1.0 / vehicle.body.equivalent_mass_kg)
    v_next = v + acceleration * time_step_s
    stops = v_next < 0.0
    stop_m = v * v / (2.0 * np.maximum(-acceleration, 1e-12))
    mean_mps = select(stops, stop_m * (1.0 / time_step_s), 0.5 * (v + v_next))
    v_next = np.maximum(v_next, 0.0)
    # a vehicle at a standstill that stays there is held by its brakes: no acceleration, no road
    # load, and nothing asked of the powertrain unless the driver presses the accelerator
    held = (v == 0.0) & stops
    held_brake = held & (pedal <= 0.0)
    request_n = select(held_brake, 0.0, request_n)
    aero_n, rolling_n, grade_n = select(held, 0.0, aero_n), select(held, 0.0, rolling_n), select(held, 0.0, grade_n)
    row_acceleration = select(held, 0.0, acceleration)
    # force split (the limits read at the start speed) and flows
    regen_limit_nm = powertrain.regen_torque_limit_nm(vehicle, v, mean_mps, accept_w)
    split = powertrain.split_wheel_force(vehicle, request_n, traction_limit_nm, regen_limit_nm)
    flows = powertrain.powertrain_flows(vehicle, split, mean_mps)
    # battery
    charge_used_as, soc, driving, pack, to_ambient_w, managed_w = settle_battery(
        vehicle, state, flows, schedule, time_step_s
    )
    cabin_state, hvac_w = settle_cabin(vehicle, state, schedule, time_step_s)
    after = State(
        speed_mps=v_next,
        acceleration_mps2=acceleration,
        distance_m=state.distance_m + mean_mps * time_step_s,
        charge_used_as=charge_used_as,
        soc_frac=soc,
        driving=driving,
        driver=driver_after,
        battery_thermal=pack,
        cabin=cabin_state,
    )
    inertia_n = road_load.inertia_force_n(vehicle.body.equivalent_mass_kg, row_acceleration)
    loads = (aero_n, rolling_n, grade_n)
    return after, trace_row(
        schedule, after, row_acceleration, grade_frac, pedal, loads, inertia_n, flows,
        (to_ambient_w, hvac_w, managed_w),
    )
