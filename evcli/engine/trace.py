"""One trace schema for both engines, and the step evaluation that fills it.

A trace holds arrays of shape (steps + 1, N): row 0 is the initial state (all forces and powers
zero); row k is the state at the end of step k, and its force and power columns are those acting
over step k. Energies are therefore sum(power) * dt.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from evcli import units
from evcli.cycles import CycleGrid
from evcli.physics import battery, road_load
from evcli.physics.powertrain import powertrain_flows, split_wheel_force
from evcli.physics.vehicle import VehicleParams

TRACE_COLUMNS = [
    "time_s",
    "target_speed_mps",
    "speed_mps",
    "speed_error_mps",
    "acceleration_mps2",
    "distance_m",
    "grade_pct",
    "pedal_command_frac",
    "accelerator_pos_frac",
    "brake_pos_frac",
    "aero_force_n",
    "rolling_force_n",
    "grade_force_n",
    "inertia_force_n",
    "tractive_force_n",
    "force_shortfall_n",
    "wheel_power_w",
    "motor_speed_rad_s",
    "motor_torque_nm",
    "motor_mech_power_w",
    "motor_elec_power_w",
    "motor_loss_w",
    "inverter_loss_w",
    "transmission_loss_w",
    "friction_brake_power_w",
    "regen_power_w",
    "aux_power_w",
    "battery_current_a",
    "battery_voltage_v",
    "battery_power_w",
    "battery_loss_w",
    "battery_chemical_power_w",
    "soc_pct",
]


@dataclass(frozen=True)
class StepInputs:
    """What an engine decided for every step, arrays of shape (steps, N)  [SI]."""

    start_speed_mps: np.ndarray  # speed at the start of the step (where torque limits are read)
    end_speed_mps: np.ndarray
    mean_speed_mps: np.ndarray  # distance of the step / dt
    acceleration_mps2: np.ndarray | None  # of the force balance; None: from eq. (21) solved for a
    aero_force_n: np.ndarray | None  # None: taken at the start speed (the forward loop's convention)
    rolling_force_n: np.ndarray | None
    grade_force_n: np.ndarray | None
    grade_frac: np.ndarray
    request_force_n: np.ndarray  # wheel force asked of the powertrain
    limit_speed_mps: np.ndarray
    pedal_command_frac: np.ndarray | None  # the driver's pedal; None: the request's equivalent
    can_discharge: np.ndarray  # bool: False once the battery has reached its SOC floor

    def with_vehicles(self, index, other: StepInputs) -> StepInputs:
        """These steps with the vehicles at ``index`` replaced by ``other``'s."""
        merged = {}
        for f in fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            if mine is None and theirs is None:
                merged[f.name] = None
                continue
            if mine is None or theirs is None:
                raise ValueError(f"cannot merge steps: {f.name} is missing on one side")
            shape = (np.shape(theirs)[0], np.shape(self.start_speed_mps)[1])
            values = np.array(np.broadcast_to(mine, shape))
            values[:, index] = theirs
            merged[f.name] = values
        return StepInputs(**merged)

    def take(self, index) -> StepInputs:
        """The steps of the vehicles at ``index`` (columns of every array)."""
        return StepInputs(
            *(
                None if getattr(self, f.name) is None else np.asarray(getattr(self, f.name))[:, index]
                for f in fields(self)
            )
        )


STATE_COLUMNS = ("time_s", "target_speed_mps", "speed_mps", "speed_error_mps", "distance_m", "soc_pct")


@dataclass(frozen=True)
class Trace:
    """A run of N vehicles.

    ``states`` holds the state columns (STATE_COLUMNS) with shape (steps + 1, N); ``steps`` holds
    every other column with shape (steps, N), the values over each step (row 0 of the written
    trace, the initial state, has them at zero, the terminal voltage at V_oc).
    """

    method: str
    grid: CycleGrid
    states: dict[str, np.ndarray]
    steps: dict[str, np.ndarray]
    open_circuit_voltage_v: np.ndarray  # (N,): the terminal voltage of row 0
    depleted_step: np.ndarray  # (N,) first row at which the SOC is below its floor, or -1

    @property
    def count(self) -> int:
        return int(self.states["speed_mps"].shape[1])

    def vehicle(self, index: int) -> dict[str, np.ndarray]:
        """All TRACE_COLUMNS of one vehicle, each of shape (steps + 1,), in trace order."""
        columns = {}
        for name in TRACE_COLUMNS:
            if name in self.states:
                columns[name] = np.asarray(self.states[name][:, index], dtype=float)
            else:
                first = self.open_circuit_voltage_v[index] if name == "battery_voltage_v" else 0.0
                columns[name] = np.concatenate(([first], self.steps[name][:, index]))
        return columns


def road_loads(speed_for_aero_mps, grade_frac, moving, vehicle: VehicleParams) -> tuple:
    """(aero, rolling, grade) forces of paper eqs. (18)-(20)  [N]."""
    if not np.any(grade_frac):  # a flat road: no trigonometry needed (cos 0 = 1, sin 0 = 0)
        grade_frac = 0.0
    grade_rad = road_load.grade_rad_from_frac(grade_frac)
    aero_n = road_load.aero_drag_force_n(
        speed_for_aero_mps, vehicle.air_density_kg_m3, vehicle.drag_coefficient, vehicle.frontal_area_m2
    )
    rolling_n = road_load.rolling_resistance_force_n(
        vehicle.mass_kg, vehicle.rolling_resistance_coefficient, grade_rad, moving
    )
    grade_n = np.where(moving, road_load.grade_force_n(vehicle.mass_kg, grade_rad), 0.0)
    return aero_n, rolling_n, grade_n


def _flows_and_soc(steps: StepInputs, vehicle: VehicleParams, dt_s: float, charge_limit_w) -> tuple:
    split = split_wheel_force(
        steps.request_force_n, steps.limit_speed_mps, steps.mean_speed_mps, vehicle, steps.can_discharge, charge_limit_w
    )
    flows = powertrain_flows(split, steps.mean_speed_mps, vehicle, steps.can_discharge)
    charge_as = np.cumsum(flows["battery_current_a"], axis=0) * dt_s
    return split, flows, battery.soc_frac(vehicle.initial_soc_frac, charge_as, vehicle.capacity_ah)


def _charge_limit_at_ceiling_w(flows: dict, soc: np.ndarray, vehicle: VehicleParams, dt_s: float) -> np.ndarray:
    """Charging power the battery may accept on each step so that its SOC never exceeds the top of
    its window  [W], shape (steps, N).

    The charge of a step does not depend on the SOC (V_oc is constant), so the SOC capped at the
    ceiling is the unconstrained one reflected there: S_k = C_k - max(0, max_{j<=k} (C_j - S_max)).
    The charge a step may not take, R_k - R_{k-1}, is refused; the rest is accepted, and its
    terminal power (V_oc I - R I^2) becomes that step's charge limit. The friction brakes then
    take what the battery refused.
    """
    refused = np.maximum.accumulate(np.maximum(soc - vehicle.soc_max_frac, 0.0), axis=0)
    refused_step = np.diff(refused, axis=0, prepend=0.0)
    accepted_a = flows["battery_current_a"] + refused_step * vehicle.capacity_ah * units.S_PER_H / dt_s
    accepted_w = -(vehicle.open_circuit_voltage_v * accepted_a - vehicle.internal_resistance_ohm * accepted_a**2)
    return np.where(
        refused_step > 0.0, np.clip(accepted_w, 0.0, vehicle.max_charge_power_w), vehicle.max_charge_power_w
    )


def evaluate_steps(method: str, grid: CycleGrid, steps: StepInputs, vehicle: VehicleParams, full: bool = True) -> Trace:
    """Turn an engine's per-step decisions into the trace, with the shared powertrain.

    ``full=False`` leaves out the columns that only a written trace shows (pedal positions, grade,
    acceleration, inertia force); every summary figure is still there.
    """
    dt_s = grid.time_step_s
    if steps.aero_force_n is None:
        aero_n, rolling_n, grade_n = road_loads(steps.start_speed_mps, steps.grade_frac, True, vehicle)
        steps = replace(steps, aero_force_n=aero_n, rolling_force_n=rolling_n, grade_force_n=grade_n)
    if full and steps.acceleration_mps2 is None:
        resist_n = steps.aero_force_n + steps.rolling_force_n + steps.grade_force_n
        steps = replace(steps, acceleration_mps2=(steps.request_force_n - resist_n) / vehicle.equivalent_mass_kg)
    split, flows, soc = _flows_and_soc(steps, vehicle, dt_s, vehicle.max_charge_power_w)
    if np.any(soc > vehicle.soc_max_frac):
        limit_w = _charge_limit_at_ceiling_w(flows, soc, vehicle, dt_s)
        split, flows, soc = _flows_and_soc(steps, vehicle, dt_s, limit_w)
    below = soc < vehicle.soc_min_frac
    depleted_step = np.where(below.any(axis=0), np.argmax(below, axis=0) + 1, -1)

    n = vehicle.count
    target = np.broadcast_to(grid.speed_mps[:, None], (grid.steps + 1, n))
    speed = np.empty((grid.steps + 1, n))
    speed[0] = steps.start_speed_mps[0]
    speed[1:] = steps.end_speed_mps
    distance = np.empty((grid.steps + 1, n))
    distance[0] = 0.0
    np.cumsum(steps.mean_speed_mps * dt_s, axis=0, out=distance[1:])
    soc_pct = np.empty((grid.steps + 1, n))
    soc_pct[0] = vehicle.initial_soc_frac * units.PCT_PER_FRAC
    soc_pct[1:] = soc * units.PCT_PER_FRAC
    states = {
        "time_s": np.broadcast_to(grid.time_s[:, None], (grid.steps + 1, n)),
        "target_speed_mps": target,
        "speed_mps": speed,
        "speed_error_mps": target - speed,
        "distance_m": distance,
        "soc_pct": soc_pct,
    }
    per_step = {
        "aero_force_n": steps.aero_force_n,
        "rolling_force_n": steps.rolling_force_n,
        "grade_force_n": steps.grade_force_n,
        **flows,
    }
    if full:
        pedal = steps.pedal_command_frac
        if pedal is None:
            pedal = equivalent_pedal_frac(
                steps.request_force_n, split.wanted_torque_nm, split.traction_limit_nm, vehicle
            )
        per_step.update(
            {
                "acceleration_mps2": steps.acceleration_mps2,
                "grade_pct": steps.grade_frac * units.PCT_PER_FRAC,
                "pedal_command_frac": pedal,
                "accelerator_pos_frac": np.maximum(pedal, 0.0),
                "brake_pos_frac": np.maximum(-pedal, 0.0),
                "inertia_force_n": road_load.inertia_force_n(vehicle.equivalent_mass_kg, steps.acceleration_mps2),
            }
        )
        missing = set(TRACE_COLUMNS) - set(states) - set(per_step)
        assert not missing, missing
    shape = (grid.steps, n)
    per_step = {name: np.broadcast_to(values, shape) for name, values in per_step.items()}
    return Trace(method, grid, states, per_step, vehicle.open_circuit_voltage_v, depleted_step)


def equivalent_pedal_frac(request_force_n, wanted_torque_nm, traction_limit_nm, vehicle: VehicleParams):
    """The pedal a request amounts to: torque asked over the traction limit when driving, force
    asked over the full-brake force when braking, clipped to [-1, 1]  [-]."""
    drive = np.where(traction_limit_nm > 0.0, wanted_torque_nm / np.maximum(traction_limit_nm, 1e-12), 1.0)
    pedal = np.where(request_force_n > 0.0, drive, request_force_n / vehicle.max_brake_force_n)
    return np.clip(pedal, -1.0, 1.0)
