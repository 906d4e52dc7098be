"""Backward (quasi-static) engine: the cycle's speed sets the forces and the energy follows.

numpy over the whole trace and the whole batch at once; no Python loop over time. Each step is
taken at its mean speed with its mean acceleration, so the kinetic energy of the schedule is
integrated exactly. Where the powertrain cannot meet the demand the shortfall is recorded in
``force_shortfall_n`` (the speed trace stays the cycle's: a backward model cannot fall behind).
At a standstill the brakes hold the car and nothing is asked of the powertrain.
"""

from __future__ import annotations

import numpy as np

from evcli.cycles import CycleGrid
from evcli.engine.trace import StepInputs, road_loads
from evcli.physics.vehicle import VehicleParams


def schedule_kinematics(grid: CycleGrid) -> tuple:
    """Each step of the schedule: (start, end, mean speed [m/s], acceleration [m/s^2], mean grade
    [-]), arrays of shape (steps,)."""
    start, end = grid.speed_mps[:-1], grid.speed_mps[1:]
    mean = 0.5 * (start + end)
    accel = (end - start) / grid.time_step_s
    grade = 0.5 * (grid.grade_frac[:-1] + grid.grade_frac[1:])
    return start, end, mean, accel, grade


def schedule_request_n(vehicle: VehicleParams, grid: CycleGrid) -> tuple:
    """Wheel force the schedule demands on each step, paper eq. (21), and its parts  [N].

    Returns (start, end, mean speed, acceleration, grade, aero, rolling, grade force, request),
    arrays of shape (steps, N) (or broadcastable to it).
    """
    start, end, mean, accel, grade = (x[:, None] for x in schedule_kinematics(grid))
    moving = mean > 0.0
    aero, rolling, grade_n = road_loads(mean, grade, moving, vehicle)
    request = np.where(moving, vehicle.equivalent_mass_kg * accel + aero + rolling + grade_n, 0.0)
    return start, end, mean, accel, grade, aero, rolling, grade_n, request


def backward_steps(vehicle: VehicleParams, grid: CycleGrid, latch_step=None) -> StepInputs:
    """The backward engine's steps for N vehicles, shape (steps, N).

    ``latch_step`` (N,) is the first step on which each battery may no longer discharge (its SOC
    floor was reached); ``None`` means never.
    """
    shape = (grid.steps, vehicle.count)
    start, end, mean, accel, grade, aero, rolling, grade_n, request = (
        np.broadcast_to(x, shape) for x in schedule_request_n(vehicle, grid)
    )
    if latch_step is None:
        can_discharge = np.ones(shape, dtype=bool)
    else:
        can_discharge = np.arange(grid.steps)[:, None] < np.asarray(latch_step)[None, :]
    return StepInputs(start, end, mean, accel, aero, rolling, grade_n, grade, request, mean, None, can_discharge)
