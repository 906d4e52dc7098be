"""A run's totals, accumulated step by step: the sums, extremes and end values from which every
summary figure follows (``summary.summary_from_totals``).

One function adds a step's row to the totals; both executors call it after every step, so a
sweep that keeps no trace gets the very figures of a run that keeps one. Steps after the drive
ended (the SOC floor) add nothing: every update is weighted by ``live`` (1 while driving).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from evcli import units
from evcli.physics import brakes, jitable, select

SHORTFALL_TOLERANCE_N = 1.0  # a shortfall smaller than this is rounding, not a limit
POWER_LIMIT_BAND = 0.005  # within 0.5 % of the eq. (15) limit counts as at it (the forward step predicts it)


class Totals(NamedTuple):
    """Sums over the driven steps of a power [W] (times dt: energy) or a force times the step's
    distance [J], and the run's extremes and end values."""

    battery_out_w: float  # max(chemical power, 0)
    battery_in_w: float  # max(-chemical power, 0)
    battery_power_w: float
    regen_power_w: float
    wheel_power_w: float
    wheel_traction_w: float  # max(wheel power, 0)
    available_braking_w: float  # paper eq. (4)'s integrand
    motor_loss_w: float
    inverter_loss_w: float
    transmission_loss_w: float
    battery_loss_w: float
    friction_brake_power_w: float
    aux_power_w: float
    mech_out_w: float  # max(motor mechanical power, 0)
    mech_in_w: float  # max(-motor mechanical power, 0)
    aero_work_j: float
    rolling_work_j: float
    grade_work_j: float
    shortfall_work_j: float
    initial_soc_pct: float
    final_soc_pct: float
    initial_speed_mps: float
    final_speed_mps: float
    distance_m: float
    driven_rows: float  # rows of the trace that were driven, row 0 included
    speed_error_sq_sum_kmh2: float  # over every driven row, the initial one included
    speed_error_max_kmh: float
    epa_outside_rows: float
    epa_run_rows: float  # the current run of rows outside the band
    epa_longest_rows: float
    epa_excursions: float
    shortfall_steps: float  # steps with a shortfall above SHORTFALL_TOLERANCE_N
    shortfall_run_steps: float  # the current run of steps with a shortfall
    shortfall_longest_steps: float
    shortfall_max_n: float
    first_shortfall_row: float  # -1: none
    depleted_row: float  # the row at which the SOC went below its floor (the last driven), -1: never
    depleted_distance_m: float  # distance at that row (0 if never)
    power_capped_steps: float  # steps at the eq. (15) discharge limit (within POWER_LIMIT_BAND)
    battery_to_ambient_w: float  # the pack's heat given to the ambient (its start: the record's start_k)
    battery_end_c: float
    battery_max_c: float
    hvac_power_w: float  # the cabin's heating and cooling (part of aux_power_w)
    cabin_end_c: float  # (its start: the record's start_k)
    battery_management_power_w: float  # the pack's heater and chiller (part of aux_power_w)


TOTALS = list(Totals._fields)


@jitable
def _outside_band(speed_mps, low_mps, high_mps):
    return select((speed_mps < low_mps) | (speed_mps > high_mps), 1.0, 0.0)


@jitable
def initial_totals(row0, band_low_mps, band_high_mps):
    """The totals of a run before its first step: row 0's tracking counted."""
    zero = row0.speed_mps * 0.0
    error_kmh = row0.speed_error_mps * units.KMH_PER_MPS
    outside = _outside_band(row0.speed_mps, band_low_mps, band_high_mps)
    return Totals(
        zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero,
        zero, zero, zero, zero,
        row0.soc_pct, row0.soc_pct, row0.speed_mps, row0.speed_mps, zero, zero + 1.0,
        error_kmh * error_kmh, np.abs(error_kmh), outside, outside, outside, outside,
        zero, zero, zero, zero, zero - 1.0, zero - 1.0, zero, zero,
        zero, row0.battery_temperature_c, row0.battery_temperature_c,
        zero, row0.cabin_temperature_c, zero,
    )  # fmt: skip


@jitable
def add_step(t, row, live, driving_after, step_index, band_low_mps, band_high_mps, vehicle):
    """The totals after step ``step_index`` (its trace row ``row``): unchanged where ``live`` (the
    vehicle drove this step, 1/0) is 0; ``driving_after`` is 0 where this step ended the drive.
    ``vehicle`` is the one the step read, its battery at the SOC the step started from."""
    chemical_w, wheel_w, mech_w = row.battery_chemical_power_w, row.wheel_power_w, row.motor_mech_power_w
    step_m = row.distance_m - t.distance_m
    shortfall_n = row.force_shortfall_n
    short = select(shortfall_n > SHORTFALL_TOLERANCE_N, 1.0, 0.0) * live
    error_kmh = row.speed_error_mps * units.KMH_PER_MPS
    outside = _outside_band(row.speed_mps, band_low_mps, band_high_mps) * live
    run = select(live > 0.0, (t.epa_run_rows + 1.0) * outside, t.epa_run_rows)
    shortfall_run = select(live > 0.0, (t.shortfall_run_steps + 1.0) * short, t.shortfall_run_steps)
    depleted_now = (live > 0.0) & (driving_after == 0.0)
    row_number = step_index + 1.0
    capped = select(row.battery_power_w >= vehicle.battery.max_discharge_power_w * (1.0 - POWER_LIMIT_BAND), 1.0, 0.0)
    return Totals(
        battery_out_w=t.battery_out_w + live * np.maximum(chemical_w, 0.0),
        battery_in_w=t.battery_in_w + live * np.maximum(-chemical_w, 0.0),
        battery_power_w=t.battery_power_w + live * row.battery_power_w,
        regen_power_w=t.regen_power_w + live * row.regen_power_w,
        wheel_power_w=t.wheel_power_w + live * wheel_w,
        wheel_traction_w=t.wheel_traction_w + live * np.maximum(wheel_w, 0.0),
        available_braking_w=t.available_braking_w + live * brakes.available_braking_power_w(wheel_w),
        motor_loss_w=t.motor_loss_w + live * row.motor_loss_w,
        inverter_loss_w=t.inverter_loss_w + live * row.inverter_loss_w,
        transmission_loss_w=t.transmission_loss_w + live * row.transmission_loss_w,
        battery_loss_w=t.battery_loss_w + live * row.battery_loss_w,
        friction_brake_power_w=t.friction_brake_power_w + live * row.friction_brake_power_w,
        aux_power_w=t.aux_power_w + live * row.aux_power_w,
        mech_out_w=t.mech_out_w + live * np.maximum(mech_w, 0.0),
        mech_in_w=t.mech_in_w + live * np.maximum(-mech_w, 0.0),
        aero_work_j=t.aero_work_j + live * (row.aero_force_n * step_m),
        rolling_work_j=t.rolling_work_j + live * (row.rolling_force_n * step_m),
        grade_work_j=t.grade_work_j + live * (row.grade_force_n * step_m),
        shortfall_work_j=t.shortfall_work_j + live * (shortfall_n * step_m),
        initial_soc_pct=t.initial_soc_pct,
        final_soc_pct=select(live > 0.0, row.soc_pct, t.final_soc_pct),
        initial_speed_mps=t.initial_speed_mps,
        final_speed_mps=select(live > 0.0, row.speed_mps, t.final_speed_mps),
        distance_m=select(live > 0.0, row.distance_m, t.distance_m),
        driven_rows=t.driven_rows + live,
        speed_error_sq_sum_kmh2=t.speed_error_sq_sum_kmh2 + live * (error_kmh * error_kmh),
        speed_error_max_kmh=np.maximum(t.speed_error_max_kmh, live * np.abs(error_kmh)),
        epa_outside_rows=t.epa_outside_rows + outside,
        epa_run_rows=run,
        epa_longest_rows=np.maximum(t.epa_longest_rows, run),
        epa_excursions=t.epa_excursions + select((outside > 0.0) & (t.epa_run_rows == 0.0), 1.0, 0.0),
        shortfall_steps=t.shortfall_steps + short,
        shortfall_run_steps=shortfall_run,
        shortfall_longest_steps=np.maximum(t.shortfall_longest_steps, shortfall_run),
        shortfall_max_n=np.maximum(t.shortfall_max_n, live * shortfall_n),
        first_shortfall_row=select((short > 0.0) & (t.first_shortfall_row < 0.0), row_number, t.first_shortfall_row),
        depleted_row=select(depleted_now, row_number, t.depleted_row),
        depleted_distance_m=select(depleted_now, row.distance_m, t.depleted_distance_m),
        power_capped_steps=t.power_capped_steps + live * capped,
        battery_to_ambient_w=t.battery_to_ambient_w + live * row.battery_heat_to_ambient_w,
        battery_end_c=select(live > 0.0, row.battery_temperature_c, t.battery_end_c),
        battery_max_c=np.maximum(t.battery_max_c, select(live > 0.0, row.battery_temperature_c, t.battery_max_c)),
        hvac_power_w=t.hvac_power_w + live * row.hvac_power_w,
        cabin_end_c=select(live > 0.0, row.cabin_temperature_c, t.cabin_end_c),
        battery_management_power_w=t.battery_management_power_w + live * row.battery_management_power_w,
    )
