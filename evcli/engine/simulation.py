"""Run a batch of vehicles over a cycle with one method: the grid, the executor, the summary."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcli.engine.drive_quality import j2951_ratings_of_batch, j2951_road_load
from evcli.engine.executors import EXECUTORS, run, schedule_of
from evcli.engine.records import TRACE_COLUMNS, Vehicle, vehicle_count
from evcli.engine.summary import regen_refused, summary_from_totals
from evcli.engine.totals import TOTALS
from evcli.engine.trace import Trace
from evcli.errors import SimulationError
from evcli.inputs.cycles import CycleGrid, DriveCycle
from evcli.physics import battery_thermal

METHODS = ("backward", "forward")
MAX_TRACE_BYTES = 4 * 2**30  # the traces one simulation may hold in memory
DEFAULT_EXECUTOR = EXECUTORS[0]


@dataclass(frozen=True)
class BatchResult:
    """Results of N vehicles with one method: summary figures as (N,) arrays, the trace if kept,
    and each vehicle's speed at each grid row (N, rows) if kept without the trace."""

    method: str
    grid: CycleGrid
    summary: dict[str, np.ndarray]
    trace: Trace | None
    speeds_mps: np.ndarray | None = None
    driven_rows: np.ndarray | None = None  # rows each vehicle drove, row 0 included

    def trace_of(self, index: int) -> dict[str, np.ndarray]:
        """The trace columns of vehicle ``index`` (the rows it drove)."""
        if self.trace is None:
            raise ValueError("traces were not kept for this run")
        return self.trace.vehicle(index)

    def summary_of(self, index: int) -> dict[str, float]:
        return {name: float(values[index]) for name, values in self.summary.items()}


BACKWARD_NATIVE_MAX_STEP_S = 1.0  # a schedule sampled more coarsely is resampled at the configured step


def cycle_grid(method: str, cycle: DriveCycle, time_step_s: float) -> CycleGrid:
    """The grid a method runs on: the forward loop at the configured step; the backward method on
    the cycle's own samples when they are evenly spaced and at most BACKWARD_NATIVE_MAX_STEP_S
    apart (the quasi-static method needs no finer step: each step's mean speed and acceleration
    integrate the schedule's kinetic energy exactly), else at the configured step. A coarser
    schedule is resampled so that a step stays short against what the battery can give: the
    step that reaches the SOC floor is the last one driven, and a step of an hour would take the
    SOC far below it."""
    return cycle.on_grid(grid_step_s(method, cycle, time_step_s))


def grid_step_s(method: str, cycle: DriveCycle, time_step_s: float) -> float:
    """The step of :func:`cycle_grid`'s grid (before it is shortened to fit the cycle)  [s]."""
    if method == "backward":
        native_s = cycle.uniform_step_s()
        if native_s is not None and native_s <= BACKWARD_NATIVE_MAX_STEP_S:
            return native_s
    return time_step_s


def simulate(
    method: str,
    vehicle: Vehicle,
    driver: tuple,
    grid: CycleGrid,
    keep_traces: bool = True,
    executor: str = DEFAULT_EXECUTOR,
    keep_speeds: bool = False,
) -> BatchResult:
    """Simulate N vehicles (their component and driver records) with ``method``, keeping their
    traces, or (``keep_speeds``) only their speeds, or neither."""
    if keep_traces:
        trace_bytes = vehicle_count(vehicle) * (grid.steps + 1) * len(TRACE_COLUMNS) * 8
        if trace_bytes > MAX_TRACE_BYTES:
            raise SimulationError(
                f"{grid.cycle.name}: the traces of {vehicle_count(vehicle)} vehicle(s) over {grid.steps:,} steps "
                "would take "
                f"{trace_bytes / 2**30:.1f} GiB; evsim holds at most {MAX_TRACE_BYTES / 2**30:g} GiB "
                "(raise simulation.time_step_s, shorten the cycle, or sweep without --traces)"
            )
    # numpy's floating-point warnings are not how a user learns of an overflow: a figure that
    # came out infinite or NaN makes the result invalid, and the problem says which (validity.py)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        schedule = schedule_of(grid)
        totals, rows, speeds = run(executor, method, vehicle, driver, schedule, keep_traces, keep_speeds)
        named = {name: totals[:, i] for i, name in enumerate(TOTALS)}
        trace = Trace(method, grid, rows, named["driven_rows"].astype(int)) if keep_traces else None
        driven_rows = named["driven_rows"].astype(int)
        summary = summary_from_totals(named, vehicle, grid)
        summary.update(regen_refused(summary, _regen_at_rated_acceptance_kwh(executor, method, vehicle, driver,
                                                                             schedule, grid)))  # fmt: skip
        return BatchResult(method, grid, summary, trace, speeds, driven_rows)


def _regen_at_rated_acceptance_kwh(executor, method, vehicle, driver, schedule, grid) -> np.ndarray | None:
    """The regeneration of the same drive with the pack accepting its rated charge power at
    every temperature and SOC (``battery_thermal.at_rated_acceptance``: a twin run, keeping
    nothing but its totals), or None where the pack's kind refuses none  [kWh]."""
    twin = battery_thermal.at_rated_acceptance(vehicle.battery_thermal)
    if twin is None:
        return None
    totals, _, _ = run(executor, method, vehicle._replace(battery_thermal=twin), driver, schedule, False)
    named = {name: totals[:, i] for i, name in enumerate(TOTALS)}
    return summary_from_totals(named, vehicle, grid)["regen_energy_kwh"]


def batch_j2951(result: BatchResult, vehicle: Vehicle) -> dict[str, np.ndarray]:
    """Each vehicle's SAE J2951 ratings (``drive_quality.j2951_ratings_of_batch``) of a forward
    result that kept its traces or its speeds, against the schedule, over the rows it drove."""
    grid = result.grid
    if result.trace is not None:
        speed_column = TRACE_COLUMNS.index("speed_mps")  # contiguous, as the kept speeds are (one compiled rater)
        speeds, driven_rows = np.ascontiguousarray(result.trace.rows[:, :, speed_column]), result.trace.driven_rows
    elif result.speeds_mps is not None:
        speeds, driven_rows = result.speeds_mps, result.driven_rows
    else:
        raise ValueError("neither traces nor speeds were kept for this run")
    return j2951_ratings_of_batch(grid.time_s, speeds, grid.speed_mps, driven_rows, *j2951_road_load(vehicle))
