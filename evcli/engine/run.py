"""Run a batch of vehicles over a cycle with either engine: steps, then evaluation by chunks of
vehicles (bounded memory), then summaries; full traces only when asked for."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcli.cycles import CycleGrid, DriveCycle
from evcli.engine.backward import backward_steps
from evcli.engine.forward import forward_steps
from evcli.engine.parallel import in_parallel
from evcli.engine.summary import summarize
from evcli.engine.trace import Trace, evaluate_steps
from evcli.physics.vehicle import VehicleParams

METHODS = ("backward", "forward")
ENGINES = {"backward": backward_steps, "forward": forward_steps}
EVALUATION_CHUNK_VALUES = 450_000  # values per array of an evaluation chunk: keeps the temporaries in cache


@dataclass(frozen=True)
class BatchResult:
    """Results of N vehicles with one method: summary figures as (N,) arrays, traces if kept."""

    method: str
    grid: CycleGrid
    summary: dict[str, np.ndarray]
    traces: list[Trace] | None  # one trace per chunk of vehicles

    def trace_of(self, index: int) -> dict[str, np.ndarray]:
        """The trace columns of vehicle ``index``."""
        if self.traces is None:
            raise ValueError("traces were not kept for this run")
        for trace in self.traces:
            if index < trace.count:
                return trace.vehicle(index)
            index -= trace.count
        raise IndexError(index)

    def summary_of(self, index: int) -> dict[str, float]:
        return {name: float(values[index]) for name, values in self.summary.items()}


def cycle_grid(method: str, cycle: DriveCycle, time_step_s: float) -> CycleGrid:
    """The grid an engine runs on: the forward loop at the configured step; the backward engine on
    the cycle's own samples when they are evenly spaced (the quasi-static method needs no finer
    step: each step's mean speed and acceleration integrate the schedule's kinetic energy
    exactly), else at the configured step."""
    if method == "backward":
        native_s = cycle.uniform_step_s()
        if native_s is not None:
            return cycle.on_grid(native_s)
    return cycle.on_grid(time_step_s)


def evaluation_chunk(grid: CycleGrid) -> int:
    """Vehicles evaluated together on a grid (at least 8, so that column sums run row-wise)."""
    return max(8, EVALUATION_CHUNK_VALUES // (grid.steps + 1))


def simulate(method: str, vehicle: VehicleParams, grid: CycleGrid, keep_traces: bool = True) -> BatchResult:
    """Simulate N vehicles with ``method`` ('backward' or 'forward')."""
    engine = ENGINES[method]
    # the forward loop advances the whole batch together; backward steps are computed per chunk
    loop_steps = forward_steps(vehicle, grid) if method == "forward" else None

    width = evaluation_chunk(grid)

    def evaluate_chunk(first: int) -> tuple[dict, Trace]:
        chunk = slice(first, min(first + width, vehicle.count))
        part = vehicle.take(chunk)
        steps = loop_steps.take(chunk) if loop_steps is not None else backward_steps(part, grid)
        trace = evaluate_steps(method, grid, steps, part, full=keep_traces)
        depleted = np.flatnonzero(trace.depleted_step >= 0)
        if depleted.size:  # latch the batteries that reached their floor and re-run those vehicles
            rerun = engine(part.take(depleted), grid, trace.depleted_step[depleted])
            steps = steps.with_vehicles(depleted, rerun)
            trace = evaluate_steps(method, grid, steps, part, full=keep_traces)
        return summarize(trace, part), (trace if keep_traces else None)

    done = in_parallel(evaluate_chunk, range(0, vehicle.count, width))
    summaries = [summary for summary, _ in done]
    traces = [trace for _, trace in done]
    summary = {name: np.concatenate([s[name] for s in summaries]) for name in summaries[0]}
    return BatchResult(method, grid, summary, traces if keep_traces else None)
