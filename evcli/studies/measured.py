"""A measured drive beside its simulation: the energy at the battery terminals the car measured
(the cycle's ``measured_energy_j``, the log's own integral) against each method's, over the
whole drive and over its stretches by speed, the SOC drop and the terminal voltage.

The stretches are the cycle's own intervals, each in the band of its mean speed
(SPEED_BANDS_KMH; an interval that starts and ends at rest is standstill), the same stretches for
the measurement and for each method: a method's energy over an interval is its trace's running
terminal energy read at the interval's two ends (each trace row's power over the step ending at
it, as the summary's ledger books it). The bands' energies sum to the whole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from evcli import units

# (band, upper bound of its intervals' mean speed [km/h]); standstill first, by its own rule
SPEED_BANDS_KMH = (("standstill", 0.0), ("below 50 km/h", 50.0), ("50-90 km/h", 90.0), ("above 90 km/h", math.inf))


@dataclass(frozen=True)
class MeasuredComparison:
    """The figures of one measured drive against each method; every energy in kWh, positive =
    the battery delivered (``bands``: a dict a band: time_s, distance_km, measured_kwh and
    <method>_kwh)."""

    measured_kwh: float
    simulated_kwh: dict[str, float]
    soc_drop_pct: dict[str, float]  # "measured" and each method's
    voltage_rms_error_v: dict[str, float]
    voltage_max_error_v: dict[str, float]
    bands: list[dict]
    ambient_c: float  # the mean of the log's ambient temperature (nan without it)
    mean_speed_kmh: float
    distance_km: float
    # at each sample of the cycle: the time [s], the distance driven [km], the running terminal
    # energy [kWh] measured and of each method (for the figures)
    time_s: np.ndarray
    along_km: np.ndarray
    measured_running_kwh: np.ndarray
    simulated_running_kwh: dict[str, np.ndarray]

    def interval_power_kw(self, running_kwh: np.ndarray) -> np.ndarray:
        """The mean power over each interval of the cycle of a running energy  [kW]."""
        return np.diff(running_kwh) / np.diff(self.time_s) * units.S_PER_H

    def difference_kwh(self, method: str) -> float:
        return self.simulated_kwh[method] - self.measured_kwh

    def difference_pct(self, method: str) -> float:
        """(simulated / measured - 1) in %; nan where the car measured no net energy."""
        return (self.simulated_kwh[method] / self.measured_kwh - 1.0) * 100.0 if self.measured_kwh else math.nan

    def document(self) -> dict:
        """The comparison as summary.json's ``measured`` section."""
        return {
            "terminal_energy_kwh": self.measured_kwh,
            "distance_km": self.distance_km,
            "mean_speed_kmh": self.mean_speed_kmh,
            "ambient_c": None if math.isnan(self.ambient_c) else self.ambient_c,
            "soc_drop_pct": _defined(self.soc_drop_pct.get("measured")),
            "methods": {
                m: {
                    "terminal_energy_kwh": self.simulated_kwh[m],
                    "difference_kwh": self.difference_kwh(m),
                    "difference_pct": _defined(self.difference_pct(m)),
                    "soc_drop_pct": self.soc_drop_pct[m],
                    "voltage_rms_error_v": _defined(self.voltage_rms_error_v.get(m)),
                    "voltage_max_error_v": _defined(self.voltage_max_error_v.get(m)),
                }
                for m in self.simulated_kwh
            },
            "bands": self.bands,
        }


def _defined(value):
    return None if value is None or not math.isfinite(value) else value


def band_of_intervals(speed_kmh: np.ndarray) -> np.ndarray:
    """Each interval's band (an index of SPEED_BANDS_KMH) by its mean speed; at rest at both ends: 0."""
    mean_kmh = 0.5 * (speed_kmh[1:] + speed_kmh[:-1])
    moving = np.searchsorted([bound for _, bound in SPEED_BANDS_KMH[1:-1]], mean_kmh, side="right") + 1
    return np.where((speed_kmh[1:] == 0.0) & (speed_kmh[:-1] == 0.0), 0, moving)


def running_energy_j(time_s: np.ndarray, power_w: np.ndarray) -> np.ndarray:
    """The running integral of a trace's power from its first row, each row's power over the step
    ending at it  [J]."""
    return np.concatenate(([0.0], np.cumsum(power_w[1:] * np.diff(time_s))))


def band_energies_kwh(cycle, running_j: np.ndarray) -> dict[str, float]:
    """A running energy at the cycle's samples split by speed band (:func:`band_of_intervals`),
    band -> kWh; the bands sum to the whole."""
    band = band_of_intervals(cycle.speed_mps * units.KMH_PER_MPS)
    step_j = np.diff(running_j)
    return {name: float(step_j[band == b].sum() / units.J_PER_KWH) for b, (name, _) in enumerate(SPEED_BANDS_KMH)}


def simulated_running_j(cycle, trace: dict[str, np.ndarray]) -> np.ndarray:
    """A trace's running terminal energy read at the cycle's samples  [J]."""
    return np.interp(cycle.time_s, trace["time_s"], running_energy_j(trace["time_s"], trace["battery_power_w"]))


def compare(cycle, traces: dict[str, dict[str, np.ndarray]], summaries: dict[str, dict]) -> MeasuredComparison | None:
    """The comparison of a cycle's measurements with each method's trace and summary; None when
    the cycle measured no terminal energy."""
    measured = cycle.measured or {}
    if "measured_energy_j" not in measured:
        return None
    time_s, speed_kmh = cycle.time_s, cycle.speed_mps * units.KMH_PER_MPS
    measured_j = measured["measured_energy_j"] - measured["measured_energy_j"][0]
    band = band_of_intervals(speed_kmh)
    interval_s = np.diff(time_s)
    interval_m = 0.5 * (cycle.speed_mps[1:] + cycle.speed_mps[:-1]) * interval_s
    simulated_j = {m: simulated_running_j(cycle, t) for m, t in traces.items()}
    measured_bands = band_energies_kwh(cycle, measured_j)
    simulated_bands = {m: band_energies_kwh(cycle, e) for m, e in simulated_j.items()}
    bands = []
    for b, (name, _) in enumerate(SPEED_BANDS_KMH):
        inside = band == b
        row = {
            "band": name,
            "time_s": float(interval_s[inside].sum()),
            "distance_km": float(interval_m[inside].sum() / units.M_PER_KM),
            "measured_kwh": measured_bands[name],
        }
        for m in simulated_j:
            row[f"{m}_kwh"] = simulated_bands[m][name]
        bands.append(row)
    soc_drop = {m: s["initial_soc_pct"] - s["final_soc_pct"] for m, s in summaries.items()}
    if "measured_soc_pct" in measured:
        soc_drop["measured"] = float(measured["measured_soc_pct"][0] - measured["measured_soc_pct"][-1])
    rms, worst = {}, {}
    if "measured_voltage_v" in measured:
        for m, t in traces.items():
            error_v = np.interp(time_s, t["time_s"], t["battery_voltage_v"]) - measured["measured_voltage_v"]
            rms[m], worst[m] = float(np.sqrt(np.mean(error_v**2))), float(np.max(np.abs(error_v)))
    distance_km = float(interval_m.sum() / units.M_PER_KM)
    return MeasuredComparison(
        measured_kwh=float(measured_j[-1] / units.J_PER_KWH),
        simulated_kwh={m: float(e[-1] / units.J_PER_KWH) for m, e in simulated_j.items()},
        soc_drop_pct=soc_drop,
        voltage_rms_error_v=rms,
        voltage_max_error_v=worst,
        bands=bands,
        ambient_c=float(np.mean(measured["measured_ambient_c"])) if "measured_ambient_c" in measured else math.nan,
        mean_speed_kmh=distance_km / (cycle.duration_s / units.S_PER_H) if cycle.duration_s > 0 else 0.0,
        distance_km=distance_km,
        time_s=time_s,
        along_km=np.concatenate(([0.0], np.cumsum(interval_m))) / units.M_PER_KM,
        measured_running_kwh=measured_j / units.J_PER_KWH,
        simulated_running_kwh={m: e / units.J_PER_KWH for m, e in simulated_j.items()},
    )
