"""A trace's figures: energies, losses, the ledger and its residual, tracking quality, limits hit.

Each figure is an array of shape (N,), one value per vehicle, in the unit its name carries
(human units here: this is what the report and summary.json show). The energy ledger is
battery energy (from the SOC drop, eq. 17) = wheel energy + friction brakes + transmission + motor
+ inverter + battery losses + aux; the residual is what is left, also given as a share of the
battery's energy throughput (energy out + energy in).
"""

from __future__ import annotations

import numpy as np

from evcli import units
from evcli.drive_quality import epa_band_outside, longest_run
from evcli.engine.trace import Trace
from evcli.physics import brakes
from evcli.physics.vehicle import VehicleParams

SHORTFALL_TOLERANCE_N = 1.0  # a shortfall smaller than this is rounding, not a limit
POWER_LIMIT_BAND = 0.005  # within 0.5 % of the eq. (15) limit counts as at it (the forward loop predicts it)


def column_sum(values: np.ndarray) -> np.ndarray:
    """Sum down the time axis of a (T, N) array, always in time order, so that a vehicle gets the
    same bits alone or in a batch. numpy sums a single contiguous column pairwise but several
    columns row by row; narrow arrays are therefore accumulated explicitly (a test checks that the
    two agree bit for bit)."""
    if values.shape[1] < SEQUENTIAL_SUM_MIN_COLUMNS:
        return np.add.accumulate(values, axis=0)[-1]
    return np.add.reduce(values, axis=0)


SEQUENTIAL_SUM_MIN_COLUMNS = 8


LOSS_COLUMNS = {
    "motor_loss_kwh": "motor_loss_w",
    "inverter_loss_kwh": "inverter_loss_w",
    "transmission_loss_kwh": "transmission_loss_w",
    "battery_loss_kwh": "battery_loss_w",
    "friction_brake_kwh": "friction_brake_power_w",
}


def summarize(trace: Trace, vehicle: VehicleParams) -> dict[str, np.ndarray]:
    """Every summary figure of a trace of N vehicles, each an (N,) array."""
    c = {**trace.states, **trace.steps}
    dt_s = trace.grid.time_step_s

    def energy_kwh(power_w) -> np.ndarray:
        return units.j_to_kwh(column_sum(power_w) * dt_s)

    distance_km = c["distance_m"][-1] / units.M_PER_KM
    soc_pct = c["soc_pct"]
    capacity_kwh = vehicle.capacity_ah * vehicle.open_circuit_voltage_v / units.W_PER_KW
    net_kwh = (soc_pct[0] - soc_pct[-1]) / units.PCT_PER_FRAC * capacity_kwh
    chemical_w = c["battery_chemical_power_w"]
    wheel_w = c["wheel_power_w"]
    out = {
        "distance_km": distance_km,
        "duration_s": np.full(trace.count, trace.grid.cycle.duration_s),
        "initial_soc_pct": soc_pct[0],
        "final_soc_pct": soc_pct[-1],
        "soc_drop_pct": soc_pct[0] - soc_pct[-1],
        "battery_energy_out_kwh": energy_kwh(np.maximum(chemical_w, 0.0)),
        "battery_energy_in_kwh": energy_kwh(np.maximum(-chemical_w, 0.0)),
        "net_battery_energy_kwh": net_kwh,
        "net_terminal_energy_kwh": energy_kwh(c["battery_power_w"]),
        "regen_energy_kwh": energy_kwh(c["regen_power_w"]),
        "wheel_energy_kwh": energy_kwh(wheel_w),
        "wheel_traction_energy_kwh": energy_kwh(np.maximum(wheel_w, 0.0)),
        "available_braking_energy_kwh": energy_kwh(brakes.available_braking_power_w(wheel_w)),  # paper eq. (4)
        **{name: energy_kwh(c[column]) for name, column in LOSS_COLUMNS.items()},
        "aux_energy_kwh": energy_kwh(c["aux_power_w"]),
        "motor_mech_out_kwh": energy_kwh(np.maximum(c["motor_mech_power_w"], 0.0)),
        "motor_mech_in_kwh": energy_kwh(np.maximum(-c["motor_mech_power_w"], 0.0)),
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
    out.update(_mechanics(trace, vehicle, dt_s))
    out.update(_tracking(trace, dt_s))
    out.update(_limits(trace, dt_s))
    # eq. (15) caps the discharge power, so the terminal voltage never falls below its minimum:
    # the time spent at that cap is when the battery, not the motor, limited the vehicle
    at_cap = c["battery_power_w"] >= vehicle.max_discharge_power_w * (1.0 - POWER_LIMIT_BAND)
    out["battery_power_limited_s"] = at_cap.sum(axis=0) * dt_s
    return out


def _mechanics(trace: Trace, vehicle: VehicleParams, dt_s: float) -> dict[str, np.ndarray]:
    """Where the wheel energy went: road-load work and the change of kinetic energy  [kWh]."""
    c = {**trace.states, **trace.steps}
    step_m = np.diff(c["distance_m"], axis=0)
    work = {
        "aero_work_kwh": c["aero_force_n"],
        "rolling_work_kwh": c["rolling_force_n"],
        "grade_work_kwh": c["grade_force_n"],
    }
    out = {name: units.j_to_kwh(column_sum(force_n * step_m)) for name, force_n in work.items()}
    speed = c["speed_mps"]
    out["kinetic_change_kwh"] = units.j_to_kwh(0.5 * vehicle.equivalent_mass_kg * (speed[-1] ** 2 - speed[0] ** 2))
    out["shortfall_energy_kwh"] = units.j_to_kwh(column_sum(c["force_shortfall_n"] * step_m))
    wheel_kwh = units.j_to_kwh(column_sum(c["wheel_power_w"]) * dt_s)
    out["mechanical_residual_kwh"] = (
        wheel_kwh
        + out["shortfall_energy_kwh"]
        - (out["aero_work_kwh"] + out["rolling_work_kwh"] + out["grade_work_kwh"] + out["kinetic_change_kwh"])
    )
    return out


def _tracking(trace: Trace, dt_s: float) -> dict[str, np.ndarray]:
    c = trace.states
    error_kmh = c["speed_error_mps"] * units.KMH_PER_MPS
    outside = epa_band_outside(c["speed_mps"], trace.grid.speed_mps, dt_s)
    samples = outside.shape[0]
    schedule_m = trace.grid.distance_m[-1]
    return {
        "speed_rms_error_kmh": np.sqrt(column_sum(error_kmh**2) / error_kmh.shape[0]),
        "speed_max_error_kmh": np.max(np.abs(error_kmh), axis=0),
        "epa_band_outside_s": outside.sum(axis=0) * dt_s,
        "epa_band_inside_pct": (1.0 - outside.sum(axis=0) / samples) * units.PCT_PER_FRAC,
        "epa_longest_excursion_s": longest_run(outside) * dt_s,
        "epa_excursions": np.sum(np.diff(outside.astype(np.int8), axis=0, prepend=0) == 1, axis=0).astype(float),
        "distance_short_km": (schedule_m - c["distance_m"][-1]) / units.M_PER_KM,
    }


def _limits(trace: Trace, dt_s: float) -> dict[str, np.ndarray]:
    c = trace.states
    shortfall_n = trace.steps["force_shortfall_n"]
    short = shortfall_n > SHORTFALL_TOLERANCE_N
    time_s = c["time_s"][:, 0]
    first = np.where(short.any(axis=0), time_s[np.argmax(short, axis=0) + 1], np.nan)
    depleted = trace.depleted_step
    index = np.clip(depleted, 0, len(time_s) - 1)
    distance = c["distance_m"][index, np.arange(trace.count)]
    return {
        "shortfall_time_s": short.sum(axis=0) * dt_s,
        "shortfall_max_n": shortfall_n.max(axis=0),
        "first_shortfall_time_s": first,
        "soc_floor_time_s": np.where(depleted >= 0, time_s[index], np.nan),
        "soc_floor_distance_km": np.where(depleted >= 0, distance / units.M_PER_KM, np.nan),
    }
