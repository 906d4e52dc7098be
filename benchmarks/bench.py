"""Speed of evsim's engines on this machine: prints figures, asserts nothing.

    python benchmarks/bench.py            # all figures
    python benchmarks/bench.py --quick    # fewer repeats

Figures: backward UDDS run, forward UDDS run at the default step, a forward batch of 1,000
vehicles (per vehicle), and the whole-process time of `evsim run configs/focus.yaml --cycle udds`.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

from evcli.engine.params import vehicle_params

from evcli.cycles import resolve_cycle
from evcli.engine.run import cycle_grid, simulate
from evcli.spec import load_spec

REPO = Path(__file__).resolve().parents[1]


def best_of(repeats: int, work) -> float:
    """Smallest wall time of ``repeats`` calls  [s]."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--batch", type=int, default=1000, help="vehicles in the forward batch")
    args = parser.parse_args()
    repeats = 2 if args.quick else 5

    spec = load_spec(REPO / "configs" / "focus.yaml")
    udds = resolve_cycle("udds")
    dt = spec.simulation.time_step_s
    one = vehicle_params([spec])
    many = vehicle_params([spec] * args.batch)
    grids = {m: cycle_grid(m, udds, dt) for m in ("backward", "forward")}

    print(f"evsim benchmarks on {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    print(f"backward grid {grids['backward'].steps} steps, forward grid {grids['forward'].steps} steps (dt {dt} s)")
    backward_s = best_of(repeats * 10, lambda: simulate("backward", one, grids["backward"]))
    print(f"backward UDDS, one vehicle, traces kept: {backward_s * 1e3:8.2f} ms")
    forward_s = best_of(repeats, lambda: simulate("forward", one, grids["forward"]))
    print(f"forward  UDDS, one vehicle, traces kept: {forward_s * 1e3:8.1f} ms")
    batch_s = best_of(max(repeats // 2, 1), lambda: simulate("forward", many, grids["forward"], keep_traces=False))
    print(
        f"forward  UDDS, batch of {args.batch} (summaries): {batch_s:8.2f} s  = "
        f"{batch_s / args.batch * 1e3:.2f} ms per vehicle"
    )
    back_batch_s = best_of(repeats, lambda: simulate("backward", many, grids["backward"], keep_traces=False))
    print(
        f"backward UDDS, batch of {args.batch} (summaries): {back_batch_s:8.2f} s  = "
        f"{back_batch_s / args.batch * 1e3:.3f} ms per vehicle"
    )

    # whole `evsim run` processes, started as the evsim script starts them (python -m evcli)
    with tempfile.TemporaryDirectory() as tmp:
        config = str(REPO / "configs" / "focus.yaml")
        for cycle in ("udds", "ece15", "wltp"):
            command = [sys.executable, "-m", "evcli", "run", config, "--cycle", cycle, "--out", f"{tmp}/run"]
            process_s = best_of(3, partial(subprocess.run, [*command, "--force", "--quiet"], check=True))
            bare_s = best_of(3, partial(subprocess.run, [*command, "--force", "--quiet", "--no-plots"], check=True))
            name = f"evsim run configs/focus.yaml --cycle {cycle}"
            print(f"whole process: {name}:{' ' * 12}{process_s:6.2f} s")
            print(f"whole process: {name} --no-plots: {bare_s:6.2f} s")
            share = (process_s - bare_s) / process_s * 100
            print(f"the 8 figures add {process_s - bare_s:.2f} s = {share:.0f} % of the {cycle} run")


if __name__ == "__main__":
    main()
