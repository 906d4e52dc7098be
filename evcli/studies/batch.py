"""``evsim batch``: every config over every cycle, validated first, simulated together.

Configs that share a cycle and a time step go through the engines as one batch (the batch
dimension of both engines). The files (a run folder each, as ``evsim run`` writes it, and the
batch's summaries) are ``evcli.outputs.batch_report``'s.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from evcli.engine.simulation import DEFAULT_EXECUTOR, METHODS
from evcli.errors import ConfigError, EvsimError
from evcli.inputs.cycles import DriveCycle, resolve_cycle
from evcli.inputs.resources import config_path
from evcli.inputs.spec import VehicleSpec, load_spec
from evcli.studies.run import RunOutcome, check_driver_steps, run_vehicles

DEFAULT_CYCLES = ("udds", "nedc", "wltp")


@dataclass(frozen=True)
class PlannedRun:
    """One config over one cycle, validated."""

    config_label: str
    spec: VehicleSpec
    cycle: DriveCycle
    folder: str


def plan_batch(
    config_args: Sequence[str], cycle_names: Sequence[str], methods=METHODS, drives: Sequence[DriveCycle] = ()
) -> list[PlannedRun]:
    """Validate every config and cycle before anything runs (with ``methods``: a forward run's
    step against its driver's stability too); the first problem is raised. ``drives`` are cycles
    made already (logged drives), run after the named ones."""
    problems: list[str] = []
    specs: list[tuple[str, Path, VehicleSpec]] = []
    for arg in config_args:
        try:
            path = config_path(arg)
            specs.append((arg, path, load_spec(path)))
        except EvsimError as exc:
            problems.append(str(exc))
    cycles = []
    for name in cycle_names:
        try:
            cycles.append((name, resolve_cycle(name)))
        except EvsimError as exc:
            problems.append(str(exc))
    cycles += [(cycle.name, cycle) for cycle in drives]
    if problems:
        more = (
            f" (and {len(problems) - 1} more invalid input{'s' if len(problems) > 2 else ''})"
            if len(problems) > 1
            else ""
        )
        raise ConfigError(f"{problems[0]}{more}; nothing was simulated")
    if not specs or not cycles:
        raise ConfigError("a batch needs at least one config and one cycle")
    stems: dict[str, tuple[str, Path]] = {}
    unique_specs = []
    for label, path, spec in specs:
        if path.stem in stems:
            if stems[path.stem][1].resolve() == path.resolve():
                continue  # the same config given twice runs once
            raise ConfigError(
                f"{label} and {stems[path.stem][0]} would share run folders ({path.stem}-<cycle>); rename one"
            )
        stems[path.stem] = (label, path)
        unique_specs.append((label, path, spec))
    check_driver_steps([spec for _, _, spec in unique_specs], [label for label, _, _ in unique_specs], methods)
    seen_cycles: dict[str, tuple[str, DriveCycle]] = {}
    for name, cycle in cycles:
        if cycle.name in seen_cycles and seen_cycles[cycle.name][1].content_hash() != cycle.content_hash():
            raise ConfigError(
                f"{name} and {seen_cycles[cycle.name][0]} are different cycles of one name and would share run "
                f"folders (<config>-{cycle.name}); rename one"
            )
        seen_cycles.setdefault(cycle.name, (name, cycle))  # the same cycle given twice (wltp, wltc) runs once
    return [
        PlannedRun(label, spec, cycle, f"{path.stem}-{cycle.name}")
        for _, cycle in seen_cycles.values()
        for label, path, spec in unique_specs
    ]


def _groups(plans: Sequence[PlannedRun]) -> list[list[PlannedRun]]:
    """Runs that can share one engine batch: same cycle, same time step."""
    groups: dict[tuple, list[PlannedRun]] = {}
    for plan in plans:
        groups.setdefault((plan.cycle.name, plan.spec.simulation.time_step_s), []).append(plan)
    return list(groups.values())


def simulate_batch(
    plans: Sequence[PlannedRun], methods: tuple[str, ...], executor: str = DEFAULT_EXECUTOR, dispatch=None
) -> Iterator[tuple[PlannedRun, RunOutcome]]:
    """Simulate every planned run, the runs of a group together, a group a task of ``dispatch``
    (``studies.dispatch``: in this process by default, or on a Dask cluster): yields (plan,
    outcome) a run, group by group in order, so that whoever writes them holds a group's traces
    or two at a time."""
    from evcli.studies.dispatch import InProcess

    groups = _groups(plans)
    tasks = [([p.spec for p in group], [p.config_label for p in group], group[0].cycle) for group in groups]
    outcomes = (dispatch or InProcess()).ordered(run_group, tasks, options=(methods, executor))
    for group, group_outcomes in zip(groups, outcomes, strict=True):
        yield from zip(group, group_outcomes, strict=True)


def run_group(_shared, specs, labels, cycle: DriveCycle, methods, executor: str) -> list[RunOutcome]:
    """The outcomes of a group of runs that share a cycle and a step (a task: any process can
    run it)."""
    return run_vehicles(specs, labels, cycle, methods, executor)
