"""``evsim range``: drive a cycle again and again from the initial SOC until the vehicle can go no
further, the SAE J1634 single-cycle test (SCT) as a simulation.

The repetitions are one drive: the cycle (or a sequence of cycles, ``udds,hwfet``) is laid end to
end as one schedule, long enough to empty the battery, and each engine drives it once. The drive
ends where the first of these happens:

- the battery reaches the floor of its SOC window (both engines: the engines end the drive there);
- forward: the vehicle falls out of the EPA speed band for ``EPA_TOLERATED_EXCURSION_S`` or more
  (it can no longer follow the cycle: J1634's end of test);
- backward: the powertrain cannot deliver the cycle's demand for ``SHORTFALL_TOLERATED_S`` or more.

The range is the distance driven to that point. What the test does not simulate: the key-off
soaks between repetitions (nothing is drawn while the vehicle is off, so they change nothing in
this model) and the recharge that measures the wall energy (the charger's efficiency stands for
it: ``wall energy = battery energy / charger efficiency``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from evcli import units
from evcli.engine.assembly import assemble
from evcli.engine.drive_quality import epa_band_mps
from evcli.engine.simulation import DEFAULT_EXECUTOR, METHODS, cycle_grid, grid_step_s, simulate
from evcli.engine.totals import SHORTFALL_TOLERANCE_N
from evcli.engine.validity import EPA_TOLERATED_EXCURSION_S, SHORTFALL_TOLERATED_S
from evcli.errors import CycleError, SimulationError
from evcli.inputs.cycles import DriveCycle, check_grid_steps, joined, resolve_cycle
from evcli.inputs.spec import VehicleSpec
from evcli.physics import battery
from evcli.studies.run import check_driver_steps, stretches

MAX_HEIGHT_ENERGY_SHARE = 0.01  # a repetition's net height change may be worth at most 1 % of its battery energy
MAX_REPETITIONS = 2_000  # a limit on the work one range test may ask for (the Focus takes ~17 UDDS)
REPETITION_MARGIN = 1.25  # repetitions laid out beyond the estimate, for the forward engine's own consumption
STANDSTILL_MPS = 0.01  # a cycle repeated must start and end slower than this

END_REASONS = {
    "soc_floor": "the battery reached the floor of its SOC window",
    "left_band": f"the vehicle fell out of the EPA speed band for {EPA_TOLERATED_EXCURSION_S:g} s or more",
    "shortfall": f"the powertrain could not deliver the cycle's demand for {SHORTFALL_TOLERATED_S:g} s or more",
}


@dataclass(frozen=True)
class Repetition:
    """One repetition of the unit as one engine drove it  [km, kWh, %]."""

    number: int  # from 1
    complete: bool  # driven to its end (the last one may be cut short by the end of the drive)
    distance_km: float
    net_battery_energy_kwh: float  # chemical energy, from the SOC drop
    start_soc_pct: float
    end_soc_pct: float

    @property
    def consumption_kwh_per_100km(self) -> float:
        return self.net_battery_energy_kwh / self.distance_km * 100.0 if self.distance_km > 0 else math.nan


@dataclass(frozen=True)
class EngineRange:
    """One engine's depletion drive: where and why it ended, and what it used  [km, s, kWh]."""

    method: str
    end_reason: str  # a key of END_REASONS
    end_time_s: float
    range_km: float
    repetitions: list[Repetition]
    net_battery_energy_kwh: float  # from the initial SOC to the end
    usable_energy_kwh: float  # from the initial SOC to the floor of the window
    wall_energy_kwh: float  # the battery energy through the charger (NaN: the config has no charger)
    distance_km: np.ndarray  # the trace to the end, for the figure
    soc_pct: np.ndarray

    @property
    def repetitions_completed(self) -> int:
        return sum(r.complete for r in self.repetitions)

    @property
    def consumption_kwh_per_100km(self) -> float:
        return self.net_battery_energy_kwh / self.range_km * 100.0 if self.range_km > 0 else math.nan

    @property
    def range_mi(self) -> float:
        return self.range_km * units.M_PER_KM / units.M_PER_MI

    @property
    def end_text(self) -> str:
        return END_REASONS[self.end_reason]


@dataclass(frozen=True)
class RangeOutcome:
    """A range test of one vehicle: the unit repeated, and each engine's drive."""

    spec: VehicleSpec
    config_label: str
    unit: DriveCycle  # one repetition
    repetitions_laid: int  # how many the schedule held
    engines: dict[str, EngineRange]
    height_change_m: float = 0.0  # where one repetition ends against where it starts (they add up)
    height_energy_share: float = 0.0  # m g of that against one repetition's battery energy (backward)

    @property
    def height_note(self) -> str | None:
        """What the repetitions' net height change does to the range, if they have one."""
        if self.height_change_m == 0.0:
            return None
        return (
            f"one repetition ends {abs(self.height_change_m):.2f} m {'above' if self.height_change_m > 0 else 'below'} "
            f"where it starts, and the repetitions add up (each starts where the one before ended): m g h of that is "
            f"{100 * self.height_energy_share:.2f} % of a repetition's battery energy, so the range carries about as "
            f"much of a {'loss' if self.height_change_m > 0 else 'gain'} (at most "
            f"{100 * MAX_HEIGHT_ENERGY_SHARE:g} % is accepted)"
        )


def fully_charged(spec: VehicleSpec) -> VehicleSpec:
    """``spec`` starting from the top of its SOC window: a full charge, as the J1634 test starts."""
    return spec.with_values({"battery.initial_soc_pct": spec.battery.soc_max_pct})


def cycle_sequence(text: str) -> list[DriveCycle]:
    """The cycles of ``udds`` or ``udds,hwfet`` (bundled names or CSV paths), in order."""
    names = [part.strip() for part in text.split(",")]
    if not all(names):
        raise CycleError(f"--cycle '{text}': an empty name in the list (expected NAME or NAME,NAME,...)")
    cycles = {name: resolve_cycle(name) for name in dict.fromkeys(names)}  # each read once, however often named
    return [cycles[name] for name in names]


SHOWN_NAMES = 4  # a sequence of more cycles is named by its first few and a count


def sequence_name(cycles: list[DriveCycle]) -> str:
    """The name of cycles driven one after another: ``udds+hwfet``, or the first few and a count."""
    names = [c.name for c in cycles]
    if len(names) <= SHOWN_NAMES:
        return "+".join(names)
    return "+".join(names[:SHOWN_NAMES]) + f"+... ({len(names)} cycles)"


def range_test(
    spec: VehicleSpec,
    config_label: str,
    cycles: list[DriveCycle],
    methods=METHODS,
    executor: str = DEFAULT_EXECUTOR,
) -> RangeOutcome:
    """Drive ``cycles`` (one repetition, in order) again and again until the vehicle stops, with
    each engine; the repetitions laid out are estimated from one backward repetition and doubled
    until every engine's drive has ended."""
    for cycle in cycles:
        _check_repeatable(cycle)
    check_driver_steps([spec], [config_label], methods)
    unit = joined(cycles, sequence_name(cycles))
    vehicle, driver, time_step_s = assemble([spec])
    for method in methods:  # the shortest course laid out, checked before anything is driven
        check_grid_steps(f"{unit.name} x 2", 2 * unit.duration_s, grid_step_s(method, unit, time_step_s))
    b = vehicle.battery
    usable_kwh = float(battery.energy_between_kwh(b, b.soc_min_frac, b.initial_soc_frac)[0])
    if usable_kwh <= 0.0:
        raise SimulationError(
            f"{config_label}: the battery starts at or below the floor of its SOC window: there is no range to drive"
        )
    once = simulate("backward", vehicle, driver, cycle_grid("backward", unit, time_step_s), False, executor)
    per_unit_kwh = float(once.summary["net_battery_energy_kwh"][0])
    if not per_unit_kwh > 0.0:
        raise SimulationError(
            f"{config_label}: one repetition of {unit.name} takes no energy from the battery "
            f"({per_unit_kwh:.4g} kWh net): it would never run empty"
        )
    height_m, height_share = _height_change(unit, vehicle, per_unit_kwh, config_label)
    laid = min(max(math.ceil(usable_kwh / per_unit_kwh * REPETITION_MARGIN) + 1, 2), MAX_REPETITIONS)
    engines: dict[str, EngineRange] = {}
    pending = list(methods)
    while pending:
        course = joined([unit] * laid, f"{unit.name} x {laid}")
        for method in list(pending):
            grid = cycle_grid(method, course, time_step_s)
            result = simulate(method, vehicle, driver, grid, True, executor)
            ended = _engine_range(method, result, grid, unit, vehicle, usable_kwh)
            if ended is not None:
                engines[method] = ended
                pending.remove(method)
        if pending:
            if laid >= MAX_REPETITIONS:
                raise SimulationError(
                    f"{config_label}: {', '.join(pending)}: still driving after {laid} repetitions of {unit.name} "
                    f"({laid * unit.distance_m / units.M_PER_KM:,.0f} km); evsim lays out at most {MAX_REPETITIONS}"
                )
            laid = min(2 * laid, MAX_REPETITIONS)
    return RangeOutcome(spec, config_label, unit, laid, {m: engines[m] for m in methods}, height_m, height_share)


def _height_change(unit: DriveCycle, vehicle, per_unit_kwh: float, config_label: str) -> tuple[float, float]:
    """(the height one repetition gains [m], its potential energy against the repetition's battery
    energy [-]). The repetitions are one road: a route that does not return to its start height
    stacks its height change with every repetition (a descent of 47 m driven 242 times is 11 km
    of free descent). Refused beyond MAX_HEIGHT_ENERGY_SHARE: the range would be the height's,
    not the vehicle's."""
    height_m = float(unit.profile_m()[-1])
    share = abs(float(vehicle.body.mass_kg[0]) * units.GRAVITY_MPS2 * height_m) / units.J_PER_KWH / per_unit_kwh
    if share > MAX_HEIGHT_ENERGY_SHARE:
        raise CycleError(
            f"{config_label}: {unit.name} ends {abs(height_m):.1f} m {'above' if height_m > 0 else 'below'} where it "
            f"starts: repeated for a range test, the repetitions would stack that height, m g h = "
            f"{100 * share:.1f} % of a repetition's battery energy each (at most {100 * MAX_HEIGHT_ENERGY_SHARE:g} % "
            "is accepted); give a route that returns to its start height (its way back: --cycle out.csv,back.csv)"
        )
    return height_m, share


def _check_repeatable(cycle: DriveCycle) -> None:
    if cycle.speed_mps[0] > STANDSTILL_MPS or cycle.speed_mps[-1] > STANDSTILL_MPS:
        raise CycleError(
            f"{cycle.name}: starts at {cycle.speed_mps[0] * units.KMH_PER_MPS:g} km/h and ends at "
            f"{cycle.speed_mps[-1] * units.KMH_PER_MPS:g} km/h; a cycle repeated for a range test must start "
            "and end at a standstill"
        )


def _engine_range(method, result, grid, unit: DriveCycle, vehicle, usable_kwh: float) -> EngineRange | None:
    """Where one engine's drive ended and what it used; None if it was still driving at the end
    of the schedule (more repetitions are needed)."""
    trace = result.trace_of(0)
    time_s, soc_pct, distance_m = trace["time_s"], trace["soc_pct"], trace["distance_m"]
    summary = result.summary_of(0)
    ends = {}
    if np.isfinite(summary["soc_floor_time_s"]):
        ends["soc_floor"] = len(time_s) - 1  # the engines end the drive at the floor
    dt_s = grid.time_step_s
    if method == "forward":
        low, high = epa_band_mps(grid.speed_mps, dt_s)
        rows = len(time_s)
        outside = (trace["speed_mps"] < low[:rows]) | (trace["speed_mps"] > high[:rows])
        first = _first_stretch(outside, EPA_TOLERATED_EXCURSION_S / dt_s)
        if first is not None:
            ends["left_band"] = first
    else:
        first = _first_stretch(trace["force_shortfall_n"] > SHORTFALL_TOLERANCE_N, SHORTFALL_TOLERATED_S / dt_s)
        if first is not None:
            ends["shortfall"] = first
    if not ends:
        return None
    reason = min(ends, key=ends.get)
    end = ends[reason]
    b = vehicle.battery
    boundaries = [i for i in _repetition_rows(time_s, unit.duration_s) if i < end] + [end]
    soc_frac = soc_pct / units.PCT_PER_FRAC
    repetitions, start = [], 0
    for number, stop in enumerate(boundaries, start=1):
        net_kwh = float(battery.energy_between_kwh(b, soc_frac[stop], soc_frac[start])[0])
        complete = stop < end or _at_repetition_end(time_s[stop], unit.duration_s, time_s[0], dt_s)
        repetitions.append(
            Repetition(
                number,
                bool(complete),
                float(distance_m[stop] - distance_m[start]) / units.M_PER_KM,
                net_kwh,
                float(soc_pct[start]),
                float(soc_pct[stop]),
            )
        )
        start = stop
    net_kwh = float(battery.energy_between_kwh(b, soc_frac[end], soc_frac[0])[0])
    return EngineRange(
        method=method,
        end_reason=reason,
        end_time_s=float(time_s[end] - time_s[0]),
        range_km=float(distance_m[end] - distance_m[0]) / units.M_PER_KM,
        repetitions=repetitions,
        net_battery_energy_kwh=net_kwh,
        usable_energy_kwh=usable_kwh,
        wall_energy_kwh=net_kwh / float(vehicle.charger.efficiency[0]),
        distance_km=distance_m[: end + 1] / units.M_PER_KM,
        soc_pct=soc_pct[: end + 1],
    )


def _first_stretch(mask: np.ndarray, rows_tolerated: float) -> int | None:
    """The first row of the first stretch of ``mask`` that lasts ``rows_tolerated`` rows or more."""
    starts, stops = stretches(mask)
    long = np.flatnonzero(stops - starts >= rows_tolerated - 1e-9)
    return int(starts[long[0]]) if long.size else None


def _repetition_rows(time_s: np.ndarray, unit_s: float) -> list[int]:
    """The trace rows nearest the end of each whole repetition within it."""
    elapsed_s = time_s - time_s[0]
    count = int(np.floor(elapsed_s[-1] / unit_s + 1e-9))
    ends_s = unit_s * np.arange(1, count + 1)
    return [int(i) for i in np.searchsorted(elapsed_s, ends_s - 1e-6)]


def _at_repetition_end(time_s: float, unit_s: float, start_s: float, dt_s: float) -> bool:
    elapsed_s = time_s - start_s
    return elapsed_s > 0 and abs(elapsed_s - unit_s * round(elapsed_s / unit_s)) < 0.5 * dt_s
