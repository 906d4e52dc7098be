"""``evsim label``: the figures of a US window sticker (and the WLTP's), from simulation.

- **City** and **highway**: one UDDS and one HWFET run, their unadjusted consumption from the
  battery (DC) and from the wall (through the charger: what a label reports).
- **Adjusted**: a label's figures are the unadjusted ones times the EPA's 0.7 adjustment factor for
  BEVs (on fuel economy and range; a consumption is divided by it), the default the EPA allows in
  place of running the five-cycle tests (EPA guidance letter CD-15-15, as we read it; SAE J1634
  gives the five-cycle alternative). Every adjusted figure says so.
- **Combined**: 55 % city, 45 % highway, on fuel economy by the harmonic rule, so on consumption
  by the arithmetic one: ``c = 0.55 c_city + 0.45 c_hwy``, ``MPGe = 1 / (0.55 / MPGe_city +
  0.45 / MPGe_hwy) = 33.705 kWh / c``. The range combines by the same rule: the distance the
  usable energy covers at the combined consumption, ``1 / (0.55 / R_city + 0.45 / R_hwy)``.
- **MPGe**: miles per 33.705 kWh, the energy of a US gallon of gasoline by the EPA's convention.
- **Range**: the depletion drive of ``evsim range`` on UDDS and on HWFET (the J1634 single-cycle
  test) from a full charge (the top of the config's SOC window, not its initial SOC), unadjusted
  and adjusted.
- **WLTP**: WLTC class 3b, consumption from the wall per 100 km and range by the same depletion
  drive; the WLTP applies no adjustment factor.

Both engines give each figure; a figure from a run that is not a valid cycle result is marked so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from evcli import units
from evcli.engine.simulation import DEFAULT_EXECUTOR, METHODS
from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import VehicleSpec
from evcli.studies.range import EngineRange, fully_charged, range_test
from evcli.studies.run import RunOutcome, run_vehicle

ADJUSTMENT_FACTOR = 0.7  # the EPA's default derived five-cycle adjustment for BEVs (see the module docstring)
CITY_SHARE = 0.55  # of the combined figure; the highway's is 1 - CITY_SHARE
KWH_PER_GALLON_EQUIVALENT = 33.705  # the EPA's energy of a US gallon of gasoline, for MPGe
LABEL_CYCLES = {"city": "udds", "highway": "hwfet", "wltp": "wltc_class3b"}


def mpge(wh_per_mi: float) -> float:
    """Miles per gallon equivalent of a consumption  [mi / 33.705 kWh]; undefined (NaN) for a
    consumption that is not positive."""
    return KWH_PER_GALLON_EQUIVALENT * units.W_PER_KW / wh_per_mi if wh_per_mi > 0 else math.nan


def combined(city: float, highway: float) -> float:
    """The 55/45 combination of a consumption (arithmetic: the harmonic rule on its inverse)."""
    return CITY_SHARE * city + (1.0 - CITY_SHARE) * highway


def combined_harmonic(city: float, highway: float) -> float:
    """The 55/45 combination of a fuel economy or a range (harmonic): 0 if either is 0 (its
    limit: a car that goes nowhere on one cycle goes nowhere combined)."""
    if city == 0.0 or highway == 0.0:
        return 0.0
    return 1.0 / (CITY_SHARE / city + (1.0 - CITY_SHARE) / highway)


@dataclass(frozen=True)
class LabelOutcome:
    """Every run and depletion drive behind a label: runs[name], ranges[name][method] for the
    names of LABEL_CYCLES."""

    spec: VehicleSpec
    config_label: str
    runs: dict[str, RunOutcome]
    ranges: dict[str, dict[str, EngineRange]]

    @property
    def methods(self) -> list[str]:
        return list(self.runs["city"].results)

    @property
    def problems(self) -> list[str]:
        return [f"{name} ({run.cycle.name}): {p}" for name, run in self.runs.items() for p in run.problems]

    def figures(self, method: str) -> dict:
        """The label's figures of one engine, by section: consumption in Wh/mi, kWh/100 mi,
        kWh/100 km and MPGe, range in km and mi."""
        out = {}
        for name in ("city", "highway"):
            s = self.runs[name].summary(method)
            e = self.ranges[name][method]
            out[name] = {
                "valid": self.runs[name].method_valid(method),
                "dc_wh_per_mi": s["consumption_wh_per_mi"],
                "wall_wh_per_mi": s["wall_consumption_wh_per_mi"],
                "adjusted_wall_wh_per_mi": s["wall_consumption_wh_per_mi"] / ADJUSTMENT_FACTOR,
                "range_km": e.range_km,
                "adjusted_range_km": e.range_km * ADJUSTMENT_FACTOR,
                "range_end": e.end_reason,
            }
        city, highway = out["city"], out["highway"]
        out["combined"] = {
            "valid": city["valid"] and highway["valid"],
            **{
                key: combined(city[key], highway[key])
                for key in ("dc_wh_per_mi", "wall_wh_per_mi", "adjusted_wall_wh_per_mi")
            },
            **{key: combined_harmonic(city[key], highway[key]) for key in ("range_km", "adjusted_range_km")},
        }
        for section in ("city", "highway", "combined"):
            figures = out[section]
            for key in ("dc_wh_per_mi", "wall_wh_per_mi", "adjusted_wall_wh_per_mi"):
                stem = key.removesuffix("_wh_per_mi")
                figures[f"{stem}_kwh_per_100mi"] = figures[key] / 10.0
                figures[f"{stem}_kwh_per_100km"] = figures[key] / 10.0 * units.M_PER_KM / units.M_PER_MI
                figures[f"{stem}_mpge"] = mpge(figures[key])
            for key in ("range_km", "adjusted_range_km"):
                figures[key.replace("_km", "_mi")] = figures[key] * units.M_PER_KM / units.M_PER_MI
        s = self.runs["wltp"].summary(method)
        out["wltp"] = {
            "valid": self.runs["wltp"].method_valid(method),
            "dc_kwh_per_100km": s["consumption_kwh_per_100km"],
            "wall_kwh_per_100km": s["wall_consumption_kwh_per_100km"],
            "range_km": self.ranges["wltp"][method].range_km,
            "range_end": self.ranges["wltp"][method].end_reason,
        }
        return out


def label_of(spec: VehicleSpec, config_label: str, methods=METHODS, executor: str = DEFAULT_EXECUTOR) -> LabelOutcome:
    """The runs and depletion drives a label takes: UDDS, HWFET and WLTC class 3b, each once from
    the config's initial SOC and each to depletion from a full charge, with each engine."""
    runs, ranges = {}, {}
    full = fully_charged(spec)
    for name, cycle_name in LABEL_CYCLES.items():
        cycle = resolve_cycle(cycle_name)
        runs[name] = run_vehicle(spec, config_label, cycle, methods, executor)
        ranges[name] = range_test(full, config_label, [cycle], methods, executor).engines
    return LabelOutcome(spec, config_label, runs, ranges)
