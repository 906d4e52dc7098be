"""The compiled executor's kernels: :func:`drive.drive` once per vehicle, in one thread (a few
vehicles: `evsim run`, `evsim batch`) or with the vehicles spread over the cores (a sweep's
thousands). Importing this module imports numba; a kernel's first call after an install (or after
an edit of the model) compiles it, later calls load it from the cache (``kernel_cache.py``)."""

from __future__ import annotations

import sys

import numba

from evcli.engine.drive import drive
from evcli.engine.kernel_cache import kernel_cache_dir
from evcli.engine.records import Vehicle

# numba's array functions probe SciPy's BLAS when they are imported (for one np.correlate helper):
# that imports SciPy's linalg and numpy.f2py and starts OpenBLAS's threads, 0.16 s of every
# `evsim run` on a machine with SciPy. The kernels use no linear algebra, so they are imported
# with SciPy's linalg hidden; SciPy imports as usual afterwards.
_HIDDEN_FROM_THE_PROBE = ("scipy.linalg", "scipy.linalg.cython_blas")


def _import_numba_arrays_without_blas_probe() -> None:
    if "numba.np.arraymath" in sys.modules or any(name in sys.modules for name in _HIDDEN_FROM_THE_PROBE):
        return
    for name in _HIDDEN_FROM_THE_PROBE:
        sys.modules[name] = None  # `import` of a module mapped to None raises ImportError
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        for name in _HIDDEN_FROM_THE_PROBE:
            del sys.modules[name]


_import_numba_arrays_without_blas_probe()

PARALLEL_FROM_VEHICLES = 64  # fewer vehicles run in one thread: loading the parallel kernel costs 0.15 s more

# numba's own work queue: fork-safe (GNU OpenMP is not, and `evsim batch` forks worker processes)
numba.config.THREADING_LAYER = "workqueue"
_previous_cache_dir = numba.config.CACHE_DIR
numba.config.CACHE_DIR = str(kernel_cache_dir())  # read by numba when a decorator sets up its cache
OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}


@numba.njit(**OPTIONS)
def drive_one(
    forward, j, body, road, wheels, trans, motor, regen, brakes, battery, aux, driver, table, start_values,
    course_m, course_grade_frac, options, time_step_s, rows, totals_out,
):  # fmt: skip
    """:func:`drive.drive` for vehicle j (its records' entry j, its rows ``rows[j]``), its totals
    into ``totals_out[j]``."""
    vehicle = Vehicle(body[j], road[j], wheels[j], trans[j], motor[j], regen[j], brakes[j], battery[j], aux[j])
    totals = drive(
        forward, vehicle, driver[j], table, start_values, course_m, course_grade_frac, options, time_step_s, rows[j]
    )
    for i in range(len(totals)):
        totals_out[j, i] = totals[i]


# two kernels of their own names (numba's cache tells builds apart by name and signature, not by
# the parallel flag): one thread for a few vehicles, every core for many
@numba.njit(**OPTIONS)
def drive_each_serial(
    forward, body, road, wheels, trans, motor, regen, brakes, battery, aux, driver, table, start_values, course_m,
    course_grade_frac, options, time_step_s, rows, totals_out,
):  # fmt: skip
    """:func:`drive_one` for every vehicle, in this thread."""
    for j in range(body.shape[0]):
        drive_one(
            forward, j, body, road, wheels, trans, motor, regen, brakes, battery, aux, driver, table, start_values,
            course_m, course_grade_frac, options, time_step_s, rows, totals_out,
        )  # fmt: skip


@numba.njit(parallel=True, **OPTIONS)
def drive_each_parallel(
    forward, body, road, wheels, trans, motor, regen, brakes, battery, aux, driver, table, start_values, course_m,
    course_grade_frac, options, time_step_s, rows, totals_out,
):  # fmt: skip
    """:func:`drive_one` for every vehicle, the vehicles spread over the cores."""
    for j in numba.prange(body.shape[0]):
        drive_one(
            forward, j, body, road, wheels, trans, motor, regen, brakes, battery, aux, driver, table, start_values,
            course_m, course_grade_frac, options, time_step_s, rows, totals_out,
        )  # fmt: skip


numba.config.CACHE_DIR = _previous_cache_dir


def drive_each(*args) -> None:
    """The kernel for the batch's size (the vehicle count is the records' length)."""
    kernel = drive_each_parallel if len(args[1]) >= PARALLEL_FROM_VEHICLES else drive_each_serial
    kernel(*args)
