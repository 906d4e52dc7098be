"""The numpy executor's drive over a whole schedule: the step rule of a method taken step after
step for all N vehicles of a batch at once (every value an array of N), each step's row added to
the run's totals and, when a trace is kept, stored. The compiled executor's drive
(``kernel.py``) takes the same steps in the same order, for blocks of vehicles side by side;
:func:`schedule_step` serves both.
"""

from __future__ import annotations

from evcli.engine.records import ScheduleStep
from evcli.engine.step import (
    backward_step,
    feedforward_pedal_frac,
    forward_step,
    grade_along_course,
    initial_row,
    initial_state,
    vehicle_at_step,
)
from evcli.engine.totals import add_step, initial_totals
from evcli.physics import jitable

# the columns of a schedule table, one row a step: ScheduleStep's fields in order
SCHEDULE_COLUMNS = list(ScheduleStep._fields)


@jitable(inline="always")  # the table is an array: as a call, each step would count references to it
def schedule_step(table, k):
    """Step ``k`` of a schedule table (``SCHEDULE_COLUMNS``) as a ScheduleStep."""
    return ScheduleStep(
        table[k, 0], table[k, 1], table[k, 2], table[k, 3], table[k, 4], table[k, 5], table[k, 6], table[k, 7],
        table[k, 8], table[k, 9],
    )  # fmt: skip


def drive(forward, vehicle, driver, table, start, course_m, course_grade_frac, options, time_step_s, rows, speeds):
    """Drive a schedule; return the run's totals (and fill ``rows`` if it has a row per grid row,
    ``speeds`` with each row's speed if it has a row per grid row: all a drive-quality rating
    needs, without the rest of the trace).

    ``forward`` picks the step rule; ``table`` is the schedule, one row a step; ``start`` is
    (start time [s], start speed [m/s], EPA band at row 0: low, high [m/s]); ``rows`` is
    (steps + 1, columns[, N]) to keep the trace, or a single row to keep none; ``speeds`` is
    (steps + 1[, N]) or empty.
    """
    start_time_s, start_speed_mps, band_low_mps, band_high_mps = start
    has_grade, any_feedforward = options
    state = initial_state(vehicle, driver, start_speed_mps)
    row = initial_row(vehicle, state, start_time_s, start_speed_mps)
    keep = rows.shape[0] == table.shape[0] + 1
    keep_speeds = speeds.shape[0] == table.shape[0] + 1
    if keep:
        for i in range(len(row)):
            rows[0, i] = row[i]
    if keep_speeds:
        speeds[0] = row.speed_mps
    totals = initial_totals(row, band_low_mps, band_high_mps)
    for k in range(table.shape[0]):
        schedule = schedule_step(table, k)
        live = state.driving
        # the battery at the step's start
        now = vehicle_at_step(vehicle, state.soc_frac, state.battery_thermal.temperature_k, state.cabin.temperature_k,
                              schedule.aux_power_w, schedule.ambient_k)  # fmt: skip
        if forward:
            grade_frac = grade_along_course(state.distance_m, course_m, course_grade_frac) if has_grade else 0.0
            feedforward = feedforward_pedal_frac(now, driver, schedule) if any_feedforward else 0.0
            state, row = forward_step(now, driver, state, schedule, grade_frac, feedforward, time_step_s)
        else:
            state, row = backward_step(now, state, schedule, time_step_s)
        totals = add_step(totals, row, live, state.driving, k, schedule.band_low_mps, schedule.band_high_mps, now)
        if keep:
            for i in range(len(row)):
                rows[k + 1, i] = row[i]
        if keep_speeds:
            speeds[k + 1] = row.speed_mps
    return totals
