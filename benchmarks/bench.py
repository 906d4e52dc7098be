"""Speed of evsim on this machine, against an earlier version in the same run: prints figures,
asserts nothing.

    python benchmarks/bench.py                      # this tree only
    python benchmarks/bench.py --against 3417c41    # and an earlier commit, side by side
    python benchmarks/bench.py --quick              # fewer repeats, smaller sweeps

Figures (Focus on UDDS):
- the engine call for one vehicle, backward and forward at the config's 0.1 s, with traces kept
  (as `evsim run` calls it), for each executor;
- whole processes, the median of several runs with their peak memory, the trees taken in turn
  run by run: `evsim run configs/focus.yaml --cycle udds`, with and without its figures; a
  10,000-variant forward sweep and a 100,000-variant backward sweep (mass x drag x capacity,
  summaries only, no figures);
- the first `evsim run` and the first sweep after an install (an empty kernel cache), which
  compile the kernels, each tree in turn.

An earlier commit is checked out into a temporary git worktree and run from there with the
same Python and packages (its numba cache is warmed first).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TIME = "/usr/bin/time"  # GNU time: a finished process's wall time and peak memory

# the engine call of one vehicle, in a fresh process of the tree at sys.argv[1]
ENGINE_CALL = """
import sys, time
sys.path.insert(0, sys.argv[1])
try:
    from evcli.engine.simulation import cycle_grid, simulate
    from evcli.inputs.cycles import resolve_cycle
    from evcli.inputs.spec import load_spec
except ImportError:  # before the layers were folders
    from evcli.cycles import resolve_cycle
    from evcli.engine.run import cycle_grid, simulate
    from evcli.spec import load_spec
spec = load_spec(sys.argv[1] + "/configs/focus.yaml")
try:
    from evcli.engine.assembly import assemble
    vehicle, driver, dt = assemble([spec])
    call = lambda m, g, ex: simulate(m, vehicle, driver, g, True, ex)
    executors = sys.argv[2].split(",")
except ImportError:  # before the one-step rewrite: one numpy engine per method
    from evcli.engine.params import vehicle_params
    vehicle, dt = vehicle_params([spec]), spec.simulation.time_step_s
    call = lambda m, g, ex: simulate(m, vehicle, g)
    executors = ["numpy"]
for method in ("backward", "forward"):
    grid = cycle_grid(method, resolve_cycle("udds"), dt)
    for executor in executors:
        call(method, grid, executor)
        repeats = int(sys.argv[3]) if executor == "compiled" else 2  # numpy's forward call takes seconds
        best = min((lambda t: (call(method, grid, executor), time.perf_counter() - t)[1])(time.perf_counter())
                   for _ in range(repeats))
        print(f"{method} {executor} {best * 1e3:.2f}")
"""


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


def measured(tree: Path, args: list[str], env: dict) -> tuple[float, float]:
    """(wall time [s], peak memory [MiB]) of one `python -m evcli ARGS` process in ``tree``."""
    with tempfile.NamedTemporaryFile("r") as report:
        command = [TIME, "-f", "%e %M", "-o", report.name, sys.executable, "-m", "evcli", *args]
        subprocess.run(command, cwd=tree, env={**env, "PYTHONPATH": str(tree)}, check=False, capture_output=True)
        wall_s, peak_kb = report.read().split()[-2:]
    return float(wall_s), float(peak_kb) / 1024


def alternated(runs: int, trees: list[tuple[str, Path]], args: list[str]) -> dict[str, str]:
    """'median s (min-max), peak MiB' of ``runs`` runs of each tree, the trees taken in turn (A B A
    B ...) after one warm-up each, so that a drift of the machine's speed falls on both alike."""
    env = dict(os.environ)
    for _, tree in trees:
        measured(tree, args, env)
    times: dict[str, list[float]] = {label: [] for label, _ in trees}
    peaks: dict[str, list[float]] = {label: [] for label, _ in trees}
    for _ in range(runs):
        for label, tree in trees:
            wall_s, peak_mib = measured(tree, args, env)
            times[label].append(wall_s)
            peaks[label].append(peak_mib)
    return {
        label: f"{statistics.median(t):6.2f} s ({min(t):.2f}-{max(t):.2f}), {max(peaks[label]):5.0f} MiB"
        for label, t in times.items()
    }


def whole_processes(trees: list[tuple[str, Path]], runs: int, forward_count: int, backward_count: int,
                    tmp: str) -> None:  # fmt: skip
    out = ["--out", f"{tmp}/out", "--force", "--quiet", "--no-plots"]
    run = ["run", "configs/focus.yaml", "--cycle", "udds", *out]
    drawn = run[: run.index("--no-plots")] + run[run.index("--no-plots") + 1 :]
    commands = {"evsim run configs/focus.yaml --cycle udds --no-plots:": run,
                "evsim run configs/focus.yaml --cycle udds (figures):  ": drawn}  # fmt: skip
    for method, count in (("forward", forward_count), ("backward", backward_count)):
        varies = [x for v in grid_for(count) for x in ("--vary", v)]
        sweep = ["sweep", "configs/focus.yaml", "--cycle", "udds", "--method", method, *varies, *out]
        commands[f"{method:8s} sweep, {count:,} variants:             "] = sweep
    for title, args in commands.items():
        for label, figure in alternated(runs, trees, args).items():
            print(f"{label:8s} {title} {figure}")


def first_runs(trees: list[tuple[str, Path]], tmp: str) -> None:
    """`evsim run`, and a sweep of both methods, each with an empty kernel cache (as after an
    install), each tree in turn: each compiles the kernels it needs."""
    out = ["--out", f"{tmp}/first", "--force", "--quiet", "--no-plots"]
    commands = {
        "first evsim run after an install (compiles its kernels):            ":
            ["run", "configs/focus.yaml", "--cycle", "udds", *out],
        "first sweep of both methods after an install (compiles its kernels):":
            ["sweep", "configs/focus.yaml", "--cycle", "udds", "--vary", "body.mass_kg=1500:1900:100", *out],
    }  # fmt: skip
    for title, args in commands.items():
        for label, tree in trees:
            with tempfile.TemporaryDirectory(dir=tmp) as cache:
                wall_s, _ = measured(tree, args, {**os.environ, "EVSIM_CACHE_DIR": cache})
            print(f"{label:8s} {title} {wall_s:6.2f} s")


def engine_calls(label: str, tree: Path, repeats: int) -> None:
    lines = subprocess.run(
        [sys.executable, "-c", ENGINE_CALL, str(tree), "compiled,numpy", str(repeats)],
        check=True,
        capture_output=True,
        text=True,
        cwd=tree,
    ).stdout.split("\n")
    for line in filter(None, lines):
        method, executor, ms = line.split()
        print(f"{label:8s} engine call, one vehicle, {method:8s} UDDS, {executor:8s} executor: {float(ms):8.2f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--against", help="an earlier commit to time beside this tree")
    parser.add_argument("--quick", action="store_true", help="fewer repeats, smaller sweeps")
    args = parser.parse_args()
    runs, forward_count, backward_count = (2, 1_000, 10_000) if args.quick else (5, 10_000, 100_000)
    print(f"evsim benchmarks: {os.cpu_count()} cores, Python {sys.version.split()[0]}, {time.strftime('%Y-%m-%d')}")
    with tempfile.TemporaryDirectory() as tmp:
        trees = [("this", REPO)]
        if args.against:
            earlier = Path(tmp) / "earlier"
            subprocess.run(["git", "worktree", "add", "--detach", str(earlier), args.against], cwd=REPO, check=True,
                           capture_output=True)  # fmt: skip
            trees.append((args.against[:8], earlier))
        try:
            for label, tree in trees:
                engine_calls(label, tree, 3 if args.quick else 10)
            whole_processes(trees, runs, forward_count, backward_count, tmp)
            first_runs(trees, tmp)
        finally:
            if args.against:
                subprocess.run(["git", "worktree", "remove", "--force", str(earlier)], cwd=REPO, check=False)


if __name__ == "__main__":
    main()
