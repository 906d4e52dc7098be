"""What a first `evsim run` compiles, and how long each takes: the Focus over UDDS with both
methods and its J2951 ratings (the report's), in an empty kernel cache (a temporary EVSIM_CACHE_DIR), timed by
numba's own compile events (numba broadcasts ``numba:compile`` only for what is not in its cache).
Prints figures, asserts nothing.

    python benchmarks/compile_time.py

Each line is a kernel the run asked for: its compile, with every function it compiled on the
way (the first kernel types each physics function once; the others reuse them).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        os.environ["EVSIM_CACHE_DIR"] = cache  # read when the first kernel is made
        sys.path.insert(0, str(REPO))
        from numba.core import event

        from evcli.inputs.cycles import resolve_cycle
        from evcli.inputs.spec import load_spec
        from evcli.studies.run import run_vehicle

        open_compiles: list[float] = []
        kernels: list[tuple[str, float, int]] = []
        counted = [0]

        class Timer(event.Listener):
            def on_start(self, _event) -> None:
                open_compiles.append(time.perf_counter())
                counted[0] += 1

            def on_end(self, data) -> None:
                started = open_compiles.pop()
                if not open_compiles:  # a kernel the run asked for, not a function inside one
                    name = data.data["dispatcher"].py_func.__qualname__
                    kernels.append((name, time.perf_counter() - started, counted[0]))
                    counted[0] = 0

        event.register("numba:compile", Timer())
        started = time.perf_counter()
        outcome = run_vehicle(load_spec(REPO / "configs" / "focus.yaml"), "focus", resolve_cycle("udds"))
        _ = outcome.j2951  # the ratings the report shows, worked out when first asked for
        total_s = time.perf_counter() - started
    print(f"a first evsim run's kernels (Focus, UDDS), empty cache, {time.strftime('%Y-%m-%d')}:")
    for name, seconds, functions in kernels:
        print(f"  {name:40s} {seconds:6.2f} s  ({functions} functions compiled)")
    print(f"  {'the whole run (the kernels and the rest)':40s} {total_s:6.2f} s")


if __name__ == "__main__":
    main()
