"""What numba costs any process that runs a cached kernel, before evsim does anything: prints
figures, asserts nothing.

    python benchmarks/numba_floor.py

A fresh process imports numpy, then numba, then calls a one-line function compiled earlier and
loaded from numba's on-disk cache (the first run of this script compiles it; the figures are
from the later runs). The first call of any cached function pays for numba's compiler context
(its typing and target registries), which every process pays once: this is the floor under the
compiled executor's whole-process time, whatever the kernel.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

PROBE = """
import time
t0 = time.perf_counter()
import numpy as np
t1 = time.perf_counter()
import numba
t2 = time.perf_counter()

@numba.njit(cache=True)
def one_line(x):
    return np.sqrt(x) + 1.0

one_line(2.0)
t3 = time.perf_counter()
print(f"{t1 - t0:.4f} {t2 - t1:.4f} {t3 - t2:.4f}")
"""


def main(runs: int = 7) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "probe.py"
        script.write_text(PROBE)
        env = {"NUMBA_CACHE_DIR": str(Path(tmp) / "cache"), "PATH": "/usr/bin:/bin"}
        subprocess.run([sys.executable, str(script)], env=env, check=True, capture_output=True)  # compiles
        command = [sys.executable, str(script)]
        outputs = [subprocess.run(command, env=env, check=True, capture_output=True, text=True) for _ in range(runs)]
        rows = [[float(x) for x in done.stdout.split()] for done in outputs]
    numpy_s, numba_s, call_s = (statistics.median(column) for column in zip(*rows, strict=True))
    print(f"numba floor, median of {runs} fresh processes (Python {sys.version.split()[0]}):")
    print(f"  import numpy                                {numpy_s:6.3f} s")
    print(f"  import numba                                {numba_s:6.3f} s")
    print(f"  first call of a cached one-line function    {call_s:6.3f} s")
    print(f"  numba's share of any compiled-executor run  {numba_s + call_s:6.3f} s")


if __name__ == "__main__":
    main()
