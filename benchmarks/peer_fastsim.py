"""evsim beside FASTSim 3 in one run: prints figures, asserts nothing.

    pip install fastsim==3.1.0 into a separate environment (it is no dependency of evsim), then
    python benchmarks/peer_fastsim.py --fastsim-python /path/to/that/env/bin/python

FASTSim's figures are its bundled BEV, the 2022 Renault Zoe ZE50 R135, over its own bundled UDDS
at the cycle's 1 s step (how FASTSim runs it), state history kept as by default: the whole process
(import, load, one drive) and one `SimDrive.walk()` (the median of 20 in one process). evsim's are
the Focus over UDDS: `evsim run ... --no-plots` as a whole process and a 10,000-variant forward
sweep, whose time is set against "1/100 of a FASTSim run" per variant. The two tools' processes
are taken in turn, run by run (medians of ``--runs``), so a drift of the machine's speed falls on
both alike.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

FASTSIM_PROCESS = """
import fastsim as fsim
vehicle, cycle = fsim.Vehicle.from_resource("2022_Renault_Zoe_ZE50_R135.yaml"), fsim.Cycle.from_resource("udds.csv")
fsim.SimDrive(vehicle, cycle).walk()
"""

FASTSIM_WALK = """
import statistics, time
import fastsim as fsim
vehicle, cycle = fsim.Vehicle.from_resource("2022_Renault_Zoe_ZE50_R135.yaml"), fsim.Cycle.from_resource("udds.csv")
times = []
for _ in range(20):
    drive = fsim.SimDrive(vehicle, cycle)
    start = time.perf_counter()
    drive.walk()
    times.append(time.perf_counter() - start)
print(statistics.median(times))
"""

# 25 x 20 x 20 = 10,000 variants
SWEEP_VARIES = ["--vary", "body.mass_kg=1400:2000:25", "--vary", "road_load.drag_coefficient=0.22:0.32:20",
                "--vary", "battery.capacity_kwh=18:30:20"]  # fmt: skip


def wall_s(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, cwd=REPO, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fastsim-python", required=True, help="a Python with fastsim 3.1.0 installed")
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = ["--out", f"{tmp}/out", "--force", "--quiet", "--no-plots"]
        commands = {
            "FASTSim 3.1.0 whole process (import, load, one UDDS drive)": [args.fastsim_python, "-c", FASTSIM_PROCESS],
            "evsim run configs/focus.yaml --cycle udds --no-plots     ":
                [sys.executable, "-m", "evcli", "run", "configs/focus.yaml", "--cycle", "udds", *out],
            "evsim forward sweep, 10,000 variants over UDDS            ":
                [sys.executable, "-m", "evcli", "sweep", "configs/focus.yaml", "--cycle", "udds", "--method",
                 "forward", *SWEEP_VARIES, *out],
        }  # fmt: skip
        for command in commands.values():  # warm-up: kernels loaded, files in the page cache
            wall_s(command)
        times: dict[str, list[float]] = {title: [] for title in commands}
        walks: list[float] = []
        for _ in range(args.runs):
            for title, command in commands.items():
                times[title].append(wall_s(command))
            walk = subprocess.run([args.fastsim_python, "-c", FASTSIM_WALK], check=True, capture_output=True, text=True)
            walks.append(float(walk.stdout))
    print(f"evsim beside FASTSim, medians of {args.runs} runs taken in turn:")
    for title, t in times.items():
        print(f"  {title} {statistics.median(t):6.2f} s ({min(t):.2f}-{max(t):.2f})")
    walk_s = statistics.median(walks)
    sweep_s = statistics.median(times["evsim forward sweep, 10,000 variants over UDDS            "])
    print(f"  FASTSim 3.1.0 one SimDrive.walk() over UDDS (1 s step)      {walk_s * 1e3:6.1f} ms")
    print(f"  1/100 of a FASTSim run, times 10,000 variants               {walk_s * 100:6.2f} s")
    print(f"  evsim's forward sweep per variant, in FASTSim runs          1/{walk_s * 10_000 / sweep_s:.0f}")


if __name__ == "__main__":
    main()
