"""Sweep throughput on this machine: prints figures, asserts nothing.

    python benchmarks/bench_sweep.py [--forward 10000] [--backward 100000]

Each sweep runs as its own `evsim sweep` process (Focus on UDDS, varying mass x drag x battery
capacity), timed whole (start-up, kernels, sweep.csv / sweep.md / figures written), with its peak
resident memory; and the same per-variant work through the single-run path (`evsim run`'s engine
call, one vehicle at a time) for the throughput ratio. A first one-variant sweep compiles the
numba kernels into their cache (timed and printed apart: a user pays it once per install).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from evcli.engine.params import vehicle_params

from evcli.cycles import resolve_cycle
from evcli.engine.run import cycle_grid, simulate
from evcli.spec import load_spec

REPO = Path(__file__).resolve().parents[1]


def grid_for(count: int) -> list[str]:
    """--vary options whose Cartesian product has ``count`` variants (count = a * b * c)."""
    for a in range(round(count ** (1 / 3)), 0, -1):
        if count % a == 0:
            rest = count // a
            for b in range(round(rest**0.5), 0, -1):
                if rest % b == 0:
                    c = rest // b
                    return [
                        f"body.mass_kg=1400:2000:{a}",
                        f"road_load.drag_coefficient=0.22:0.32:{b}",
                        f"battery.capacity_kwh=18:30:{c}",
                    ]
    return [f"body.mass_kg=1400:2000:{count}"]


PEAK_PROBE = (
    "import resource, sys\n"
    "from evcli.cli import app\n"
    "code = 0\n"
    "try:\n    app(sys.argv[1:])\nexcept SystemExit as exit:\n    code = exit.code\n"
    "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n"
    "sys.exit(code)\n"
)


def sweep_process(method: str, count: int, tmp: str) -> tuple[float, float]:
    """(wall time [s], peak resident memory [MiB]) of one `evsim sweep` process."""
    varies = [x for v in grid_for(count) for x in ("--vary", v)]
    args = [
        "sweep",
        str(REPO / "configs" / "focus.yaml"),
        "--cycle",
        "udds",
        "--method",
        method,
        *varies,
        "--out",
        f"{tmp}/{method}",
        "--quiet",
    ]
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", PEAK_PROBE, *args], check=True, capture_output=True, text=True)
    wall = time.perf_counter() - start
    return wall, int(done.stderr.strip().splitlines()[-1]) / 1024


def focus_on_udds(method: str, count: int):
    """(``count`` Focus vehicles, the UDDS grid of ``method`` at the configured step)."""
    spec = load_spec(REPO / "configs" / "focus.yaml")
    return vehicle_params([spec] * count), cycle_grid(method, resolve_cycle("udds"), spec.simulation.time_step_s)


def single_path_s(method: str, runs: int) -> float:
    """Time per vehicle through the single-run engine path  [s]."""
    vehicle, grid = focus_on_udds(method, 1)
    start = time.perf_counter()
    for _ in range(runs):
        simulate(method, vehicle, grid, keep_traces=False)
    return (time.perf_counter() - start) / runs


def kernel_ns_per_step(method: str, count: int) -> float:
    """The fused kernel alone, ``count`` Focus variants on UDDS: ns per vehicle and step."""
    from evcli.engine.fused import fused_totals

    vehicle, grid = focus_on_udds(method, count)
    fused_totals(method, vehicle, grid)  # loaded (or compiled) and warmed
    start = time.perf_counter()
    fused_totals(method, vehicle, grid)
    return (time.perf_counter() - start) / (count * grid.steps) * 1e9


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--forward", type=int, default=10_000)
    parser.add_argument("--backward", type=int, default=100_000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for method in ("forward", "backward"):
            wall, _ = sweep_process(method, 1, f"{tmp}/warm")
            print(f"{method:8s} one-variant sweep (numba kernels compiled or loaded from cache): {wall:.2f} s")
        for method, count, single_runs in (("forward", args.forward, 5), ("backward", args.backward, 200)):
            wall, peak_mib = sweep_process(method, count, tmp)
            per_single = single_path_s(method, single_runs)
            print(
                f"{method:8s} sweep of {count} variants: {wall:7.2f} s wall, peak memory {peak_mib:7.0f} MiB, "
                f"{wall / count * 1e3:.3f} ms per variant"
            )
            print(
                f"{'':8s} one at a time through the single-run path: {per_single * 1e3:.2f} ms per variant "
                f"-> throughput ratio {per_single * count / wall:.1f}x"
            )
    for method, count in (("forward", 2048), ("backward", 20_480)):
        print(f"{method:8s} fused kernel alone: {kernel_ns_per_step(method, count):.1f} ns per vehicle and step")


if __name__ == "__main__":
    main()
