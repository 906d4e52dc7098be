"""Wall time of `evsim batch configs/*.yaml` (udds, nedc, wltp), with and without its figures,
against the same runs as separate `evsim run` processes. Prints figures, asserts nothing.

    python benchmarks/bench_batch.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CYCLES = ("udds", "nedc", "wltp")


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, cwd=REPO)
    return time.perf_counter() - start


def main() -> None:
    evsim = [sys.executable, "-m", "evcli"]  # as the evsim script starts
    configs = sorted(str(p.relative_to(REPO)) for p in (REPO / "configs").glob("*.yaml"))
    with tempfile.TemporaryDirectory() as tmp:
        batch_s = min(timed([*evsim, "batch", *configs, "--out", f"{tmp}/batch-{i}", "--quiet"]) for i in range(2))
        bare = [*evsim, "batch", *configs, "--quiet", "--no-plots"]
        bare_s = min(timed([*bare, "--out", f"{tmp}/bare-{i}"]) for i in range(2))
        separate_s = 0.0
        for config in configs:
            for cycle in CYCLES:
                out = f"{tmp}/{Path(config).stem}-{cycle}"
                separate_s += timed([*evsim, "run", config, "--cycle", cycle, "--out", out, "--quiet"])
    runs = len(configs) * len(CYCLES)
    print(f"evsim batch, {len(configs)} configs x {len(CYCLES)} cycles ({runs} runs): {batch_s:6.2f} s wall")
    print(f"the same {runs} runs as separate evsim run processes:      {separate_s:6.2f} s in sum")
    print(f"speed-up: {separate_s / batch_s:.1f}x")
    print(f"evsim batch --no-plots: {bare_s:6.2f} s wall: its {runs * 8 + 1} figures add {batch_s - bare_s:.2f} s")


if __name__ == "__main__":
    main()
