"""How well a driven speed trace follows its schedule: the EPA speed band (40 CFR 86.115) and
the SAE J2951 drive-quality ratings.

At each time the driven speed must lie within [lowest schedule speed within t +/- 1 s - 2 mph,
highest schedule speed within t +/- 1 s + 2 mph]. The J2951 ratings compare the driven trace with
the schedule by the energy a vehicle of the given road load and test mass would need for each.
See docs/drive-quality.md.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from evcli import units
from evcli.physics.components import CoastdownRoadLoad
from evcli.smoothing import centred_mean

EPA_TOLERANCE_MPS = units.mph_to_mps(2.0)
EPA_WINDOW_S = 1.0


def epa_band_mps(schedule_speed_mps: np.ndarray, time_step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) EPA speed band on a uniform grid of the schedule  [m/s], shape like the input."""
    # a window wider than the schedule covers all of it: no need to pad further (a 1e-9 s step
    # would otherwise ask for a pad of a billion samples)
    half = min(max(round(EPA_WINDOW_S / time_step_s), 0), len(schedule_speed_mps))
    padded = np.pad(schedule_speed_mps, half, mode="edge")
    windows = sliding_window_view(padded, 2 * half + 1)
    lower = np.maximum(windows.min(axis=1) - EPA_TOLERANCE_MPS, 0.0)
    upper = windows.max(axis=1) + EPA_TOLERANCE_MPS
    return lower, upper


J2951_STEP_S = 0.1  # both traces are resampled to 10 Hz
J2951_STANDSTILL_MPS = 0.03  # a smoothed speed at or below this is 0
J2951_ROTATING_SHARE = 0.015  # M_e = 1.015 ETW: 1.5 % for the rotating inertia
J2951_RATINGS = ("er_pct", "dr_pct", "eer_pct", "ascr_pct", "iwr_pct", "rmsse_kmh")


def _j2951_smoothed(speed_mps: np.ndarray) -> np.ndarray:
    """Two passes of a centred 5-point moving average (the window narrowing symmetrically at the
    two ends), then speeds at or below J2951_STANDSTILL_MPS set to 0."""
    speed_mps = centred_mean(centred_mean(speed_mps, 2), 2)
    return np.where(speed_mps <= J2951_STANDSTILL_MPS, 0.0, speed_mps)


def j2951_terms(speed_mps: np.ndarray, f0_n: float, f1_n_per_mps: float, f2_n_per_mps2: float, etw_kg: float) -> dict:
    """The trace terms of SAE J2951 for a smoothed 10 Hz trace: cycle energy CE [J] (the positive
    road-load plus inertia force times distance), distance D [m], absolute speed change ASC
    [m/s] and inertial work IW [J] (the inertia force's positive work)."""
    dt = J2951_STEP_S
    accel = np.gradient(speed_mps, dt) if len(speed_mps) > 1 else np.zeros_like(speed_mps)  # central inside
    step_m = speed_mps * dt
    inertia_n = (1.0 + J2951_ROTATING_SHARE) * etw_kg * accel
    road_n = f0_n + f1_n_per_mps * speed_mps + f2_n_per_mps2 * speed_mps**2
    return {
        "ce_j": float(np.sum(np.maximum(road_n + inertia_n, 0.0) * step_m)),
        "d_m": float(np.sum(step_m)),
        "asc_mps": float(np.sum(np.abs(accel)) * dt),
        "iw_j": float(np.sum(np.where(inertia_n > 0.0, inertia_n * step_m, 0.0))),
    }


def j2951_road_load(vehicle, index: int = 0) -> tuple[float, float, float, float]:
    """(F0 [N], F1 [N/(m/s)], F2 [N/(m/s)^2], ETW [kg]) of vehicle ``index`` of a batch's records,
    for J2951: a coast-down road load's own coefficients, or the physical one's at zero grade
    (rolling m g C_r and aero rho C_d A / 2), with the config's mass as the test mass."""
    r = vehicle.road_load
    mass_kg = float(vehicle.body.mass_kg[index])
    if isinstance(r, CoastdownRoadLoad):
        return float(r.a_n[index]), float(r.b_n_per_mps[index]), float(r.c_n_per_mps2[index]), mass_kg
    rolling_n = mass_kg * units.GRAVITY_MPS2 * float(r.rolling_resistance_coefficient[index])
    aero = 0.5 * float(r.air_density_kg_m3[index] * r.drag_coefficient[index] * r.frontal_area_m2[index])
    return rolling_n, 0.0, aero, mass_kg


def j2951_ratings(time_s, driven_mps, schedule_mps, f0_n, f1_n_per_mps, f2_n_per_mps2, etw_kg) -> dict[str, float]:
    """SAE J2951's ratings of a driven trace against its schedule (both on ``time_s``): the energy
    rating ER, distance rating DR, energy-economy rating EER = 1 - (1 + DR) / (1 + ER), absolute
    speed change rating ASCR and inertial work rating IWR, each (driven - schedule) / schedule in
    %, and the RMS speed error RMSSE [km/h], with the road load F0 + F1 v + F2 v^2 [N] and the test
    mass ETW [kg]. Both traces are resampled to 10 Hz and smoothed first."""
    grid_s = np.arange(time_s[0], time_s[-1] + 1e-9, J2951_STEP_S)
    driven = _j2951_smoothed(np.interp(grid_s, time_s, driven_mps))
    target = _j2951_smoothed(np.interp(grid_s, time_s, schedule_mps))
    d, t = (j2951_terms(v, f0_n, f1_n_per_mps, f2_n_per_mps2, etw_kg) for v in (driven, target))

    def rating(key):
        return (d[key] - t[key]) / t[key] * 100.0 if t[key] != 0.0 else float("nan")

    er, dr = rating("ce_j"), rating("d_m")
    return {
        "er_pct": er,
        "dr_pct": dr,
        "eer_pct": (1.0 - (1.0 + dr / 100.0) / (1.0 + er / 100.0)) * 100.0 if er != -100.0 else float("nan"),
        "ascr_pct": rating("asc_mps"),
        "iwr_pct": rating("iw_j"),
        "rmsse_kmh": float(np.sqrt(np.mean((driven - target) ** 2))) * units.KMH_PER_MPS,
    }
