"""Forward (closed-loop) engine: a driver works the pedal, the powertrain answers within its
limits, and the speed follows from the net force.

The loop advances all N vehicles of a batch together, one time step at a time (the target speed
interpolated on the grid). Each step: the PID driver (paper eq. 1) sets the pedal u; u > 0 asks
u x the traction limit at the current speed (the motor's power limit read again at the step's
predicted mean speed, so that the motor stays within P_max over the step); u < 0 asks u x the
full-brake force (regen first, friction for the rest, which does not change the total force); the
road loads (eqs. 18-20) are taken at the current speed and the grade at the distance travelled;
the acceleration integrates the speed, which never goes below zero. Powers, losses and SOC are then evaluated
over the recorded steps with the same powertrain functions the backward engine uses. A battery
that reaches its SOC floor is latched off from that step on, and that vehicle's loop is re-run.
"""

from __future__ import annotations

import numpy as np

from evcli.control.pid import PidDriver
from evcli.cycles import CycleGrid
from evcli.engine.backward import schedule_request_n
from evcli.engine.parallel import in_parallel
from evcli.engine.trace import StepInputs, equivalent_pedal_frac, road_loads
from evcli.physics import motor, transmission
from evcli.physics.powertrain import battery_limits_traction, traction_ac_budget_w, traction_torque_limit_nm
from evcli.physics.vehicle import VehicleParams

FEEDFORWARD_CHUNK = 16  # vehicles whose feed-forward is computed together
SPEED_HEADROOM_MPS = 10.0  # above the cycle's top speed: the forward vehicle may overshoot it a little


def feedforward_pedal_frac(vehicle: VehicleParams, grid: CycleGrid) -> np.ndarray:
    """Pedal that the schedule's own demand needs on each step (the backward request as a pedal),
    zero for vehicles whose driver has feed-forward off  [-], shape (steps, N)."""
    pedal = np.empty((grid.steps, vehicle.count))

    def fill(first: int) -> None:
        chunk = slice(first, first + FEEDFORWARD_CHUNK)
        part = vehicle.take(chunk)
        _, _, mean, *_, request = schedule_request_n(part, grid)
        wanted_nm = transmission.motor_torque_from_wheel_force_nm(
            request, part.gear_ratio, part.wheel_radius_m, part.transmission_efficiency
        )
        limit_nm = traction_torque_limit_nm(mean, part, True)
        pedal[:, chunk] = equivalent_pedal_frac(request, wanted_nm, limit_nm, part) * part.feedforward

    in_parallel(fill, range(0, vehicle.count, FEEDFORWARD_CHUNK))  # chunks keep temporaries in cache
    return pedal


def forward_steps(vehicle: VehicleParams, grid: CycleGrid, latch_step=None) -> StepInputs:
    """The forward engine's steps for N vehicles, shape (steps, N): the closed loop, run.

    ``latch_step`` (N,) is the first step on which each battery may no longer discharge (its SOC
    floor was reached); ``None`` means never.
    """
    latch = np.full(vehicle.count, grid.steps + 1) if latch_step is None else np.asarray(latch_step)
    any_feedforward = bool(np.any(vehicle.feedforward))
    feedforward = feedforward_pedal_frac(vehicle, grid) if any_feedforward else None
    n, steps, dt_s = vehicle.count, grid.steps, grid.time_step_s
    target = grid.speed_mps
    driver = PidDriver.start(vehicle.kp_per_mps, vehicle.ki_per_m, vehicle.kd_s_per_m, dt_s)
    battery_binds = battery_limits_traction(vehicle, float(target.max()) + SPEED_HEADROOM_MPS)
    any_latched = bool(np.any(latch <= steps))
    has_grade = grid.cycle.has_grade
    schedule_distance_m = grid.distance_m

    # loop invariants, as (N,) arrays: array-array ufuncs are the cheapest numpy operations
    drive_n_per_nm = vehicle.gear_ratio * vehicle.transmission_efficiency / vehicle.wheel_radius_m
    inv_mass = 1.0 / vehicle.equivalent_mass_kg
    aero_n_per_v2 = 0.5 * vehicle.air_density_kg_m3 * vehicle.drag_coefficient * vehicle.frontal_area_m2
    rolling_flat_n = road_loads(np.zeros(n), np.zeros(n), True, vehicle)[1]
    brake_n = vehicle.max_brake_force_n
    dt_n = np.full(n, dt_s)
    half_dt_n = 0.5 * dt_n
    zero = np.zeros(n)
    max_drive_n = vehicle.max_torque_nm * drive_n_per_nm
    rad_s_per_mps = vehicle.gear_ratio / vehicle.wheel_radius_m
    ac_budget_w = traction_ac_budget_w(vehicle)
    loss_coeffs = vehicle.motor_loss_coeffs()
    max_drive_w = vehicle.max_power_w * vehicle.transmission_efficiency
    min_speed = np.full(n, motor.MIN_SPEED_FOR_POWER_LIMIT_RAD_S)

    # per-step records, touched once up front so that the loop's row writes stay cheap
    speed = np.zeros((steps + 1, n))
    pedal, request = np.zeros((steps, n)), np.zeros((steps, n))
    grade = np.zeros((steps, n)) if has_grade else np.broadcast_to(0.0, (steps, n))
    for record in (speed, pedal, request, grade if has_grade else speed):
        record.fill(0.0)
    stops = {}  # step -> (which vehicles came to a stop in it, their distance)
    target_rows = target[:, None]  # (1,)-row views: array-array ufuncs are cheaper than scalar-array
    speed[0] = target[0]
    distance_m = np.zeros(n)
    v = speed[0].copy()
    a = zero
    for k in range(steps):
        u = driver.pedal(target_rows[k] - v, feedforward[k] if any_feedforward else None)
        if has_grade:
            grade_frac = np.interp(distance_m, schedule_distance_m, grid.grade_frac)
            grade[k] = grade_frac
            _, rolling_n, grade_n = road_loads(v, grade_frac, True, vehicle)
            resist_n = aero_n_per_v2 * v * v + rolling_n + grade_n
        else:
            resist_n = aero_n_per_v2 * v * v + rolling_flat_n
        # eqs. (9)-(10) carried to the wheel by eq. (11): min(T_max G eta / r, P_max eta / v)
        drive_limit_n = motor.torque_limit_nm(v, max_drive_n, max_drive_w, min_speed)
        if battery_binds:  # the battery's limit only ever lowers it (np.minimum is exact)
            battery_nm = motor.torque_for_electrical_power_nm(ac_budget_w, v * rad_s_per_mps, *loss_coeffs)
            drive_limit_n = np.minimum(drive_limit_n, np.maximum(battery_nm, zero) * drive_n_per_nm)
        if any_latched:  # a battery at its SOC floor gives nothing
            drive_limit_n = drive_limit_n * (k < latch)
        # the power limits hold over the step: read them again at the mean speed the step is heading
        # for, predicted from the last step's acceleration
        mid_mps = v + a * half_dt_n
        drive_n = motor.torque_limit_nm(mid_mps, np.maximum(u, zero) * drive_limit_n, max_drive_w, min_speed)
        if battery_binds:
            battery_nm = motor.torque_for_electrical_power_nm(ac_budget_w, mid_mps * rad_s_per_mps, *loss_coeffs)
            drive_n = np.minimum(drive_n, np.maximum(battery_nm, zero) * drive_n_per_nm)
        force_n = drive_n + np.minimum(u, zero) * brake_n
        a = (force_n - resist_n) * inv_mass
        v_next = v + a * dt_n
        if v_next[v_next.argmin()] < 0.0:  # stops within the step: the brakes hold it, no rolling back
            stopping = v_next < 0.0
            stop_m = v * v / (2.0 * np.maximum(-a, 1e-12))  # zero for a vehicle already at rest
            step_m = np.where(stopping, stop_m, (v + v_next) * half_dt_n)
            stops[k] = (stopping, stop_m)
            v_next = np.maximum(v_next, zero)
        elif has_grade:
            step_m = (v + v_next) * half_dt_n
        pedal[k] = u
        request[k] = force_n
        speed[k + 1] = v_next
        if has_grade:
            distance_m = distance_m + step_m
        v = v_next

    start = speed[:-1]
    mean = 0.5 * (start + speed[1:])
    for k, (stopped, stop_m) in stops.items():  # only the vehicles that stopped: the others keep their bits
        mean[k, stopped] = stop_m[stopped] / dt_s
    can_discharge = np.arange(steps)[:, None] < latch[None, :]
    inputs = StepInputs(
        start_speed_mps=start,
        end_speed_mps=speed[1:],
        mean_speed_mps=mean,
        acceleration_mps2=None,
        aero_force_n=None,
        rolling_force_n=None,
        grade_force_n=None,
        grade_frac=grade,
        request_force_n=request,
        limit_speed_mps=start,
        pedal_command_frac=pedal,
        can_discharge=can_discharge,
    )
    return inputs
