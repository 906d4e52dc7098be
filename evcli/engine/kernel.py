"""The compiled executor's kernel: :func:`drive.drive` once per vehicle, vehicles spread over the
cores. Importing this module imports numba; the first import after an install (or after an edit
of the model) compiles the kernel, later ones load it from the cache (``kernel_cache.py``)."""

from __future__ import annotations

import numba

from evcli.engine.drive import drive
from evcli.engine.kernel_cache import kernel_cache_dir
from evcli.engine.records import Vehicle

# numba's own work queue: fork-safe (GNU OpenMP is not, and `evsim batch` forks worker processes)
numba.config.THREADING_LAYER = "workqueue"
_previous_cache_dir = numba.config.CACHE_DIR
numba.config.CACHE_DIR = str(kernel_cache_dir())  # read by numba when the decorator sets up the cache


@numba.njit(parallel=True, cache=True, error_model="numpy", nogil=True)
def drive_each(
    forward, body, road, wheels, trans, motor, regen, brakes, battery, aux, driver, table, start, course_m,
    course_grade_frac, options, time_step_s, rows, totals_out,
):  # fmt: skip
    """:func:`drive.drive` for each vehicle j (its records' entry j, its rows ``rows[j]``), its
    totals into ``totals_out[j]``."""
    for j in numba.prange(body.shape[0]):
        vehicle = Vehicle(body[j], road[j], wheels[j], trans[j], motor[j], regen[j], brakes[j], battery[j], aux[j])
        totals = drive(
            forward, vehicle, driver[j], table, start, course_m, course_grade_frac, options, time_step_s, rows[j]
        )
        for i in range(len(totals)):
            totals_out[j, i] = totals[i]


numba.config.CACHE_DIR = _previous_cache_dir
