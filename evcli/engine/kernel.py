"""The compiled executor's kernels: the drive of ``drive.py`` for blocks of vehicles side by side,
the step rules of ``step.py`` in a loop over the block that LLVM vectorises (one vehicle a SIMD
lane), in one thread (a few vehicles: `evsim run`, `evsim batch`) or in a thread a core, the
blocks shared out (a sweep's thousands; the kernel releases the GIL, and no numba threading
layer is involved, so `evsim batch` may fork its workers safely). Importing this module imports
numba; a kernel's first call after an install (or after an edit of the model) compiles it, later
calls load it from the cache (``kernel_cache.py``)."""

from __future__ import annotations

import functools

import llvmlite.binding as llvm
import numpy as np

from evcli.engine.drive import schedule_step
from evcli.engine.kernel_cache import cached_in_evsim_cache
from evcli.engine.lanes import blank, lane, pack, put, store, take
from evcli.engine.step import (
    backward_step,
    battery_now,
    feedforward_pedal_frac,
    forward_step,
    grade_along_course,
    initial_row,
    initial_state,
    thermal_draw_w,
    vehicle_with,
)
from evcli.engine.threads import share_out
from evcli.engine.totals import add_step, initial_totals

# LLVM gives up vectorising a loop that needs more run-time checks that its arrays do not overlap
# than its -vectorize-memory-check-threshold (128): the step loop of a config with a lumped cabin
# needs more ("loop not vectorized: too many memory checks needed", LLVM's remark; 96 against 24 ns
# a vehicle-step, docs/performance.md). The checks run once a block-step, before its 32 lanes.
# The option holds for what numba compiles in this process from here on, evsim's kernels.
llvm.set_option("evsim", "-vectorize-memory-check-threshold=256")

PARALLEL_FROM_VEHICLES = 64  # fewer vehicles run in one thread (a thread's start is not worth it)
BLOCK = 32  # vehicles driven side by side, a SIMD lane each (four to an AVX2 instruction; 16: 8 % slower forward)


@functools.cache
def kernel_for(forward: bool, keep: bool, feedforward: bool, grade: bool):
    """The drive of blocks of vehicles with one method's step rule (``forward``), keeping traces
    or not (``keep``), with the drivers' feed-forward or without it (``feedforward``), on a
    cycle with a grade or a flat one (``grade``). The four are constants of the compiled code, so
    that each kernel holds one loop over the block with the other branches gone: a loop that may
    take either step rule or store rows does not vectorise, and a branch not taken is not
    compiled. A kernel is compiled when first asked for (`evsim run` keeps traces, a sweep does
    not), and cached."""

    @cached_in_evsim_cache
    def drive_blocks(
        vehicles, a_vehicle, drivers, a_driver, table, start, course_m, course_grade_frac, options, time_step_s,
        first, last, rows, speeds, totals_out,
    ):  # fmt: skip
        """Vehicles ``first`` to ``last - 1`` over the whole schedule, BLOCK of them side by side:
        at each step one loop over the block takes the step rule (``step.py``) and adds the step
        to each one's totals; the loop vectorises, a vehicle a lane. ``vehicles`` and ``drivers``
        are the batch's records packed into blocks (``lanes.pack``), ``a_vehicle`` and
        ``a_driver`` one record of each, for their types. The trace rows go into ``rows`` (if
        kept), each row's speed into ``speeds`` (if it has a column a row: all a drive-quality
        rating needs), the totals into ``totals_out``."""
        start_time_s, start_speed_mps, band_low_mps, band_high_mps = start
        # each vehicle's state, totals and row in blocks of BLOCK columns, a row a field (a
        # constant width: LLVM then knows where each field's row lies), the first ones for types
        state0 = initial_state(take(vehicles, first, a_vehicle), take(drivers, first, a_driver), start_speed_mps)
        row0 = initial_row(take(vehicles, first, a_vehicle), state0, start_time_s, start_speed_mps)
        totals0 = initial_totals(row0, band_low_mps, band_high_mps)
        states, sums, step_rows = blank(state0, BLOCK), blank(totals0, BLOCK), blank(row0, BLOCK)
        battery0 = battery_now(take(vehicles, first, a_vehicle), state0.soc_frac, state0.battery_thermal.temperature_k)
        batteries = blank(battery0, BLOCK)
        grade_frac = np.zeros(BLOCK)
        keep_speeds = speeds.shape[1] == table.shape[0] + 1
        for block in range(first, last, BLOCK):
            width = min(BLOCK, last - block)
            for j in range(width):
                one = take(vehicles, block + j, a_vehicle)
                state = initial_state(one, take(drivers, block + j, a_driver), start_speed_mps)
                row = initial_row(one, state, start_time_s, start_speed_mps)
                put(states, j, state)
                put(sums, j, initial_totals(row, band_low_mps, band_high_mps))
                if keep:
                    store(rows, (block + j, 0), row)
                if keep_speeds:
                    speeds[block + j, 0] = row.speed_mps
            for k in range(table.shape[0]):
                schedule = schedule_step(table, k)
                for j in range(width):  # each battery at the SOC and temperature its step starts from (a table
                    state = take(states, j, state0)  # is read: apart)
                    one = take(vehicles, block + j, a_vehicle)
                    put(batteries, j, battery_now(one, state.soc_frac, state.battery_thermal.temperature_k))
                if forward:
                    if grade:  # the grade where each vehicle is (not vectorised)
                        for j in range(width):
                            distance_m = take(states, j, state0).distance_m
                            grade_frac[j] = grade_along_course(distance_m, course_m, course_grade_frac)
                    for j in range(width):  # vectorised
                        state = take(states, j, state0)
                        plain = take(vehicles, block + j, a_vehicle)
                        extra_w = schedule.aux_power_w + thermal_draw_w(
                            plain, state.battery_thermal.temperature_k, state.cabin.temperature_k, schedule.ambient_k
                        )
                        one = vehicle_with(plain, take(batteries, j, battery0), extra_w)
                        driver = take(drivers, block + j, a_driver)
                        pedal = feedforward_pedal_frac(one, driver, schedule) if feedforward else 0.0
                        after, row = forward_step(one, driver, state, schedule, grade_frac[j], pedal, time_step_s)
                        put(sums, j, add_step(take(sums, j, totals0), row, state.driving, after.driving, k,
                                              schedule.band_low_mps, schedule.band_high_mps, one))  # fmt: skip
                        put(states, j, after)
                        if keep:
                            put(step_rows, j, row)
                else:
                    for j in range(width):  # vectorised
                        state = take(states, j, state0)
                        plain = take(vehicles, block + j, a_vehicle)
                        extra_w = schedule.aux_power_w + thermal_draw_w(
                            plain, state.battery_thermal.temperature_k, state.cabin.temperature_k, schedule.ambient_k
                        )
                        one = vehicle_with(plain, take(batteries, j, battery0), extra_w)
                        after, row = backward_step(one, state, schedule, time_step_s)
                        put(sums, j, add_step(take(sums, j, totals0), row, state.driving, after.driving, k,
                                              schedule.band_low_mps, schedule.band_high_mps, one))  # fmt: skip
                        put(states, j, after)
                        if keep:
                            put(step_rows, j, row)
                if keep:
                    for j in range(width):
                        store(rows, (block + j, k + 1), take(step_rows, j, row0))
                if keep_speeds:  # the speed after the step is the state's (the row's speed)
                    for j in range(width):
                        speeds[block + j, k + 1] = take(states, j, state0).speed_mps
            for j in range(width):
                store(totals_out, (block + j,), take(sums, j, totals0))

    return drive_blocks


def drive_each(forward, vehicle, driver, table, start, course_m, course_grade_frac, options, time_step_s, rows,
               speeds, totals_out) -> None:  # fmt: skip
    """The drive of every vehicle of the records ``vehicle`` and ``driver``: in this thread for a
    few, else in a thread a core, each with its share of the blocks (the kernel releases the GIL)."""
    count = totals_out.shape[0]
    has_grade, any_feedforward = options
    keep = rows.shape[1] == table.shape[0] + 1
    kernel = kernel_for(bool(forward), keep, bool(forward and any_feedforward), bool(forward and has_grade))
    inputs = (pack(vehicle), lane(vehicle, 0), pack(driver), lane(driver, 0), table, start, course_m,
              course_grade_frac, options, time_step_s)  # fmt: skip
    share_out(lambda first, last: kernel(*inputs, first, last, rows, speeds, totals_out), count, BLOCK,
              PARALLEL_FROM_VEHICLES)  # fmt: skip
