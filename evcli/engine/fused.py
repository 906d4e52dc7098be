"""Fused sweep kernels: each vehicle's whole run in one compiled loop, keeping only its TOTALS.

A sweep wants the summary of thousands of variants, not their traces. The numpy engines build
(steps, N) arrays for every column and pass over them about 150 times; here numba compiles one
loop per vehicle (vehicles spread over the cores) that takes a step, evaluates the powertrain for
it and adds the step to the run's totals (``summary.TOTALS``), so nothing of size steps x N is
ever held. The totals then go through the same :func:`summary.summary_from_totals` as a trace's.

The step is the one the numpy engines take, operation for operation in the same order (paper eqs.
(1), (7)-(13), (15)-(21)): `evsim run`'s results are the reference, and the tests hold every
summary figure of these kernels to them (rtol 1e-9) on vehicles that reach every limit. Where the
numpy engines do a thing in two passes, the kernels do it in time order, which gives the same
result: the SOC ceiling (the reflected SOC of ``trace._charge_limit_at_ceiling_w`` is the SOC
capped step by step) and the SOC floor (the re-run of the latched vehicles repeats every step
before the latch).
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
from numba import njit, prange

from evcli.cycles import CycleGrid
from evcli.drive_quality import epa_band_mps
from evcli.engine import summary
from evcli.engine.backward import schedule_kinematics
from evcli.engine.forward import SPEED_HEADROOM_MPS, feedforward_pedal_frac
from evcli.physics import road_load
from evcli.physics.motor import MIN_SPEED_FOR_POWER_LIMIT_RAD_S
from evcli.physics.powertrain import ROUNDING_REL, battery_limits_traction_each
from evcli.physics.vehicle import VehicleParams
from evcli.units import GRAVITY_MPS2, KMH_PER_MPS

# columns of the parameter matrix: VehicleParams' fields in order (compile-time constants)
_COLUMN = {f.name: i for i, f in enumerate(fields(VehicleParams))}
MASS, MEQ = _COLUMN["mass_kg"], _COLUMN["equivalent_mass_kg"]
CD, AREA, CRR, RHO = (
    _COLUMN[k] for k in ("drag_coefficient", "frontal_area_m2", "rolling_resistance_coefficient", "air_density_kg_m3")
)
RADIUS, RATIO, TRANS_EFF = _COLUMN["wheel_radius_m"], _COLUMN["gear_ratio"], _COLUMN["transmission_efficiency"]
TMAX, PMAX = _COLUMN["max_torque_nm"], _COLUMN["max_power_w"]
KC, KI, KW, KCONST = (
    _COLUMN[k] for k in ("copper_loss_coeff", "iron_loss_coeff", "windage_loss_coeff", "constant_loss_w")
)
INV_EFF = _COLUMN["inverter_efficiency"]
FADE_ZERO, FADE_FULL = _COLUMN["regen_fade_zero_speed_mps"], _COLUMN["regen_fade_full_speed_mps"]
BRAKE = _COLUMN["max_brake_force_n"]
CAP_AH, VOC, R_OHM = _COLUMN["capacity_ah"], _COLUMN["open_circuit_voltage_v"], _COLUMN["internal_resistance_ohm"]
MAX_DIS, MAX_CHG = _COLUMN["max_discharge_power_w"], _COLUMN["max_charge_power_w"]
SOC0, SOC_MIN, SOC_MAX = _COLUMN["initial_soc_frac"], _COLUMN["soc_min_frac"], _COLUMN["soc_max_frac"]
AUX = _COLUMN["aux_power_w"]
KP, KI_PID, KD = _COLUMN["kp_per_mps"], _COLUMN["ki_per_m"], _COLUMN["kd_s_per_m"]

# where each total sits in a row of the kernels' output (compile-time constants)
_TOTAL = {name: i for i, name in enumerate(summary.TOTALS)}
N_TOTALS = len(summary.TOTALS)
T_OUT, T_IN, T_TERMINAL, T_REGEN = (
    _TOTAL[k] for k in ("battery_out_w", "battery_in_w", "battery_power_w", "regen_power_w")
)
T_WHEEL, T_TRACTION, T_AVAILABLE = (_TOTAL[k] for k in ("wheel_power_w", "wheel_traction_w", "available_braking_w"))
T_MOTOR_LOSS, T_INV_LOSS, T_TRANS_LOSS, T_BATT_LOSS, T_FRICTION = (
    _TOTAL[k]
    for k in ("motor_loss_w", "inverter_loss_w", "transmission_loss_w", "battery_loss_w", "friction_brake_power_w")
)
T_AUX, T_MECH_OUT, T_MECH_IN = _TOTAL["aux_power_w"], _TOTAL["mech_out_w"], _TOTAL["mech_in_w"]
T_AERO, T_ROLL, T_GRADE, T_SHORT_WORK = (_TOTAL[k] for k in summary.WORK_SUMS)
T_SOC0, T_SOC_END, T_V0, T_V_END, T_DIST = (
    _TOTAL[k] for k in ("initial_soc_pct", "final_soc_pct", "initial_speed_mps", "final_speed_mps", "distance_m")
)
T_ERR_SQ, T_ERR_MAX = _TOTAL["speed_error_sq_sum_kmh2"], _TOTAL["speed_error_max_kmh"]
T_EPA_OUT, T_EPA_LONG, T_EPA_RUNS = _TOTAL["epa_outside_rows"], _TOTAL["epa_longest_rows"], _TOTAL["epa_excursions"]
T_SHORT_STEPS, T_SHORT_MAX, T_SHORT_FIRST = (
    _TOTAL[k] for k in ("shortfall_steps", "shortfall_max_n", "first_shortfall_row")
)
T_DEPLETED, T_DEPLETED_M, T_CAPPED = _TOTAL["depleted_row"], _TOTAL["depleted_distance_m"], _TOTAL["power_capped_steps"]

# positions in the tuple that _step returns (compile-time constants)
(F_TORQUE, F_MOTOR_N, F_FRICTION_N, F_SHORTFALL_N, F_WHEEL, F_MECH, F_MOTOR_LOSS, F_INV_LOSS) = range(8)
(F_TRANS_LOSS, F_FRICTION_W, F_REGEN, F_AUX, F_TERMINAL, F_BATT_LOSS, F_CHEMICAL, F_CURRENT) = range(8, 16)

SHORTFALL_TOLERANCE_N = summary.SHORTFALL_TOLERANCE_N
CAP_SHARE = 1.0 - summary.POWER_LIMIT_BAND
MIN_SPEED = MIN_SPEED_FOR_POWER_LIMIT_RAD_S
KERNEL = {"cache": True, "error_model": "numpy", "nogil": True}


@njit(**KERNEL)
def _torque_limit(speed, max_torque, max_power):
    """motor.torque_limit_nm: min(T_max, P_max / w), eqs. (9)-(10)."""
    return min(max_torque, max_power / max(speed, MIN_SPEED))


@njit(**KERNEL)
def _loss_w(torque, w, p):
    """motor.loss_power_w, eq. (7)."""
    return p[KC] * (torque * torque) + p[KI] * w + p[KW] * (w * w * w) + p[KCONST]


@njit(**KERNEL)
def _torque_for_power(power_w, w, p):
    """motor.torque_for_electrical_power_nm: eq. (8) solved for T."""
    kc = p[KC]
    surplus = power_w - (w * (p[KI] + p[KW] * w * w) + p[KCONST])
    if kc != 0.0:
        reachable = -(w * w) / (4.0 * kc)
    elif w == 0.0:
        reachable = 0.0
    else:
        reachable = -np.inf
    surplus = max(surplus, reachable)
    discriminant = max(w * w + 4.0 * kc * surplus, 0.0)
    return 2.0 * surplus / max(w + math.sqrt(discriminant), 1e-12)


@njit(**KERNEL)
def _traction_budget_w(p):
    """powertrain.traction_ac_budget_w: eq. (15)'s limit less the auxiliaries, as AC power."""
    return max(p[MAX_DIS] - p[AUX], 0.0) * p[INV_EFF]


@njit(**KERNEL)
def _step(p, request_n, limit_v, mean_v, can, charge_limit_w, check_battery):
    """One step through the powertrain (powertrain.split_wheel_force and powertrain_flows), as a
    tuple: torque, motor force, friction, shortfall, wheel, mech, motor loss, inverter loss,
    transmission loss, friction power, regen, aux, terminal, battery loss, chemical, current."""
    ratio, radius, eff = p[RATIO], p[RADIUS], p[TRANS_EFF]
    ideal_nm = request_n * radius / ratio
    w_limit = ratio * limit_v / radius
    aux = p[AUX] if can else 0.0
    if request_n >= 0.0:  # eq. (11), within the envelope and eq. (15)
        wanted = ideal_nm / eff
        limit = _torque_limit(w_limit, p[TMAX], p[PMAX])
        if check_battery:
            limit = min(limit, _torque_for_power(_traction_budget_w(p), w_limit, p))
        torque = min(wanted, max(limit, 0.0) if can else 0.0)
    else:  # eq. (12), within the envelope, the fade and the charge acceptance
        wanted = ideal_nm * eff
        envelope = _torque_limit(w_limit, p[TMAX], p[PMAX])
        span = max(p[FADE_FULL] - p[FADE_ZERO], 1e-9)
        fade = min(max((limit_v - p[FADE_ZERO]) / span, 0.0), 1.0)
        dc_floor = -(charge_limit_w + aux)
        ac_floor = dc_floor * p[INV_EFF] if dc_floor >= 0.0 else dc_floor / p[INV_EFF]
        battery_nm = -_torque_for_power(ac_floor, ratio * mean_v / radius, p)
        torque = max(wanted, -max(min(envelope * fade, battery_nm), 0.0))
    w = ratio * mean_v / radius
    if not can and torque * w + _loss_w(torque, w, p) > 0.0:  # an empty battery feeds nothing
        torque = 0.0
    ideal_n = torque * ratio / radius
    motor_n = ideal_n * eff if torque >= 0.0 else ideal_n / eff
    friction = max(motor_n - request_n, 0.0) if request_n < 0.0 else 0.0
    limited = request_n > 0.0 and torque < wanted * (1.0 - ROUNDING_REL)
    shortfall = max(request_n - motor_n, 0.0) if limited else 0.0
    mech = torque * w
    motor_loss = _loss_w(torque, w, p) if (can or torque < 0.0) else 0.0
    ac = mech + motor_loss
    dc = ac / p[INV_EFF] if ac >= 0.0 else ac * p[INV_EFF]
    terminal = dc + aux
    voc, r_ohm = p[VOC], p[R_OHM]
    current = 2.0 * terminal / (voc + math.sqrt(max(voc * voc - 4.0 * r_ohm * terminal, 0.0)))
    return (
        torque,
        motor_n,
        friction,
        shortfall,
        (motor_n - friction) * mean_v,
        mech,
        motor_loss,
        dc - ac,
        mech - motor_n * mean_v,
        friction * mean_v,
        max(-dc, 0.0),
        aux,
        terminal,
        (current * current) * r_ohm,
        current * voc,
        current,
    )


@njit(**KERNEL)
def _charge_step(p, state, request_n, limit_v, mean_v, can, check_battery, dt_s):
    """A step's flows with the SOC held under its ceiling; advances the charge counts in
    ``state`` (0: unconstrained charge [A], 1: its largest refusal [-], 2: charge [A]) and
    returns (the SOC at the step's end (eq. 17), the step's flows)."""
    cap_as = p[CAP_AH] * 3600.0
    flows = _step(p, request_n, limit_v, mean_v, can, p[MAX_CHG], check_battery)
    state[0] += flows[F_CURRENT]
    if flows[F_CURRENT] < 0.0:  # only a charging step can raise the SOC to a new refusal
        unconstrained_soc = p[SOC0] - state[0] * dt_s / cap_as
        refused = max(state[1], max(unconstrained_soc - p[SOC_MAX], 0.0))
        refused_step = refused - state[1]
        state[1] = refused
        if refused_step > 0.0:  # take only the charge that keeps the SOC at the ceiling
            accepted_a = flows[F_CURRENT] + refused_step * p[CAP_AH] * 3600.0 / dt_s  # not cap_as: trace.py's order
            accepted_w = -(p[VOC] * accepted_a - p[R_OHM] * (accepted_a * accepted_a))
            limit_w = min(max(accepted_w, 0.0), p[MAX_CHG])
            flows = _step(p, request_n, limit_v, mean_v, can, limit_w, check_battery)
    state[2] += flows[F_CURRENT]
    return p[SOC0] - state[2] * dt_s / cap_as, flows


@njit(**KERNEL)
def _add_step(totals, flows, p, aero_n, rolling_n, grade_n, step_m, k):
    """Add one step's powers, works and limits to a vehicle's totals."""
    chemical, wheel, mech, terminal = flows[F_CHEMICAL], flows[F_WHEEL], flows[F_MECH], flows[F_TERMINAL]
    shortfall = flows[F_SHORTFALL_N]
    totals[T_OUT] += max(chemical, 0.0)
    totals[T_IN] += max(-chemical, 0.0)
    totals[T_TERMINAL] += terminal
    totals[T_REGEN] += flows[F_REGEN]
    totals[T_WHEEL] += wheel
    totals[T_TRACTION] += max(wheel, 0.0)
    totals[T_AVAILABLE] += max(-wheel, 0.0)
    totals[T_MOTOR_LOSS] += flows[F_MOTOR_LOSS]
    totals[T_INV_LOSS] += flows[F_INV_LOSS]
    totals[T_TRANS_LOSS] += flows[F_TRANS_LOSS]
    totals[T_BATT_LOSS] += flows[F_BATT_LOSS]
    totals[T_FRICTION] += flows[F_FRICTION_W]
    totals[T_AUX] += flows[F_AUX]
    totals[T_MECH_OUT] += max(mech, 0.0)
    totals[T_MECH_IN] += max(-mech, 0.0)
    totals[T_AERO] += aero_n * step_m
    totals[T_ROLL] += rolling_n * step_m
    totals[T_GRADE] += grade_n * step_m
    totals[T_SHORT_WORK] += shortfall * step_m
    if shortfall > SHORTFALL_TOLERANCE_N:
        totals[T_SHORT_STEPS] += 1.0
        if totals[T_SHORT_FIRST] < 0.0:
            totals[T_SHORT_FIRST] = k + 1.0
    totals[T_SHORT_MAX] = max(totals[T_SHORT_MAX], shortfall)
    if terminal >= p[MAX_DIS] * CAP_SHARE:
        totals[T_CAPPED] += 1.0


@njit(**KERNEL)
def _add_row(totals, target_v, speed_v, lower_v, upper_v, run):
    """Add one row's tracking (error, EPA band) to a vehicle's totals; returns the current run
    of rows outside the band."""
    error = (target_v - speed_v) * KMH_PER_MPS
    totals[T_ERR_SQ] += error * error
    totals[T_ERR_MAX] = max(totals[T_ERR_MAX], abs(error))
    if speed_v < lower_v or speed_v > upper_v:
        if run == 0:
            totals[T_EPA_RUNS] += 1.0
        run += 1
        totals[T_EPA_OUT] += 1.0
        totals[T_EPA_LONG] = max(totals[T_EPA_LONG], float(run))
        return run
    return 0


@njit(**KERNEL)
def _start_totals(totals, p, speed0):
    totals[:] = 0.0
    totals[T_SHORT_FIRST] = -1.0
    totals[T_DEPLETED] = -1.0
    totals[T_SOC0] = p[SOC0] * 100.0
    totals[T_SOC_END] = p[SOC0] * 100.0
    totals[T_V0] = speed0
    totals[T_V_END] = speed0


@njit(**KERNEL)
def _end_step(totals, p, soc, distance_m, k, speed_v):
    """Record a step's end state; returns False from the step the battery first reached its
    floor on (the latch: it stays False)."""
    totals[T_SOC_END] = soc * 100.0
    totals[T_V_END] = speed_v
    totals[T_DIST] = distance_m
    if soc < p[SOC_MIN] and totals[T_DEPLETED] < 0.0:
        totals[T_DEPLETED] = k + 1.0
        totals[T_DEPLETED_M] = distance_m
    return totals[T_DEPLETED] < 0.0


@njit(parallel=True, **KERNEL)
def _backward_kernel(params, binds, speed, schedule, lower, upper, dt_s, totals):
    """Backward engine (``backward.backward_steps``) for each vehicle, into its row of ``totals``.
    ``schedule`` (4, steps) holds each step's mean speed, acceleration, cos and sin of its grade."""
    steps = speed.shape[0] - 1
    for i in prange(params.shape[0]):
        p, acc = params[i], totals[i]
        state = np.zeros(3)
        _start_totals(acc, p, speed[0])
        run = _add_row(acc, speed[0], speed[0], lower[0], upper[0], 0)
        can, distance_m = True, 0.0
        mg = p[MASS] * GRAVITY_MPS2
        aero_per_v2 = 0.5 * p[RHO] * p[CD] * p[AREA]
        for k in range(steps):
            mean = schedule[0, k]
            rolling = grade_n = request = 0.0
            aero = aero_per_v2 * mean * abs(mean)
            if mean > 0.0:
                rolling = mg * p[CRR] * schedule[2, k]
                grade_n = mg * schedule[3, k]
                request = p[MEQ] * schedule[1, k] + aero + rolling + grade_n
            soc, flows = _charge_step(p, state, request, mean, mean, can, binds[i], dt_s)
            next_m = distance_m + mean * dt_s
            step_m, distance_m = next_m - distance_m, next_m
            _add_step(acc, flows, p, aero, rolling, grade_n, step_m, k)
            run = _add_row(acc, speed[k + 1], speed[k + 1], lower[k + 1], upper[k + 1], run)
            can = _end_step(acc, p, soc, distance_m, k, speed[k + 1])


@njit(parallel=True, **KERNEL)
def _forward_kernel(params, binds, speed, grade, distance_sched, lower, upper, dt_s, top_v, feedforward, totals):
    """Forward engine (``forward.forward_steps``, its PID driver and the step evaluation) for
    each vehicle, into its row of ``totals``. ``feedforward`` is (steps, N), or (0, 0) for none."""
    steps = speed.shape[0] - 1
    has_grade = np.any(grade)
    has_feedforward = feedforward.shape[0] > 0
    half_dt = 0.5 * dt_s
    for i in prange(params.shape[0]):
        p, acc = params[i], totals[i]
        state = np.zeros(3)
        mg = p[MASS] * GRAVITY_MPS2
        drive_n_per_nm = p[RATIO] * p[TRANS_EFF] / p[RADIUS]
        inv_mass = 1.0 / p[MEQ]
        aero_per_v2 = 0.5 * p[RHO] * p[CD] * p[AREA]
        rolling_flat = mg * p[CRR]  # cos 0 = 1
        max_drive_n = p[TMAX] * drive_n_per_nm
        rad_s_per_mps = p[RATIO] / p[RADIUS]
        budget_w = _traction_budget_w(p)
        max_drive_w = p[PMAX] * p[TRANS_EFF]
        kd_per_step = p[KD] / dt_s
        error_gain = p[KP] + p[KI_PID] * dt_s + kd_per_step
        integral = previous = 0.0

        v, a, loop_m, distance_m, can = speed[0], 0.0, 0.0, 0.0, True
        _start_totals(acc, p, v)
        run = _add_row(acc, speed[0], v, lower[0], upper[0], 0)
        for k in range(steps):
            # the driver, eq. (1), with conditional-integration anti-windup
            error = speed[k] - v
            raw = error_gain * error + p[KI_PID] * integral - kd_per_step * previous
            if has_feedforward:
                raw = raw + feedforward[k, i]
            u = min(max(raw, -1.0), 1.0)
            integral = integral + error * dt_s * (1.0 if u == raw else 0.0)
            previous = error
            # road loads at the current speed, eqs. (18)-(20)
            if has_grade:
                g = np.interp(loop_m, distance_sched, grade)
                rad = math.atan(g)
                rolling, grade_n = mg * p[CRR] * math.cos(rad), mg * math.sin(rad)
                resist = aero_per_v2 * v * v + rolling + grade_n
            else:
                rolling, grade_n = rolling_flat, 0.0
                resist = aero_per_v2 * v * v + rolling_flat
            # the traction limit, read again at the predicted mid-step speed
            drive_limit = min(max_drive_n, max_drive_w / max(v, MIN_SPEED))
            if binds[i]:
                battery_nm = _torque_for_power(budget_w, v * rad_s_per_mps, p)
                drive_limit = min(drive_limit, max(battery_nm, 0.0) * drive_n_per_nm)
            if not can:
                drive_limit = drive_limit * 0.0
            mid = v + a * half_dt
            drive = min(max(u, 0.0) * drive_limit, max_drive_w / max(mid, MIN_SPEED))
            if binds[i]:
                battery_nm = _torque_for_power(budget_w, mid * rad_s_per_mps, p)
                drive = min(drive, max(battery_nm, 0.0) * drive_n_per_nm)
            force = drive + min(u, 0.0) * p[BRAKE]
            a = (force - resist) * inv_mass
            v_next = v + a * dt_s
            if v_next < 0.0:  # stops within the step: the brakes hold it
                stop_m = v * v / (2.0 * max(-a, 1e-12))
                mean, loop_step_m, v_next = stop_m / dt_s, stop_m, 0.0
            else:
                mean, loop_step_m = 0.5 * (v + v_next), (v + v_next) * half_dt
            loop_m = loop_m + loop_step_m
            # the step through the powertrain, its loads taken at the start speed
            aero = aero_per_v2 * v * abs(v)
            check = binds[i] or v > top_v
            soc, flows = _charge_step(p, state, force, v, mean, can, check, dt_s)
            next_m = distance_m + mean * dt_s
            step_m, distance_m = next_m - distance_m, next_m
            _add_step(acc, flows, p, aero, rolling, grade_n, step_m, k)
            run = _add_row(acc, speed[k + 1], v_next, lower[k + 1], upper[k + 1], run)
            can = _end_step(acc, p, soc, distance_m, k, v_next)
            v = v_next


def parameter_matrix(vehicle: VehicleParams) -> np.ndarray:
    """VehicleParams as one (N, fields) float array, the kernels' input."""
    return np.ascontiguousarray(
        np.column_stack([np.asarray(getattr(vehicle, f.name), dtype=float) for f in fields(VehicleParams)])
    )


def _schedule_steps(grid: CycleGrid) -> np.ndarray:
    """Each step's mean speed, acceleration, and cos and sin of its grade (with numpy's
    trigonometry, as backward_steps takes them), shape (4, steps)."""
    _, _, mean, accel, grade = schedule_kinematics(grid)
    rad = road_load.grade_rad_from_frac(grade)
    return np.ascontiguousarray(np.stack([mean, accel, np.cos(rad), np.sin(rad)]))


def fused_totals(method: str, vehicle: VehicleParams, grid: CycleGrid) -> dict[str, np.ndarray]:
    """The TOTALS of N vehicles with ``method``, each an (N,) array, without keeping any trace."""
    params = parameter_matrix(vehicle)
    totals = np.empty((vehicle.count, N_TOTALS))
    lower, upper = epa_band_mps(grid.speed_mps, grid.time_step_s)
    speed, grade = np.ascontiguousarray(grid.speed_mps), np.ascontiguousarray(grid.grade_frac)
    dt_s = grid.time_step_s
    if method == "backward":
        binds = battery_limits_traction_each(vehicle, float(speed.max()))  # exact up to that speed
        _backward_kernel(params, binds, speed, _schedule_steps(grid), lower, upper, dt_s, totals)
    else:
        top_v = float(speed.max()) + SPEED_HEADROOM_MPS
        binds = battery_limits_traction_each(vehicle, top_v)
        if np.any(vehicle.feedforward):
            feedforward = np.ascontiguousarray(feedforward_pedal_frac(vehicle, grid))
        else:
            feedforward = np.zeros((0, 0))
        distance = np.ascontiguousarray(grid.distance_m)
        _forward_kernel(params, binds, speed, grade, distance, lower, upper, dt_s, top_v, feedforward, totals)
    return {name: totals[:, i].copy() for i, name in enumerate(summary.TOTALS)}


def fused_summary(method: str, vehicle: VehicleParams, grid: CycleGrid) -> dict[str, np.ndarray]:
    """Every summary figure of N vehicles with ``method``, as :func:`run.simulate` gives it."""
    return summary.summary_from_totals(fused_totals(method, vehicle, grid), vehicle, grid)
