"""What each component kind costs the compiled kernel: the Focus, and the Focus with one component
of another kind, forward over UDDS, 1,024 vehicles in one engine call, kernels compiled and warm.

    python benchmarks/kinds.py

Prints the wall time of the engine call and the nanoseconds a vehicle-step (both cores). The
vehicles of another kind are the test suite's examples (tests/conftest.py): the Focus's motor
sampled as a 21 x 21 loss map, its EPA coast-down coefficients, an example SOC table, the example
lumped pack (its charge acceptance over temperature and SOC) and lumped cabin. A whole simulation
of a pack whose charge acceptance falls below its rating drives a twin at the rated acceptance
(the regeneration it refused, ``engine.simulation``): its time is printed beside.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from evcli.engine.assembly import assemble
from evcli.engine.executors import run, schedule_of
from evcli.engine.simulation import cycle_grid, simulate
from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import load_spec
from tests.conftest import (
    FOCUS_YAML,
    KIND_EXAMPLES,
    focus_as_loss_map,
    focus_on_its_coastdown,
    focus_with_soc_table,
)

VEHICLES = 1024


def main() -> None:
    focus = load_spec(FOCUS_YAML)
    kinds = {
        "loss_constants motor (the Focus)": focus,
        "loss_map motor, 21 x 21": focus_as_loss_map(focus),
        "coastdown road load": focus_on_its_coastdown(focus),
        "soc_table battery, 7 points": focus_with_soc_table(focus),
        "lumped battery_thermal": KIND_EXAMPLES["battery_thermal", "lumped"](),
        "lumped cabin": KIND_EXAMPLES["cabin", "lumped"](),
    }
    print(f"forward UDDS, {VEHICLES} vehicles in one call, warm (best of 3):")
    for label, spec in kinds.items():
        vehicle, driver, time_step_s = assemble([spec] * VEHICLES)
        grid = cycle_grid("forward", resolve_cycle("udds"), time_step_s)
        schedule = schedule_of(grid)
        engine_s = best_of(run, "compiled", "forward", vehicle, driver, schedule, False)
        whole_s = best_of(simulate, "forward", vehicle, driver, grid, False)
        per_step_ns = engine_s / (VEHICLES * grid.steps) * 1e9
        print(f"  {label:36s} {engine_s * 1e3:7.0f} ms  {per_step_ns:6.1f} ns a vehicle-step;  "
              f"simulate {whole_s * 1e3:6.0f} ms")  # fmt: skip


def best_of(call, *args, times: int = 3) -> float:
    call(*args)  # compiles (or loads) the kernel
    best_s = float("inf")
    for _ in range(times):
        start = time.perf_counter()
        call(*args)
        best_s = min(best_s, time.perf_counter() - start)
    return best_s


if __name__ == "__main__":
    main()
