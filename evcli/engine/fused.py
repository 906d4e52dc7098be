"""Fused sweep kernels: each vehicle's whole run in compiled loops, keeping only its TOTALS.

A sweep wants the summary of thousands of variants, not their traces. The numpy engines build
(steps, N) arrays for every column and pass over them about 150 times; here numba compiles the
run of a *block* of BLOCK vehicles (blocks spread over the cores): at each step one loop over the
block takes the engine's step and evaluates the powertrain for every vehicle, and a second adds
the step to each vehicle's totals (``summary.TOTALS``), so nothing of size steps x N is ever
held. The loops are branch-free (both sides of a limit computed, one kept) and index the block's
arrays (a row a quantity, a column a vehicle) directly, so LLVM vectorises them: four vehicles an
AVX2 instruction. The totals then go through the same :func:`summary.summary_from_totals` as a
trace's.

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
from evcli.units import GRAVITY_MPS2, KMH_PER_MPS, S_PER_H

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

# a step's flows: rows of a block's flow array (compile-time constants)
(F_TORQUE, F_MOTOR_N, F_FRICTION_N, F_SHORTFALL_N, F_WHEEL, F_MECH, F_MOTOR_LOSS, F_INV_LOSS) = range(8)
(F_TRANS_LOSS, F_FRICTION_W, F_REGEN, F_AUX, F_TERMINAL, F_BATT_LOSS, F_CHEMICAL, F_CURRENT) = range(8, 16)
N_FLOWS = 16
# a vehicle's running state: the charge counts of the SOC ceiling (eq. 17: unconstrained charge
# [A], its largest refusal [-], this step's new refusal [-], charge [A]), distance [m], the run of
# rows outside the EPA band, whether it may discharge (1/0); the forward loop's speed [m/s],
# acceleration [m/s^2], PID integral [m] and last error [m/s], and distance along the schedule [m]
(S_FREE_AS, S_REFUSED, S_REFUSED_STEP, S_CHARGE_AS, S_DIST, S_RUN, S_CAN) = range(7)
(S_V, S_A, S_INTEGRAL, S_PREVIOUS, S_LOOP_M) = range(7, 12)
N_STATE = 12
# a step's inputs to the powertrain, kept for the passes after the first (and the refusal's redo)
(X_REQUEST, X_LIMIT_V, X_MEAN_V, X_CHECK, X_AERO, X_ROLLING, X_GRADE, X_V_NEXT) = range(8)
N_INPUTS = 8
# a vehicle's loop invariants, as the numpy engines form them
(C_MG, C_AERO_PER_V2, C_BIND, C_DRIVE_N_PER_NM, C_INV_MASS, C_MAX_DRIVE_N) = range(6)
(C_MAX_DRIVE_W, C_RAD_S_PER_MPS, C_BUDGET_W, C_KD_PER_STEP, C_ERROR_GAIN) = range(6, 11)
N_CONSTANTS = 11

SHORTFALL_TOLERANCE_N = summary.SHORTFALL_TOLERANCE_N
CAP_SHARE = 1.0 - summary.POWER_LIMIT_BAND
MIN_SPEED = MIN_SPEED_FOR_POWER_LIMIT_RAD_S
BLOCK = 64  # vehicles a block: its arrays stay in the core's caches
KERNEL = {"cache": True, "error_model": "numpy", "nogil": True}
# helpers that touch a block's arrays are inlined (numba IR) into the kernels: only there does
# LLVM see that the arrays are fresh and apart, and vectorise the loops over a block. The scalar
# helpers LLVM inlines itself (inlining them in numba costs compile time and gains nothing).
LANE = {"inline": "always", **KERNEL}


@njit(**KERNEL)
def _torque_limit(speed, max_torque, max_power):
    """motor.torque_limit_nm: min(T_max, P_max / w), eqs. (9)-(10)."""
    return min(max_torque, max_power / max(speed, MIN_SPEED))


@njit(**KERNEL)
def _loss_w(torque, w, p, j):
    """motor.loss_power_w, eq. (7)."""
    return p[KC, j] * (torque * torque) + p[KI, j] * w + p[KW, j] * (w * w * w) + p[KCONST, j]


@njit(**KERNEL)
def _torque_for_power(power_w, w, p, j):
    """motor.torque_for_electrical_power_nm: eq. (8) solved for T."""
    kc = p[KC, j]
    surplus = power_w - (w * (p[KI, j] + p[KW, j] * w * w) + p[KCONST, j])
    without_kc = 0.0 if w == 0.0 else -np.inf
    reachable = -(w * w) / (4.0 * kc) if kc != 0.0 else without_kc
    surplus = max(surplus, reachable)
    discriminant = max(w * w + 4.0 * kc * surplus, 0.0)
    return 2.0 * surplus / max(w + math.sqrt(discriminant), 1e-12)


@njit(**KERNEL)
def _traction_budget_w(p, j):
    """powertrain.traction_ac_budget_w: eq. (15)'s limit less the auxiliaries, as AC power."""
    return max(p[MAX_DIS, j] - p[AUX, j], 0.0) * p[INV_EFF, j]


@njit(**LANE)
def _step(f, p, j, request_n, limit_v, mean_v, can, charge_limit_w, check_battery):
    """One step through the powertrain (powertrain.split_wheel_force and powertrain_flows), into
    column ``j`` of the flows ``f`` (``p``: the block's parameters). Branch-free: both sides are
    computed and one is kept, so that a block's loop vectorises."""
    ratio, radius, eff = p[RATIO, j], p[RADIUS, j], p[TRANS_EFF, j]
    ideal_nm = request_n * radius / ratio
    w_limit = ratio * limit_v / radius
    w = ratio * mean_v / radius
    aux = p[AUX, j] if can else 0.0
    envelope = _torque_limit(w_limit, p[TMAX, j], p[PMAX, j])
    # driving, eq. (11): within the envelope and eq. (15)
    wanted_drive = ideal_nm / eff
    battery_drive = _torque_for_power(_traction_budget_w(p, j), w_limit, p, j)
    drive_limit = min(envelope, battery_drive) if check_battery else envelope
    drive = min(wanted_drive, max(drive_limit, 0.0) if can else 0.0)
    # braking, eq. (12): within the envelope, the fade and the charge acceptance
    wanted_brake = ideal_nm * eff
    span = max(p[FADE_FULL, j] - p[FADE_ZERO, j], 1e-9)
    fade = min(max((limit_v - p[FADE_ZERO, j]) / span, 0.0), 1.0)
    dc_floor = -(charge_limit_w + aux)
    ac_floor = dc_floor * p[INV_EFF, j] if dc_floor >= 0.0 else dc_floor / p[INV_EFF, j]
    battery_nm = -_torque_for_power(ac_floor, w, p, j)
    brake = max(wanted_brake, -max(min(envelope * fade, battery_nm), 0.0))
    braking = request_n < 0.0
    torque, wanted = (brake, wanted_brake) if braking else (drive, wanted_drive)
    if not can and torque * w + _loss_w(torque, w, p, j) > 0.0:  # an empty battery feeds nothing
        torque = 0.0
    ideal_n = torque * ratio / radius
    motor_n = ideal_n * eff if torque >= 0.0 else ideal_n / eff
    friction = max(motor_n - request_n, 0.0) if braking else 0.0
    limited = request_n > 0.0 and torque < wanted * (1.0 - ROUNDING_REL)
    shortfall = max(request_n - motor_n, 0.0) if limited else 0.0
    mech = torque * w
    motor_loss = _loss_w(torque, w, p, j) if (can or torque < 0.0) else 0.0
    ac = mech + motor_loss
    dc = ac / p[INV_EFF, j] if ac >= 0.0 else ac * p[INV_EFF, j]
    terminal = dc + aux
    voc, r_ohm = p[VOC, j], p[R_OHM, j]
    current = 2.0 * terminal / (voc + math.sqrt(max(voc * voc - 4.0 * r_ohm * terminal, 0.0)))
    f[F_TORQUE, j], f[F_MOTOR_N, j], f[F_FRICTION_N, j], f[F_SHORTFALL_N, j] = torque, motor_n, friction, shortfall
    f[F_WHEEL, j], f[F_MECH, j], f[F_MOTOR_LOSS, j], f[F_INV_LOSS, j] = (
        (motor_n - friction) * mean_v,
        mech,
        motor_loss,
        dc - ac,
    )
    f[F_TRANS_LOSS, j], f[F_FRICTION_W, j], f[F_REGEN, j] = mech - motor_n * mean_v, friction * mean_v, max(-dc, 0.0)
    f[F_AUX, j], f[F_TERMINAL, j], f[F_BATT_LOSS, j] = aux, terminal, (current * current) * r_ohm
    f[F_CHEMICAL, j], f[F_CURRENT, j] = current * voc, current


@njit(**LANE)
def _first_pass(f, p, s, x, j, dt_s):
    """Vehicle ``j``'s step (its inputs in ``x``) with the battery taking all the charge it may,
    into ``f``; returns whether that would lift the SOC over its ceiling (eq. 17), to be redone."""
    _step(
        f, p, j, x[X_REQUEST, j], x[X_LIMIT_V, j], x[X_MEAN_V, j], s[S_CAN, j] > 0.0, p[MAX_CHG, j], x[X_CHECK, j] > 0.0
    )
    current = f[F_CURRENT, j]
    s[S_FREE_AS, j] += current
    unconstrained_soc = p[SOC0, j] - s[S_FREE_AS, j] * dt_s / (p[CAP_AH, j] * S_PER_H)
    before = s[S_REFUSED, j]
    # only a charging step can raise the SOC to a new refusal
    refused = max(before, max(unconstrained_soc - p[SOC_MAX, j], 0.0)) if current < 0.0 else before
    s[S_REFUSED, j] = refused
    s[S_REFUSED_STEP, j] = refused - before
    return refused > before


@njit(**KERNEL)
def _redo_refused(f, p, s, x, j, dt_s):
    """Redo a step whose charge was refused with only the charge that keeps the SOC at the
    ceiling (the reflected SOC of ``trace._charge_limit_at_ceiling_w``)."""
    accepted_a = f[F_CURRENT, j] + s[S_REFUSED_STEP, j] * p[CAP_AH, j] * S_PER_H / dt_s
    accepted_w = -(p[VOC, j] * accepted_a - p[R_OHM, j] * (accepted_a * accepted_a))
    limit_w = min(max(accepted_w, 0.0), p[MAX_CHG, j])
    _step(f, p, j, x[X_REQUEST, j], x[X_LIMIT_V, j], x[X_MEAN_V, j], s[S_CAN, j] > 0.0, limit_w, x[X_CHECK, j] > 0.0)


@njit(**LANE)
def _add_row(t, s, j, target_v, speed_v, lower_v, upper_v):
    """Add one row's tracking (error, EPA band) to vehicle ``j``'s totals ``t``."""
    error = (target_v - speed_v) * KMH_PER_MPS
    t[T_ERR_SQ, j] += error * error
    t[T_ERR_MAX, j] = max(t[T_ERR_MAX, j], abs(error))
    outside = speed_v < lower_v or speed_v > upper_v
    run = s[S_RUN, j]
    t[T_EPA_RUNS, j] += 1.0 if (outside and run == 0.0) else 0.0
    run = run + 1.0 if outside else 0.0
    s[S_RUN, j] = run
    t[T_EPA_OUT, j] += 1.0 if outside else 0.0
    t[T_EPA_LONG, j] = max(t[T_EPA_LONG, j], run)


@njit(**LANE)
def _settle(t, f, p, s, x, j, k, dt_s, target_v, lower_v, upper_v):
    """Vehicle ``j``'s step end: its charge (eq. 17), distance, powers, works and limits into the
    totals ``t``, the next row's tracking, and the SOC-floor latch (from the step the battery first
    reaches its floor on, it may no longer discharge)."""
    s[S_CHARGE_AS, j] += f[F_CURRENT, j]
    soc = p[SOC0, j] - s[S_CHARGE_AS, j] * dt_s / (p[CAP_AH, j] * S_PER_H)
    before_m = s[S_DIST, j]
    distance_m = before_m + x[X_MEAN_V, j] * dt_s
    step_m = distance_m - before_m
    s[S_DIST, j] = distance_m
    chemical, wheel, mech, terminal = f[F_CHEMICAL, j], f[F_WHEEL, j], f[F_MECH, j], f[F_TERMINAL, j]
    shortfall = f[F_SHORTFALL_N, j]
    t[T_OUT, j] += max(chemical, 0.0)
    t[T_IN, j] += max(-chemical, 0.0)
    t[T_TERMINAL, j] += terminal
    t[T_REGEN, j] += f[F_REGEN, j]
    t[T_WHEEL, j] += wheel
    t[T_TRACTION, j] += max(wheel, 0.0)
    t[T_AVAILABLE, j] += max(-wheel, 0.0)
    t[T_MOTOR_LOSS, j] += f[F_MOTOR_LOSS, j]
    t[T_INV_LOSS, j] += f[F_INV_LOSS, j]
    t[T_TRANS_LOSS, j] += f[F_TRANS_LOSS, j]
    t[T_BATT_LOSS, j] += f[F_BATT_LOSS, j]
    t[T_FRICTION, j] += f[F_FRICTION_W, j]
    t[T_AUX, j] += f[F_AUX, j]
    t[T_MECH_OUT, j] += max(mech, 0.0)
    t[T_MECH_IN, j] += max(-mech, 0.0)
    t[T_AERO, j] += x[X_AERO, j] * step_m
    t[T_ROLL, j] += x[X_ROLLING, j] * step_m
    t[T_GRADE, j] += x[X_GRADE, j] * step_m
    t[T_SHORT_WORK, j] += shortfall * step_m
    short = shortfall > SHORTFALL_TOLERANCE_N
    t[T_SHORT_STEPS, j] += 1.0 if short else 0.0
    t[T_SHORT_FIRST, j] = k + 1.0 if (short and t[T_SHORT_FIRST, j] < 0.0) else t[T_SHORT_FIRST, j]
    t[T_SHORT_MAX, j] = max(t[T_SHORT_MAX, j], shortfall)
    t[T_CAPPED, j] += 1.0 if terminal >= p[MAX_DIS, j] * CAP_SHARE else 0.0
    speed_v = x[X_V_NEXT, j]
    _add_row(t, s, j, target_v, speed_v, lower_v, upper_v)
    t[T_SOC_END, j] = soc * 100.0
    t[T_V_END, j] = speed_v
    t[T_DIST, j] = distance_m
    newly = soc < p[SOC_MIN, j] and t[T_DEPLETED, j] < 0.0
    t[T_DEPLETED, j] = k + 1.0 if newly else t[T_DEPLETED, j]
    t[T_DEPLETED_M, j] = distance_m if newly else t[T_DEPLETED_M, j]
    s[S_CAN, j] = 1.0 if t[T_DEPLETED, j] < 0.0 else 0.0
    s[S_V, j] = speed_v


@njit(**LANE)
def _start_block(params, binds, first, v0, lower0, upper0, dt_s):
    """A block's arrays, one column a vehicle (rows ``first`` on of ``params``): parameters ``p``,
    state ``s``, loop invariants ``c``, this step's inputs ``x`` and flows ``f``, and totals ``t``
    (the first row's tracking added)."""
    p = np.empty((params.shape[1], BLOCK))
    for j in range(BLOCK):
        for column in range(params.shape[1]):
            p[column, j] = params[first + j, column]
    s, c = np.zeros((N_STATE, BLOCK)), np.empty((N_CONSTANTS, BLOCK))
    x, f, t = np.zeros((N_INPUTS, BLOCK)), np.empty((N_FLOWS, BLOCK)), np.zeros((N_TOTALS, BLOCK))
    for j in range(BLOCK):
        c[C_MG, j] = p[MASS, j] * GRAVITY_MPS2
        c[C_AERO_PER_V2, j] = 0.5 * p[RHO, j] * p[CD, j] * p[AREA, j]
        c[C_BIND, j] = 1.0 if binds[first + j] else 0.0
        c[C_DRIVE_N_PER_NM, j] = p[RATIO, j] * p[TRANS_EFF, j] / p[RADIUS, j]
        c[C_INV_MASS, j] = 1.0 / p[MEQ, j]
        c[C_MAX_DRIVE_N, j] = p[TMAX, j] * c[C_DRIVE_N_PER_NM, j]
        c[C_MAX_DRIVE_W, j] = p[PMAX, j] * p[TRANS_EFF, j]
        c[C_RAD_S_PER_MPS, j] = p[RATIO, j] / p[RADIUS, j]
        c[C_BUDGET_W, j] = _traction_budget_w(p, j)
        c[C_KD_PER_STEP, j] = p[KD, j] / dt_s
        c[C_ERROR_GAIN, j] = p[KP, j] + p[KI_PID, j] * dt_s + c[C_KD_PER_STEP, j]
        s[S_CAN, j], s[S_V, j] = 1.0, v0
        x[X_ROLLING, j] = c[C_MG, j] * p[CRR, j]  # flat road (cos 0 = 1) until a grade is read
        t[T_SHORT_FIRST, j], t[T_DEPLETED, j] = -1.0, -1.0
        t[T_SOC0, j], t[T_SOC_END, j] = p[SOC0, j] * 100.0, p[SOC0, j] * 100.0
        t[T_V0, j], t[T_V_END, j] = v0, v0
        _add_row(t, s, j, v0, v0, lower0, upper0)
    return p, s, c, x, f, t


@njit(**LANE)
def _finish_step(p, s, x, f, t, any_refused, k, dt_s, target_v, lower_v, upper_v):
    """The step's refused charges redone (rare: a scalar loop), then every vehicle settled."""
    if any_refused:
        for j in range(BLOCK):
            if s[S_REFUSED_STEP, j] > 0.0:
                _redo_refused(f, p, s, x, j, dt_s)
    for j in range(BLOCK):
        _settle(t, f, p, s, x, j, k, dt_s, target_v, lower_v, upper_v)


@njit(**KERNEL)
def _store_block(out, t, first):
    """The block's totals ``t`` into rows ``first`` on of ``out`` (one row a vehicle)."""
    for j in range(BLOCK):
        for column in range(N_TOTALS):
            out[first + j, column] = t[column, j]


@njit(parallel=True, **KERNEL)
def _backward_kernel(params, binds, speed, schedule, lower, upper, dt_s, out):
    """Backward engine (``backward.backward_steps``) for blocks of vehicles, into their rows of
    ``out``. ``schedule`` (4, steps) holds each step's mean speed, acceleration, cos and sin of its
    grade; the vehicles (rows of ``params``) come in whole blocks."""
    steps = speed.shape[0] - 1
    for b in prange(params.shape[0] // BLOCK):
        first = b * BLOCK
        p, s, c, x, f, t = _start_block(params, binds, first, speed[0], lower[0], upper[0], dt_s)
        for k in range(steps):
            mean, accel, cos_grade, sin_grade = schedule[0, k], schedule[1, k], schedule[2, k], schedule[3, k]
            moving = mean > 0.0
            any_refused = False
            for j in range(BLOCK):  # vectorised: one vehicle a SIMD lane
                aero = c[C_AERO_PER_V2, j] * mean * abs(mean)
                rolling = c[C_MG, j] * p[CRR, j] * cos_grade if moving else 0.0
                grade_n = c[C_MG, j] * sin_grade if moving else 0.0
                x[X_REQUEST, j] = p[MEQ, j] * accel + aero + rolling + grade_n if moving else 0.0
                x[X_LIMIT_V, j], x[X_MEAN_V, j], x[X_CHECK, j], x[X_V_NEXT, j] = mean, mean, c[C_BIND, j], speed[k + 1]
                x[X_AERO, j], x[X_ROLLING, j], x[X_GRADE, j] = aero, rolling, grade_n
                any_refused |= _first_pass(f, p, s, x, j, dt_s)
            _finish_step(p, s, x, f, t, any_refused, k, dt_s, speed[k + 1], lower[k + 1], upper[k + 1])
        _store_block(out, t, first)


@njit(parallel=True, **KERNEL)
def _forward_kernel(params, binds, speed, grade, distance_sched, lower, upper, dt_s, top_v, feedforward, out):
    """Forward engine (``forward.forward_steps``, its PID driver and the step evaluation) for
    blocks of vehicles, into their rows of ``out``. ``feedforward`` is (steps, vehicles), or
    (1, vehicles) of zeros for none."""
    steps = speed.shape[0] - 1
    has_grade = np.any(grade)
    has_feedforward = feedforward.shape[0] > 1
    half_dt = 0.5 * dt_s
    for b in prange(params.shape[0] // BLOCK):
        first = b * BLOCK
        p, s, c, x, f, t = _start_block(params, binds, first, speed[0], lower[0], upper[0], dt_s)
        for k in range(steps):
            if has_grade:  # road loads of the grade where each vehicle is, eqs. (19)-(20) (not vectorised)
                for j in range(BLOCK):
                    rad = math.atan(np.interp(s[S_LOOP_M, j], distance_sched, grade))
                    x[X_ROLLING, j] = c[C_MG, j] * p[CRR, j] * math.cos(rad)
                    x[X_GRADE, j] = c[C_MG, j] * math.sin(rad)
            row = k if has_feedforward else 0
            target = speed[k]
            any_refused = False
            for j in range(BLOCK):  # vectorised: one vehicle a SIMD lane
                v, can, bind = s[S_V, j], s[S_CAN, j] > 0.0, c[C_BIND, j] > 0.0
                # the driver, eq. (1), with conditional-integration anti-windup
                error = target - v
                raw = (
                    c[C_ERROR_GAIN, j] * error
                    + p[KI_PID, j] * s[S_INTEGRAL, j]
                    - c[C_KD_PER_STEP, j] * s[S_PREVIOUS, j]
                )
                raw = raw + feedforward[row, first + j]
                u = min(max(raw, -1.0), 1.0)
                s[S_INTEGRAL, j] = s[S_INTEGRAL, j] + error * dt_s * (1.0 if u == raw else 0.0)
                s[S_PREVIOUS, j] = error
                # road loads at the current speed, eq. (18), and the traction limit, read again
                # at the predicted mid-step speed
                resist = c[C_AERO_PER_V2, j] * v * v + x[X_ROLLING, j] + x[X_GRADE, j]
                drive_limit = _torque_limit(v, c[C_MAX_DRIVE_N, j], c[C_MAX_DRIVE_W, j])
                battery_nm = _torque_for_power(c[C_BUDGET_W, j], v * c[C_RAD_S_PER_MPS, j], p, j)
                if bind:
                    drive_limit = min(drive_limit, max(battery_nm, 0.0) * c[C_DRIVE_N_PER_NM, j])
                drive_limit = drive_limit if can else drive_limit * 0.0
                mid = v + s[S_A, j] * half_dt
                drive = _torque_limit(mid, max(u, 0.0) * drive_limit, c[C_MAX_DRIVE_W, j])
                battery_nm = _torque_for_power(c[C_BUDGET_W, j], mid * c[C_RAD_S_PER_MPS, j], p, j)
                if bind:
                    drive = min(drive, max(battery_nm, 0.0) * c[C_DRIVE_N_PER_NM, j])
                force = drive + min(u, 0.0) * p[BRAKE, j]
                a = (force - resist) * c[C_INV_MASS, j]
                v_next = v + a * dt_s
                stops = v_next < 0.0  # within the step: the brakes hold it
                stop_m = v * v / (2.0 * max(-a, 1e-12))
                s[S_LOOP_M, j] += stop_m if stops else (v + v_next) * half_dt
                x[X_MEAN_V, j] = stop_m / dt_s if stops else 0.5 * (v + v_next)
                x[X_V_NEXT, j] = 0.0 if stops else v_next
                s[S_A, j] = a
                # the step through the powertrain, its loads taken at the start speed
                x[X_REQUEST, j], x[X_LIMIT_V, j], x[X_AERO, j] = force, v, c[C_AERO_PER_V2, j] * v * abs(v)
                x[X_CHECK, j] = 1.0 if (bind or v > top_v) else 0.0
                any_refused |= _first_pass(f, p, s, x, j, dt_s)
            _finish_step(p, s, x, f, t, any_refused, k, dt_s, speed[k + 1], lower[k + 1], upper[k + 1])
        _store_block(out, t, first)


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


def _padded(rows: np.ndarray, count: int) -> np.ndarray:
    """``rows`` (along axis 0) with its last row repeated up to ``count``, contiguous."""
    extra = np.repeat(rows[-1:], count - len(rows), axis=0)
    return np.ascontiguousarray(np.concatenate([rows, extra]))


def fused_totals(method: str, vehicle: VehicleParams, grid: CycleGrid) -> dict[str, np.ndarray]:
    """The TOTALS of N vehicles with ``method``, each an (N,) array, without keeping any trace.
    The kernels take whole blocks: the last is filled with copies of the last vehicle."""
    n = vehicle.count
    padded = -(-n // BLOCK) * BLOCK
    params = _padded(parameter_matrix(vehicle), padded)
    out = np.empty((padded, N_TOTALS))
    lower, upper = epa_band_mps(grid.speed_mps, grid.time_step_s)
    speed, grade = np.ascontiguousarray(grid.speed_mps), np.ascontiguousarray(grid.grade_frac)
    dt_s = grid.time_step_s
    if method == "backward":
        binds = _padded(battery_limits_traction_each(vehicle, float(speed.max())), padded)  # exact to that speed
        _backward_kernel(params, binds, speed, _schedule_steps(grid), lower, upper, dt_s, out)
    else:
        top_v = float(speed.max()) + SPEED_HEADROOM_MPS
        binds = _padded(battery_limits_traction_each(vehicle, top_v), padded)
        if np.any(vehicle.feedforward):
            feedforward = _padded(feedforward_pedal_frac(vehicle, grid).T, padded).T.copy()
        else:
            feedforward = np.zeros((1, padded))
        distance = np.ascontiguousarray(grid.distance_m)
        _forward_kernel(params, binds, speed, grade, distance, lower, upper, dt_s, top_v, feedforward, out)
    return {name: out[:n, i].copy() for i, name in enumerate(summary.TOTALS)}


def kernel_cached(method: str) -> bool:
    """Whether ``method``'s kernel is in numba's cache for this source already; if not, its first
    call compiles it (about 25 s forward, 16 s backward here) and caches it."""
    kernel = _forward_kernel if method == "forward" else _backward_kernel
    try:
        return bool(kernel._cache._cache_file._load_index())  # numba's own index of cached builds
    except (AttributeError, OSError):  # numba's internals moved: say nothing rather than guess
        return True


def fused_summary(method: str, vehicle: VehicleParams, grid: CycleGrid) -> dict[str, np.ndarray]:
    """Every summary figure of N vehicles with ``method``, as :func:`run.simulate` gives it."""
    return summary.summary_from_totals(fused_totals(method, vehicle, grid), vehicle, grid)
