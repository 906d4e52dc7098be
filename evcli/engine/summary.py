"""A run's figures from its totals: energies, losses, the ledger and its residual, tracking
quality, limits hit, and the SOC floor.

Each figure is an array of shape (N,), one value per vehicle, in the unit its name carries
(human units here: this is what the report and summary.json show). The energy ledger is
battery energy (from the SOC drop, eq. 17) = wheel energy + friction brakes + transmission + motor
+ inverter + battery losses + aux; the residual is what is left, also given as a share of the
battery's energy throughput (energy out + energy in).

Every figure covers what was driven: a battery that reaches its SOC floor ends the drive there
(``engine.step``), and the range is then the distance driven, not a projection.
"""

from __future__ import annotations

import numpy as np

from evcli import units
from evcli.engine.records import Vehicle
from evcli.inputs.cycles import CycleGrid
from evcli.physics import battery, battery_thermal, brakes, powertrain

LOSS_COLUMNS = {
    "motor_loss_kwh": "motor_loss_w",
    "inverter_loss_kwh": "inverter_loss_w",
    "transmission_loss_kwh": "transmission_loss_w",
    "battery_loss_kwh": "battery_loss_w",
    "friction_brake_kwh": "friction_brake_power_w",
}
WORK_SUMS = ("aero_work_j", "rolling_work_j", "grade_work_j", "shortfall_work_j")


def summary_from_totals(t: dict[str, np.ndarray], vehicle: Vehicle, grid: CycleGrid) -> dict[str, np.ndarray]:
    """Every summary figure from a run's TOTALS, each an (N,) array."""
    dt_s = grid.time_step_s
    b = vehicle.battery
    depleted_row = t["depleted_row"].astype(int)
    reached_floor = depleted_row >= 0

    def energy_kwh(name: str) -> np.ndarray:
        return units.j_to_kwh(t[name] * dt_s)

    distance_km = t["distance_m"] / units.M_PER_KM
    # the battery's side of the ledger: the SOC drop (charge counting, eq. 17) as chemical energy
    net_kwh = battery.energy_between_kwh(
        b, t["final_soc_pct"] / units.PCT_PER_FRAC, t["initial_soc_pct"] / units.PCT_PER_FRAC
    )
    out = {
        "distance_km": distance_km,
        "duration_s": np.where(reached_floor, grid.time_s[np.maximum(depleted_row, 0)], grid.cycle.duration_s),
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
    # from the wall: the net battery energy put back through the charger (NaN: no charger given)
    charger = vehicle.charger.efficiency
    out["wall_energy_kwh"] = net_kwh / charger
    out["wall_consumption_kwh_per_100km"] = out["consumption_kwh_per_100km"] / charger
    out["wall_consumption_wh_per_mi"] = out["consumption_wh_per_mi"] / charger
    usable_kwh = battery.energy_between_kwh(b, b.soc_min_frac, b.soc_max_frac)
    with np.errstate(divide="ignore", invalid="ignore"):
        projected_km = np.where(per_km > 0, usable_kwh / per_km, np.nan)
    # the range: the distance at the floor where the drive reached it, else the usable window
    # projected at this run's consumption
    out["range_km"] = np.where(reached_floor, t["depleted_distance_m"] / units.M_PER_KM, projected_km)
    out["range_at_soc_floor"] = reached_floor.astype(float)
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
    out.update(_battery_heat(t, vehicle, out["battery_loss_kwh"], dt_s))
    out["hvac_energy_kwh"] = energy_kwh("hvac_power_w")  # the cabin's (physics.cabin), in aux_energy_kwh
    out["cabin_start_c"], out["cabin_end_c"] = vehicle.cabin.start_k - units.ZERO_CELSIUS_K, t["cabin_end_c"]
    return out


def regen_refused(summary: dict[str, np.ndarray], available_kwh: np.ndarray | None) -> dict[str, np.ndarray]:
    """The regeneration the pack's charge-acceptance map refused: the regeneration of the same
    drive at the rated acceptance (``available_kwh``; None: the pack refuses none, it is this
    run's) less this run's, in kWh and as a share of that available  [kWh, %]."""
    regen_kwh = summary["regen_energy_kwh"]
    available_kwh = regen_kwh if available_kwh is None else available_kwh
    refused_kwh = available_kwh - regen_kwh
    share_pct = np.where(available_kwh > 0.0, refused_kwh / np.maximum(available_kwh, 1e-300), 0.0)
    return {
        "regen_available_kwh": available_kwh,
        "regen_refused_kwh": refused_kwh,
        "regen_refused_pct": share_pct * units.PCT_PER_FRAC,
    }


def _battery_heat(t: dict, vehicle: Vehicle, battery_loss_kwh: np.ndarray, dt_s: float) -> dict[str, np.ndarray]:
    """Where the pack's heat went (``physics.battery_thermal``): its resistive loss and its
    heater's heat (a chiller's taken away) were stored as its temperature rose, C (T_end -
    T_start), or given to the ambient; the thermal management's electrical draw is among the
    auxiliaries. An isothermal pack gives all of its loss to the ambient  [kWh, C]."""
    to_ambient_kwh = units.j_to_kwh(t["battery_to_ambient_w"] * dt_s)
    start_k, end_k = vehicle.battery_thermal.start_k, t["battery_end_c"] + units.ZERO_CELSIUS_K
    stored_kwh = units.j_to_kwh(battery_thermal.heat_stored_j(vehicle.battery_thermal, start_k, end_k))
    return {
        "battery_heat_to_ambient_kwh": to_ambient_kwh,
        "battery_heat_stored_kwh": stored_kwh,
        "battery_management_energy_kwh": units.j_to_kwh(t["battery_management_power_w"] * dt_s),
        "battery_management_heat_kwh": stored_kwh + to_ambient_kwh - battery_loss_kwh,
        "battery_start_c": start_k - units.ZERO_CELSIUS_K,
        "battery_end_c": t["battery_end_c"],
        "battery_max_c": t["battery_max_c"],
    }


def _mechanics(t: dict, vehicle: Vehicle, wheel_kwh: np.ndarray) -> dict[str, np.ndarray]:
    """Where the wheel energy went: road-load work and the change of kinetic energy  [kWh]."""
    out = {name.replace("_j", "_kwh"): units.j_to_kwh(t[name]) for name in WORK_SUMS[:3]}
    speed_start, speed_end = t["initial_speed_mps"], t["final_speed_mps"]
    out["kinetic_change_kwh"] = units.j_to_kwh(0.5 * vehicle.body.equivalent_mass_kg * (speed_end**2 - speed_start**2))
    out["shortfall_energy_kwh"] = units.j_to_kwh(t["shortfall_work_j"])
    out["mechanical_residual_kwh"] = (
        wheel_kwh
        + out["shortfall_energy_kwh"]
        - (out["aero_work_kwh"] + out["rolling_work_kwh"] + out["grade_work_kwh"] + out["kinetic_change_kwh"])
    )
    return out


def _tracking(t: dict, grid: CycleGrid) -> dict[str, np.ndarray]:
    rows = t["driven_rows"]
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
        "shortfall_longest_s": t["shortfall_longest_steps"] * grid.time_step_s,
        "shortfall_max_n": t["shortfall_max_n"],
        "first_shortfall_time_s": np.where(first >= 0, time_s[np.clip(first, 0, None)], np.nan),
        "soc_floor_time_s": np.where(depleted >= 0, time_s[np.clip(depleted, 0, None)], np.nan),
        "soc_floor_distance_km": np.where(depleted >= 0, t["depleted_distance_m"] / units.M_PER_KM, np.nan),
        # what the schedule still held when the drive ended at the floor
        "undriven_schedule_km": np.where(
            depleted >= 0, (grid.distance_m[-1] - grid.distance_m[np.clip(depleted, 0, None)]) / units.M_PER_KM, 0.0
        ),
        "undriven_schedule_s": np.where(depleted >= 0, time_s[-1] - time_s[np.clip(depleted, 0, None)], 0.0),
    }


ENVELOPE_SPEEDS_RAD_S = np.linspace(0.0, 2500.0, 25001)  # to 24,000 rpm, beyond any traction motor


def motor_peaks(motor) -> tuple[float, float]:
    """(peak torque [N m], peak power [W]) of one vehicle's motor record, read off the envelope its
    kind defines."""
    envelope_nm = powertrain.motor_torque_limit_nm(motor, ENVELOPE_SPEEDS_RAD_S)
    return float(np.max(envelope_nm)), float(np.max(envelope_nm * ENVELOPE_SPEEDS_RAD_S))


def motor_efficiency_pct(motor, speed_rad_s: np.ndarray, torque_nm: np.ndarray) -> np.ndarray:
    """One vehicle's motor (its record) at operating points: its own efficiency, as its kind's loss
    gives it: T w / (T w + loss) motoring, (|T w| - loss) / |T w| generating; NaN outside the
    envelope and where T w is 0 (no power to speak of)  [%]."""
    speed_rad_s, torque_nm = np.broadcast_arrays(np.asarray(speed_rad_s, float), np.asarray(torque_nm, float))
    mech_w = torque_nm * speed_rad_s
    loss_w = powertrain.motor_loss_w(motor, torque_nm, speed_rad_s)
    inside = (np.abs(torque_nm) <= powertrain.motor_torque_limit_nm(motor, speed_rad_s)) & (mech_w != 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        efficiency = np.where(mech_w > 0.0, mech_w / (mech_w + loss_w), (-mech_w - loss_w) / -mech_w)
    return np.where(inside, efficiency * units.PCT_PER_FRAC, np.nan)


AT_LIMIT_BAND = 0.005  # a torque within 0.5 % of the envelope counts as at it


def power_figures(trace: dict[str, np.ndarray], vehicle: Vehicle) -> dict[str, float]:
    """One vehicle's battery power and current (peak and RMS over the drive's time, charging
    peaks apart), its C-rate, the time its motor drove at its torque or its power limit, the
    drivetrain's efficiency while driving and the motor's top speed, from the rows of its trace
    it drove (``vehicle``: its records, N = 1)  [kW, A, 1/h, s, %, rpm]."""
    dt_s = np.diff(trace["time_s"])
    power_w, current_a = trace["battery_power_w"][1:], trace["battery_current_a"][1:]  # row 0: nothing flowed
    duration_s = max(float(dt_s.sum()), 1e-300)

    def rms(values: np.ndarray) -> float:
        with np.errstate(over="ignore", invalid="ignore"):  # beyond a float: inf, which the outputs show as n/a
            return float(np.sqrt((values * values * dt_s).sum() / duration_s))

    def peak(values: np.ndarray) -> float:
        return float(np.max(values, initial=0.0))

    capacity_ah = float(vehicle.battery.capacity_ah[0])
    speed_rad_s, torque_nm = trace["motor_speed_rad_s"][1:], trace["motor_torque_nm"][1:]
    envelope_nm = powertrain.motor_torque_limit_nm(vehicle.motor, speed_rad_s)
    peak_torque_nm, _ = motor_peaks(vehicle.motor)
    at_envelope = (torque_nm > 0.0) & (torque_nm >= envelope_nm * (1.0 - AT_LIMIT_BAND))
    torque_region = envelope_nm >= peak_torque_nm * (1.0 - AT_LIMIT_BAND)  # below base speed: the torque limits
    dc_drive_w = power_w - trace["aux_power_w"][1:]  # into the inverter (and its drive-on loss)
    wheel_w = trace["wheel_power_w"][1:]
    drive_j = float((np.maximum(dc_drive_w, 0.0) * dt_s).sum())
    return {
        "battery_power_peak_kw": peak(power_w) / units.W_PER_KW,
        "battery_charge_power_peak_kw": peak(-power_w) / units.W_PER_KW,
        "battery_power_rms_kw": rms(power_w) / units.W_PER_KW,
        "battery_current_peak_a": peak(current_a),
        "battery_charge_current_peak_a": peak(-current_a),
        "battery_current_rms_a": rms(current_a),
        "c_rate_peak_per_h": peak(np.abs(current_a)) / capacity_ah,
        "c_rate_rms_per_h": rms(current_a) / capacity_ah,
        "motor_torque_limited_s": float(dt_s[at_envelope & torque_region].sum()),
        "motor_power_limited_s": float(dt_s[at_envelope & ~torque_region].sum()),
        "drivetrain_efficiency_pct": float((np.maximum(wheel_w, 0.0) * dt_s).sum()) / drive_j * units.PCT_PER_FRAC
        if drive_j > 0.0
        else float("nan"),
        "motor_speed_max_rpm": peak(np.abs(speed_rad_s)) * units.RPM_PER_RAD_S,
    }
