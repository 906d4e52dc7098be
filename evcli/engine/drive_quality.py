"""How well a driven speed trace follows its schedule: the EPA speed band (40 CFR 86.115) and
the SAE J2951 drive-quality ratings.

At each time the driven speed must lie within [lowest schedule speed within t +/- 1 s - 2 mph,
highest schedule speed within t +/- 1 s + 2 mph]. The J2951 ratings compare the driven trace with
the schedule by the energy a vehicle of the given road load and test mass would need for each;
they are loops over the traces compiled by numba (one implementation: a run's one trace and a
sweep's thousands, spread over the cores). See docs/drive-quality.md.
"""

from __future__ import annotations

import functools

import numpy as np
from numba.extending import register_jitable
from numpy.lib.stride_tricks import sliding_window_view

from evcli import units
from evcli.engine.threads import share_out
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
RATED_IN_THREADS_FROM = 64  # fewer traces are rated in one thread
J2951_RATINGS = ("er_pct", "dr_pct", "eer_pct", "ascr_pct", "iwr_pct", "rmsse_kmh")


def j2951_road_load(vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(F0 [N], F1 [N/(m/s)], F2 [N/(m/s)^2], ETW [kg]) of each vehicle of a batch's records, for
    J2951: a coast-down road load's own coefficients, or the physical one's at zero grade
    (rolling m g C_r and aero rho C_d A / 2), with the config's mass as the test mass."""
    r = vehicle.road_load
    mass_kg = np.asarray(vehicle.body.mass_kg, dtype=float)
    if isinstance(r, CoastdownRoadLoad):
        return tuple(np.broadcast_to(np.asarray(x, dtype=float), mass_kg.shape)
                     for x in (r.a_n, r.b_n_per_mps, r.c_n_per_mps2, mass_kg))  # fmt: skip
    rolling_n = mass_kg * units.GRAVITY_MPS2 * np.asarray(r.rolling_resistance_coefficient, dtype=float)
    aero = 0.5 * np.asarray(r.air_density_kg_m3 * r.drag_coefficient * r.frontal_area_m2, dtype=float)
    return rolling_n, np.zeros_like(mass_kg), np.broadcast_to(aero, mass_kg.shape), mass_kg


@register_jitable
def j2951_smoothed(speed_mps):
    """Two passes of a centred 5-point moving average (the window narrowing symmetrically at the
    two ends), then speeds at or below J2951_STANDSTILL_MPS set to 0 (a 1-D trace)."""
    smoothed = centred_mean(centred_mean(speed_mps, 2), 2)
    for i in range(smoothed.shape[0]):
        if smoothed[i] <= J2951_STANDSTILL_MPS:
            smoothed[i] = 0.0
    return smoothed


@register_jitable
def j2951_terms(speed_mps, f0_n, f1_n_per_mps, f2_n_per_mps2, etw_kg):
    """The trace terms of SAE J2951 for a smoothed 10 Hz trace: (cycle energy CE [J], the positive
    road-load plus inertia force times distance; distance D [m]; absolute speed change ASC [m/s];
    inertial work IW [J], the inertia force's positive work), the acceleration a central
    difference inside and one-sided at the two ends, with the road load F0 + F1 v + F2 v^2 [N]
    and the inertia of M_e = (1 + J2951_ROTATING_SHARE) ETW."""
    n = speed_mps.shape[0]
    inertia_kg = (1.0 + J2951_ROTATING_SHARE) * etw_kg
    ce_j = d_m = asc_mps = iw_j = 0.0
    for i in range(n):
        accel = _j2951_acceleration_mps2(speed_mps, i, n)
        v = speed_mps[i]
        step_m = v * J2951_STEP_S
        inertia_n = inertia_kg * accel
        ce_j += max(f0_n + f1_n_per_mps * v + f2_n_per_mps2 * v * v + inertia_n, 0.0) * step_m
        d_m += step_m
        asc_mps += abs(accel) * J2951_STEP_S
        iw_j += max(inertia_n, 0.0) * step_m
    return ce_j, d_m, asc_mps, iw_j


@register_jitable(inline="always")
def _j2951_acceleration_mps2(speed_mps, i, n):
    """The acceleration at sample ``i`` of ``n`` [m/s^2]: a central difference inside, one-sided
    at the two ends (0 for a single sample)."""
    if n == 1:
        return 0.0
    before, after = max(i - 1, 0), min(i + 1, n - 1)
    return (speed_mps[after] - speed_mps[before]) / ((after - before) * J2951_STEP_S)


@register_jitable
def resampled(new_s, time_s, values):
    """``values`` (at the rising times ``time_s``) at the rising times ``new_s``: linear between
    two samples, held beyond the ends. numpy's ``np.interp``, its formula term for term (the same
    numbers), as a merge of two rising sequences: numba's own ``np.interp`` took most of the
    rating kernel's compile."""
    out = np.empty(new_s.shape[0])
    last = time_s.shape[0] - 1
    j = 0
    for k in range(new_s.shape[0]):
        x = new_s[k]
        if x <= time_s[0]:
            out[k] = values[0]
        elif x >= time_s[last]:
            out[k] = values[last]
        else:
            while time_s[j + 1] <= x:  # time_s[j] <= x < time_s[j + 1]
                j += 1
            slope = (values[j + 1] - values[j]) / (time_s[j + 1] - time_s[j])
            y = slope * (x - time_s[j]) + values[j]
            if np.isnan(y):  # numpy's fallbacks: from the other end, then a flat interval
                y = slope * (x - time_s[j + 1]) + values[j + 1]
                if np.isnan(y) and values[j] == values[j + 1]:
                    y = values[j]
            out[k] = y
    return out


def _rate_traces(index, out, grid_s, time_s, driven_mps, target_mps, rows, on_grid, f0_n, f1_n_per_mps,
                 f2_n_per_mps2, etw_kg):  # fmt: skip
    """Traces ``index`` of ``driven_mps`` over their first ``rows`` rows (on ``time_s``), each
    resampled to the 10 Hz ``grid_s`` (unless ``on_grid``) and smoothed, against the smoothed
    schedule ``target_mps`` on that grid: out[m] = (the driven trace's four terms, the
    schedule's four with the same road load, the mean squared speed difference)."""
    for m in range(index.shape[0]):
        i = index[m]
        trace = driven_mps[i, :rows] if on_grid else resampled(grid_s, time_s[:rows], driven_mps[i, :rows])
        driven = j2951_smoothed(trace)
        d = j2951_terms(driven, f0_n[i], f1_n_per_mps[i], f2_n_per_mps2[i], etw_kg[i])
        t = j2951_terms(target_mps, f0_n[i], f1_n_per_mps[i], f2_n_per_mps2[i], etw_kg[i])
        squares = 0.0
        for k in range(driven.shape[0]):
            squares += (driven[k] - target_mps[k]) ** 2
        for k in range(4):
            out[m, k] = d[k]
            out[m, 4 + k] = t[k]
        out[m, 8] = squares / driven.shape[0]


@functools.cache
def _compiled_rater():
    """:func:`_rate_traces` compiled (numba, cached with the drive kernels)."""
    from evcli.engine.kernel_cache import cached_in_evsim_cache

    return cached_in_evsim_cache(_rate_traces)


def j2951_ratings(time_s, driven_mps, schedule_mps, f0_n, f1_n_per_mps, f2_n_per_mps2, etw_kg) -> dict[str, float]:
    """SAE J2951's ratings of one driven trace against its schedule (both on ``time_s``), with the
    road load F0 + F1 v + F2 v^2 [N] and the test mass ETW [kg]: :func:`j2951_ratings_of_batch`
    for a batch of one."""
    ratings = j2951_ratings_of_batch(
        np.asarray(time_s, dtype=float), np.asarray(driven_mps, dtype=float)[None, :], schedule_mps,
        np.array([len(time_s)]), *(np.atleast_1d(np.asarray(x, dtype=float)) for x in
                                   (f0_n, f1_n_per_mps, f2_n_per_mps2, etw_kg)),
    )  # fmt: skip
    return {key: float(values[0]) for key, values in ratings.items()}


def j2951_ratings_of_batch(time_s, driven_mps, schedule_mps, driven_rows, f0_n, f1_n_per_mps, f2_n_per_mps2,
                           etw_kg) -> dict[str, np.ndarray]:  # fmt: skip
    """SAE J2951's ratings of N driven traces against their schedule: the energy rating ER,
    distance rating DR, energy-economy rating EER = 1 - (1 + DR) / (1 + ER), absolute speed
    change rating ASCR and inertial work rating IWR, each (driven - schedule) / schedule in %,
    and the RMS speed error RMSSE [km/h], each an array of N.

    ``driven_mps`` is (N, rows) on the grid ``time_s`` of the schedule ``schedule_mps``; trace i
    is rated over its first ``driven_rows[i]`` rows (a drive the SOC floor ended early, against
    the schedule as far as it drove), with its road load ``f0_n[i]``, ... and test mass. Both
    traces are resampled to 10 Hz and smoothed first."""
    count = driven_mps.shape[0]
    road = [np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (count,)))
            for x in (f0_n, f1_n_per_mps, f2_n_per_mps2, etw_kg)]  # fmt: skip
    terms = np.full((count, 9), np.nan)
    rate = _compiled_rater()
    for rows in np.unique(driven_rows):
        if rows < 1:
            continue
        grid_s = np.arange(time_s[0], time_s[rows - 1] + 1e-9, J2951_STEP_S)
        on_grid = bool(len(grid_s) == rows and np.array_equal(grid_s, time_s[:rows]))
        target = j2951_smoothed(np.interp(grid_s, time_s[:rows], schedule_mps[:rows]))
        index = np.flatnonzero(driven_rows == rows)
        out = np.empty((len(index), 9))
        _rate_in_threads(rate, index, out, (grid_s, time_s, driven_mps, target, int(rows), on_grid, *road))
        terms[index] = out
    return _ratings(terms)


def _rate_in_threads(rate, index: np.ndarray, out: np.ndarray, inputs: tuple) -> None:
    """``rate`` over the traces ``index`` into ``out``, a share of them a thread for many."""
    share_out(lambda first, last: rate(index[first:last], out[first:last], *inputs), len(index),
              alone_below=RATED_IN_THREADS_FROM)  # fmt: skip


def _ratings(terms: np.ndarray) -> dict[str, np.ndarray]:
    """The ratings from :func:`_rate_traces`'s terms, a row a trace."""
    d, t = terms[:, :4], terms[:, 4:8]
    with np.errstate(divide="ignore", invalid="ignore"):
        rating = np.where(t != 0.0, (d - t) / t * 100.0, np.nan)
        er, dr, ascr, iwr = rating.T
        eer = np.where(er != -100.0, (1.0 - (1.0 + dr / 100.0) / (1.0 + er / 100.0)) * 100.0, np.nan)
    return {
        "er_pct": er,
        "dr_pct": dr,
        "eer_pct": eer,
        "ascr_pct": ascr,
        "iwr_pct": iwr,
        "rmsse_kmh": np.sqrt(terms[:, 8]) * units.KMH_PER_MPS,
    }
