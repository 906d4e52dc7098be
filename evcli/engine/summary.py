"""A trace's figures: energies, losses, the ledger and its residual, tracking quality, limits hit.

Each figure is an array of shape (N,), one value per vehicle, in the unit its name carries
(human units here: this is what the report and summary.json show). The energy ledger is
battery energy (from the SOC drop, eq. 17) = wheel energy + friction brakes + transmission + motor
+ inverter + battery losses + aux; the residual is what is left, also given as a share of the
battery's energy throughput (energy out + energy in).

Figures come in two stages: the *totals* of a run (sums over its steps, in time order, and a few
end values: ``TOTALS``), then the figures derived from them. A trace gives its totals with
:func:`trace_totals`; the fused sweep kernels (``fused.py``) accumulate the same totals without
keeping a trace; both end in :func:`summary_from_totals`.
"""

from __future__ import annotations

import numpy as np

from evcli import units
from evcli.cycles import CycleGrid
from evcli.drive_quality import epa_band_outside, longest_run
from evcli.engine.trace import Trace
from evcli.physics import brakes
from evcli.physics.vehicle import VehicleParams

SHORTFALL_TOLERANCE_N = 1.0  # a shortfall smaller than this is rounding, not a limit
POWER_LIMIT_BAND = 0.005  # within 0.5 % of the eq. (15) limit counts as at it (the forward loop predicts it)
SEQUENTIAL_SUM_MIN_COLUMNS = 8

# sums over the steps of a power [W] (times dt: energy) or a force times the step's distance [J]
POWER_SUMS = (
    "battery_out_w",  # max(chemical power, 0)
    "battery_in_w",  # max(-chemical power, 0)
    "battery_power_w",
    "regen_power_w",
    "wheel_power_w",
    "wheel_traction_w",  # max(wheel power, 0)
    "available_braking_w",  # paper eq. (4)'s integrand
    "motor_loss_w",
    "inverter_loss_w",
    "transmission_loss_w",
    "battery_loss_w",
    "friction_brake_power_w",
    "aux_power_w",
    "mech_out_w",  # max(motor mechanical power, 0)
    "mech_in_w",  # max(-motor mechanical power, 0)
)
WORK_SUMS = ("aero_work_j", "rolling_work_j", "grade_work_j", "shortfall_work_j")
END_VALUES = (
    "initial_soc_pct",
    "final_soc_pct",
    "initial_speed_mps",
    "final_speed_mps",
    "distance_m",
    "speed_error_sq_sum_kmh2",  # over every row, the initial one included
    "speed_error_max_kmh",
    "epa_outside_rows",
    "epa_longest_rows",
    "epa_excursions",
    "shortfall_steps",  # steps with a shortfall above SHORTFALL_TOLERANCE_N
    "shortfall_max_n",
    "first_shortfall_row",  # -1: none
    "depleted_row",  # first row with the SOC below its floor, -1: never
    "depleted_distance_m",  # distance at that row (0 if never)
    "power_capped_steps",  # steps at the eq. (15) discharge limit (within POWER_LIMIT_BAND)
)
TOTALS = POWER_SUMS + WORK_SUMS + END_VALUES

LOSS_COLUMNS = {
    "motor_loss_kwh": "motor_loss_w",
    "inverter_loss_kwh": "inverter_loss_w",
    "transmission_loss_kwh": "transmission_loss_w",
    "battery_loss_kwh": "battery_loss_w",
    "friction_brake_kwh": "friction_brake_power_w",
}


def column_sum(values: np.ndarray) -> np.ndarray:
    """Sum down the time axis of a (T, N) array, always in time order, so that a vehicle gets the
    same bits alone or in a batch. numpy sums a single contiguous column pairwise but several
    columns row by row; narrow arrays are therefore accumulated explicitly (a test checks that the
    two agree bit for bit)."""
    if values.shape[1] < SEQUENTIAL_SUM_MIN_COLUMNS:
        return np.add.accumulate(values, axis=0)[-1]
    return np.add.reduce(values, axis=0)


def summarize(trace: Trace, vehicle: VehicleParams) -> dict[str, np.ndarray]:
    """Every summary figure of a trace of N vehicles, each an (N,) array."""
    return summary_from_totals(trace_totals(trace, vehicle), vehicle, trace.grid)


def trace_totals(trace: Trace, vehicle: VehicleParams) -> dict[str, np.ndarray]:
    """The TOTALS of a trace of N vehicles, each an (N,) array."""
    c = {**trace.states, **trace.steps}
    chemical_w, wheel_w, mech_w = c["battery_chemical_power_w"], c["wheel_power_w"], c["motor_mech_power_w"]
    powers = {
        "battery_out_w": np.maximum(chemical_w, 0.0),
        "battery_in_w": np.maximum(-chemical_w, 0.0),
        "battery_power_w": c["battery_power_w"],
        "regen_power_w": c["regen_power_w"],
        "wheel_power_w": wheel_w,
        "wheel_traction_w": np.maximum(wheel_w, 0.0),
        "available_braking_w": brakes.available_braking_power_w(wheel_w),
        **{column: c[column] for column in LOSS_COLUMNS.values()},
        "aux_power_w": c["aux_power_w"],
        "mech_out_w": np.maximum(mech_w, 0.0),
        "mech_in_w": np.maximum(-mech_w, 0.0),
    }
    totals = {name: column_sum(values) for name, values in powers.items()}
    step_m = np.diff(c["distance_m"], axis=0)
    shortfall_n = c["force_shortfall_n"]
    works = {"aero_work_j": "aero_force_n", "rolling_work_j": "rolling_force_n", "grade_work_j": "grade_force_n"}
    totals.update({name: column_sum(c[column] * step_m) for name, column in works.items()})
    totals["shortfall_work_j"] = column_sum(shortfall_n * step_m)

    error_kmh = c["speed_error_mps"] * units.KMH_PER_MPS
    outside = epa_band_outside(c["speed_mps"], trace.grid.speed_mps, trace.grid.time_step_s)
    short = shortfall_n > SHORTFALL_TOLERANCE_N
    depleted = trace.depleted_step
    distance = c["distance_m"][np.clip(depleted, 0, None), np.arange(trace.count)]
    totals.update(
        {
            "initial_soc_pct": c["soc_pct"][0],
            "final_soc_pct": c["soc_pct"][-1],
            "initial_speed_mps": c["speed_mps"][0],
            "final_speed_mps": c["speed_mps"][-1],
            "distance_m": c["distance_m"][-1],
            "speed_error_sq_sum_kmh2": column_sum(error_kmh**2),
            "speed_error_max_kmh": np.max(np.abs(error_kmh), axis=0),
            "epa_outside_rows": outside.sum(axis=0).astype(float),
            "epa_longest_rows": longest_run(outside).astype(float),
            "epa_excursions": np.sum(np.diff(outside.astype(np.int8), axis=0, prepend=0) == 1, axis=0).astype(float),
            "shortfall_steps": short.sum(axis=0).astype(float),
            "shortfall_max_n": shortfall_n.max(axis=0),
            "first_shortfall_row": np.where(short.any(axis=0), np.argmax(short, axis=0) + 1, -1).astype(float),
            "depleted_row": depleted.astype(float),
            "depleted_distance_m": np.where(depleted >= 0, distance, 0.0),
            "power_capped_steps": (c["battery_power_w"] >= vehicle.max_discharge_power_w * (1.0 - POWER_LIMIT_BAND))
            .sum(axis=0)
            .astype(float),
        }
    )
    return totals


def summary_from_totals(t: dict[str, np.ndarray], vehicle: VehicleParams, grid: CycleGrid) -> dict[str, np.ndarray]:
    """Every summary figure from a run's TOTALS, each an (N,) array."""
    dt_s = grid.time_step_s
    count = len(t["distance_m"])

    def energy_kwh(name: str) -> np.ndarray:
        return units.j_to_kwh(t[name] * dt_s)

    distance_km = t["distance_m"] / units.M_PER_KM
    capacity_kwh = vehicle.capacity_ah * vehicle.open_circuit_voltage_v / units.W_PER_KW
    net_kwh = (t["initial_soc_pct"] - t["final_soc_pct"]) / units.PCT_PER_FRAC * capacity_kwh
    out = {
        "distance_km": distance_km,
        "duration_s": np.full(count, grid.cycle.duration_s),
        "initial_soc_pct": t["initial_soc_pct"],
        "final_soc_pct": t["final_soc_pct"],
        "soc_drop_pct": t["initial_soc_pct"] - t["final_soc_pct"],
        "battery_energy_out_kwh": energy_kwh("battery_out_w"),
        "battery_energy_in_kwh": energy_kwh("battery_in_w"),
        "net_battery_energy_kwh": net_kwh,
        "net_terminal_energy_kwh": energy_kwh("battery_power_w"),
        "regen_energy_kwh": energy_kwh("regen_power_w"),
        "wheel_energy_kwh": energy_kwh("wheel_power_w"),
        "wheel_traction_energy_kwh": energy_kwh("wheel_traction_w"),
        "available_braking_energy_kwh": energy_kwh("available_braking_w"),  # paper eq. (4)
        **{name: energy_kwh(column) for name, column in LOSS_COLUMNS.items()},
        "aux_energy_kwh": energy_kwh("aux_power_w"),
        "motor_mech_out_kwh": energy_kwh("mech_out_w"),
        "motor_mech_in_kwh": energy_kwh("mech_in_w"),
    }
    out["regen_efficiency_pct"] = (
        brakes.regen_efficiency(out["regen_energy_kwh"], out["available_braking_energy_kwh"]) * units.PCT_PER_FRAC
    )  # paper eq. (3)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_km = np.where(distance_km > 0, net_kwh / distance_km, np.nan)
    out["consumption_kwh_per_100km"] = per_km * 100.0
    out["consumption_wh_per_mi"] = per_km * units.W_PER_KW * units.M_PER_MI / units.M_PER_KM
    usable_kwh = (vehicle.soc_max_frac - vehicle.soc_min_frac) * capacity_kwh
    with np.errstate(divide="ignore", invalid="ignore"):
        out["range_km"] = np.where(per_km > 0, usable_kwh / per_km, np.nan)
    ledger_kwh = out["wheel_energy_kwh"] + sum(out[name] for name in LOSS_COLUMNS) + out["aux_energy_kwh"]
    out["ledger_residual_kwh"] = net_kwh - ledger_kwh
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.maximum(out["battery_energy_out_kwh"] + out["battery_energy_in_kwh"], 1e-12)
    out["ledger_residual_pct"] = out["ledger_residual_kwh"] / scale * units.PCT_PER_FRAC
    out.update(_mechanics(t, vehicle, out["wheel_energy_kwh"]))
    out.update(_tracking(t, grid))
    out.update(_limits(t, grid))
    # eq. (15) caps the discharge power, so the terminal voltage never falls below its minimum:
    # the time spent at that cap is when the battery, not the motor, limited the vehicle
    out["battery_power_limited_s"] = t["power_capped_steps"] * dt_s
    return out


def _mechanics(t: dict, vehicle: VehicleParams, wheel_kwh: np.ndarray) -> dict[str, np.ndarray]:
    """Where the wheel energy went: road-load work and the change of kinetic energy  [kWh]."""
    out = {name.replace("_j", "_kwh"): units.j_to_kwh(t[name]) for name in WORK_SUMS[:3]}
    speed_start, speed_end = t["initial_speed_mps"], t["final_speed_mps"]
    out["kinetic_change_kwh"] = units.j_to_kwh(0.5 * vehicle.equivalent_mass_kg * (speed_end**2 - speed_start**2))
    out["shortfall_energy_kwh"] = units.j_to_kwh(t["shortfall_work_j"])
    out["mechanical_residual_kwh"] = (
        wheel_kwh
        + out["shortfall_energy_kwh"]
        - (out["aero_work_kwh"] + out["rolling_work_kwh"] + out["grade_work_kwh"] + out["kinetic_change_kwh"])
    )
    return out


def _tracking(t: dict, grid: CycleGrid) -> dict[str, np.ndarray]:
    rows = grid.steps + 1
    dt_s = grid.time_step_s
    return {
        "speed_rms_error_kmh": np.sqrt(t["speed_error_sq_sum_kmh2"] / rows),
        "speed_max_error_kmh": t["speed_error_max_kmh"],
        "epa_band_outside_s": t["epa_outside_rows"] * dt_s,
        "epa_band_inside_pct": (1.0 - t["epa_outside_rows"] / rows) * units.PCT_PER_FRAC,
        "epa_longest_excursion_s": t["epa_longest_rows"] * dt_s,
        "epa_excursions": t["epa_excursions"],
        "distance_short_km": (grid.distance_m[-1] - t["distance_m"]) / units.M_PER_KM,
    }


def _limits(t: dict, grid: CycleGrid) -> dict[str, np.ndarray]:
    time_s = grid.time_s
    first, depleted = t["first_shortfall_row"].astype(int), t["depleted_row"].astype(int)
    return {
        "shortfall_time_s": t["shortfall_steps"] * grid.time_step_s,
        "shortfall_max_n": t["shortfall_max_n"],
        "first_shortfall_time_s": np.where(first >= 0, time_s[np.clip(first, 0, None)], np.nan),
        "soc_floor_time_s": np.where(depleted >= 0, time_s[np.clip(depleted, 0, None)], np.nan),
        "soc_floor_distance_km": np.where(depleted >= 0, t["depleted_distance_m"] / units.M_PER_KM, np.nan),
    }
