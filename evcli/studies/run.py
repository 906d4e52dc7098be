"""One vehicle over one cycle with the chosen engines: the unit of work behind ``evsim run``."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from evcli.engine.assembly import assemble, kind_groups
from evcli.engine.drive_quality import epa_band_mps, j2951_ratings, j2951_road_load
from evcli.engine.driver_stability import unstable_step_problems
from evcli.engine.executors import EXECUTORS
from evcli.engine.simulation import DEFAULT_EXECUTOR, METHODS, BatchResult, cycle_grid, simulate
from evcli.engine.summary import power_figures
from evcli.engine.totals import SHORTFALL_TOLERANCE_N
from evcli.engine.validity import EPA_TOLERATED_EXCURSION_S, SHORTFALL_TOLERATED_S, always_defined, invalid_because
from evcli.errors import ConfigError, SimulationError
from evcli.inputs.cycles import DriveCycle
from evcli.inputs.resources import readable
from evcli.inputs.spec import VehicleSpec
from evcli.studies.measured import MeasuredComparison, compare


@dataclass(frozen=True)
class Episode:
    """A stretch of the cycle where a limit was hit  [s, unit of ``worst``]."""

    start_s: float
    end_s: float
    worst: float


@dataclass
class RunOutcome:
    """One vehicle's results over one cycle: vehicle ``index`` of each method's batch result."""

    spec: VehicleSpec
    config_label: str
    cycle: DriveCycle
    results: dict[str, BatchResult]
    index: int = 0
    method_problems: dict[str, list[str]] = field(default_factory=dict)  # method -> why it is not valid

    def summary(self, method: str) -> dict[str, float]:
        return self.results[method].summary_of(self.index)

    def trace(self, method: str) -> dict[str, np.ndarray]:
        return self.results[method].trace_of(self.index)

    def time_step_s(self, method: str) -> float:
        return self.results[method].grid.time_step_s

    @property
    def problems(self) -> list[str]:
        """Every method's problems, in method order."""
        return [p for method in self.results for p in self.method_problems.get(method, [])]

    @property
    def valid(self) -> bool:
        """Whether every method's result is valid."""
        return not self.problems

    def method_valid(self, method: str) -> bool:
        return not self.method_problems.get(method)

    @functools.cached_property
    def j2951(self) -> dict[str, float] | None:
        """The forward trace's SAE J2951 ratings against the schedule it drove (None without a
        forward result): ``drive_quality.j2951_ratings`` with this vehicle's road load; worked
        out once, when first read (the report and summary.json both show them)."""
        if "forward" not in self.results:
            return None
        trace = self.trace("forward")
        return j2951_ratings(trace["time_s"], trace["speed_mps"], trace["target_speed_mps"],
                             *j2951_road_load(self.vehicle))  # fmt: skip

    @functools.cached_property
    def vehicle(self):
        """This vehicle's component records (N = 1)."""
        return assemble([self.spec])[0]

    def power_figures(self, method: str) -> dict[str, float]:
        """The battery's power and current, the C-rate, the time at the motor's limits, the
        drivetrain's efficiency and the top motor speed of a method's trace
        (``engine.summary.power_figures``)."""
        return power_figures(self.trace(method), self.vehicle)

    @functools.cached_property
    def measured(self) -> MeasuredComparison | None:
        """The drive the car measured beside each method's simulation (``studies.measured``); None
        for a cycle that carries no measurement."""
        if not self.cycle.measured:
            return None
        methods = list(self.results)
        return compare(self.cycle, {m: self.trace(m) for m in methods}, {m: self.summary(m) for m in methods})


def run_vehicle(
    spec: VehicleSpec,
    config_label: str,
    cycle: DriveCycle,
    methods=METHODS,
    executor: str = DEFAULT_EXECUTOR,
    same_step: bool = False,
) -> RunOutcome:
    """Simulate one vehicle over one cycle with each method and check the result's validity."""
    return run_vehicles([spec], [config_label], cycle, methods, executor, same_step)[0]


def check_driver_steps(specs, config_labels, methods=METHODS) -> None:
    """A forward run at a step its driver's closed loop is not stable at is refused, before
    anything runs (``engine.driver_stability``): a ConfigError naming the config, the step and
    the largest stable one."""
    groups = [(group, assemble([specs[i] for i in group])) for group in kind_groups(specs)]
    _refuse_unstable_steps(groups, config_labels, methods)


def _refuse_unstable_steps(groups, config_labels, methods) -> None:
    """:func:`check_driver_steps` for groups already assembled: [(spec indices, (vehicle,
    driver, time step))]."""
    if "forward" not in methods:
        return
    problems = []
    for group, (vehicle, driver, time_step_s) in groups:
        for index, problem in zip(group, unstable_step_problems(vehicle, driver, time_step_s), strict=True):
            if problem is not None:
                problems.append(f"{readable(config_labels[index])}: {problem}")
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise ConfigError(problems[0] + more)


def check_executor(executor) -> None:
    """``executor`` names an engine's executor (``engine.executors.EXECUTORS``)."""
    if executor not in EXECUTORS:
        raise SimulationError(f"executor {executor!r}: expected one of {', '.join(EXECUTORS)}")


def run_vehicles(
    specs, config_labels, cycle: DriveCycle, methods=METHODS, executor: str = DEFAULT_EXECUTOR, same_step: bool = False
) -> list[RunOutcome]:
    """Simulate several vehicles over one cycle together, one batch per method and group of
    shared kinds (the engines' batch dimension); each outcome is number for number that of its
    own ``run_vehicle``. A forward run at a step its driver is not stable at is refused
    (:func:`check_driver_steps`). Each method runs on its own grid (``simulation.cycle_grid``:
    backward on the cycle's samples), or with ``same_step`` both on the configured step, so
    that their traces line up row for row."""
    check_executor(executor)
    groups = [(group, assemble([specs[i] for i in group])) for group in kind_groups(specs)]
    _refuse_unstable_steps(groups, config_labels, methods)
    outcomes: list[RunOutcome | None] = [None] * len(specs)
    for group, (vehicle, driver, time_step_s) in groups:
        grids = {m: cycle.on_grid(time_step_s) if same_step else cycle_grid(m, cycle, time_step_s) for m in methods}
        results = {m: simulate(m, vehicle, driver, grids[m], executor=executor) for m in methods}
        for position, index in enumerate(group):
            outcome = RunOutcome(specs[index], readable(config_labels[index]), cycle, results, position)
            outcome.method_problems = validity_problems(outcome)
            outcomes[index] = outcome
    return outcomes


def validity_problems(outcome: RunOutcome) -> dict[str, list[str]]:
    """Why each method's result is not a valid cycle result (``engine.validity``), method ->
    problems (empty where it is valid)."""
    problems = {}
    for method in outcome.results:
        s = outcome.summary(method)
        reasons = invalid_because(method, s)
        found = []
        if reasons["shortfall"]:
            found.append(
                f"{method}: the powertrain could not deliver the cycle's demand for {s['shortfall_time_s']:.1f} s "
                f"(largest shortfall {s['shortfall_max_n']:.0f} N, first at t = {s['first_shortfall_time_s']:.1f} s, "
                f"longest stretch {s['shortfall_longest_s']:.1f} s; {SHORTFALL_TOLERATED_S:g} s is tolerated)"
            )
        if reasons["left_band"]:
            found.append(
                f"{method}: {s['epa_excursions']:.0f} excursion(s) from the EPA speed band, worst speed miss "
                f"{s['speed_max_error_kmh']:.1f} km/h, {s['epa_band_outside_s']:.1f} s outside in all "
                f"(longest excursion {s['epa_longest_excursion_s']:.1f} s; "
                f"{EPA_TOLERATED_EXCURSION_S:g} s is tolerated), "
                f"{s['distance_short_km'] * 1000:.0f} m short of the schedule's distance"
            )
        if reasons["soc_floor"]:
            found.append(
                f"{method}: battery reached its SOC floor at t = {s['soc_floor_time_s']:.1f} s "
                f"({s['soc_floor_distance_km']:.2f} km) and the drive ended there, "
                f"{s['undriven_schedule_km']:.2f} km of the schedule undriven"
            )
        if reasons["not_computable"]:
            figures = [k for k, v in s.items() if always_defined(k) and not np.isfinite(float(v))]
            found.append(
                f"{method}: the configuration is beyond what the model can compute in floating point: "
                f"{', '.join(figures[:4])}{' and more' if len(figures) > 4 else ''} came out infinite or undefined"
            )
        problems[method] = found
    return problems


def stretches(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) of the runs of rows where ``mask`` is True, each [start, end), in order."""
    edges = np.diff(np.concatenate(([0], np.asarray(mask, dtype=np.int8), [0])))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def episodes(mask: np.ndarray, time_s: np.ndarray, magnitude: np.ndarray, most: int = 5) -> list[Episode]:
    """The ``most`` worst stretches where ``mask`` (per row) is True, worst first."""
    starts, ends = stretches(mask)
    if starts.size == 0:
        return []
    worst = np.array([magnitude[s:e].max() for s, e in zip(starts, ends, strict=True)])  # one per stretch
    order = np.argsort(-worst, kind="stable")[:most]
    return [Episode(float(time_s[starts[i]]), float(time_s[ends[i] - 1]), float(worst[i])) for i in order]


def limit_episodes(outcome: RunOutcome, method: str) -> list[Episode]:
    """Where the cycle was missed: shortfall stretches (backward) or EPA-band excursions (forward),
    worst first; ``worst`` is in N for a shortfall and in m/s of speed error for a miss."""
    trace = outcome.trace(method)
    if method == "backward":
        return episodes(trace["force_shortfall_n"] > SHORTFALL_TOLERANCE_N, trace["time_s"], trace["force_shortfall_n"])
    grid = outcome.results[method].grid
    low, high = epa_band_mps(grid.speed_mps, grid.time_step_s)
    driven = len(trace["speed_mps"])  # the rows driven: all of them unless the SOC floor ended the drive
    outside = (trace["speed_mps"] < low[:driven]) | (trace["speed_mps"] > high[:driven])
    return episodes(outside, trace["time_s"], np.abs(trace["speed_error_mps"]))
