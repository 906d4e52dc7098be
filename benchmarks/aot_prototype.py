"""Prototype, outside the package: the kernels `evsim run` needs for the default kinds (backward
and forward, traces kept, the Focus's kinds), built ahead of time with numba's pycc into an
extension module, then called from a fresh process that never imports numba. Prints figures,
asserts nothing; docs/performance.md ("Ahead-of-time compilation") gives what it printed.

    python benchmarks/aot_prototype.py

numba.pycc is still in numba 0.68 but pending deprecation (numba's deprecation notices); the
module is built for this machine's CPU. What it measures:
- the build: how long pycc takes for the two kernels (what an install would pay);
- a fresh process that imports numpy and the extension and drives the Focus over UDDS with both
  kernels (inputs prepared by evsim and pickled: what evsim itself would do without numba's import);
- that both give evsim's compiled results bit for bit (every total and trace value).
"""

from __future__ import annotations

import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
KERNELS = {"backward": (False, True, False, False), "forward": (True, True, True, False)}  # kernel_for's flags

CALL = """
import pickle, sys, time
t0 = time.perf_counter()
import numpy as np
sys.path.insert(0, sys.argv[1])
import evsim_aot
t1 = time.perf_counter()
jobs = pickle.load(open(sys.argv[1] + "/inputs.pkl", "rb"))
results = {}
for method, (args, rows_shape, totals_count) in jobs.items():
    rows, speeds, totals = np.zeros(rows_shape), np.zeros((1, 0)), np.empty((1, totals_count))
    t = time.perf_counter()
    getattr(evsim_aot, method)(*args, 0, 1, rows, speeds, totals)
    results[method] = (rows, totals, time.perf_counter() - t)
pickle.dump(results, open(sys.argv[1] + "/results.pkl", "wb"))
print(f"{t1 - t0:.4f} {'numba' in sys.modules}")
"""


def plain(value):
    """``value`` with every record (a named tuple of evsim's) as a plain tuple: the extension reads
    a record by position, and unpickling evsim's record classes would import evsim (and numba)."""
    return tuple(plain(v) for v in value) if isinstance(value, tuple) else value


def main() -> None:
    sys.path.insert(0, str(REPO))
    from numba.pycc import CC

    from evcli.engine import kernel
    from evcli.engine.assembly import assemble
    from evcli.engine.executors import _schedule_args, run, schedule_of
    from evcli.engine.lanes import lane, pack
    from evcli.engine.records import TRACE_COLUMNS
    from evcli.engine.simulation import cycle_grid
    from evcli.engine.totals import TOTALS
    from evcli.inputs.cycles import resolve_cycle
    from evcli.inputs.spec import load_spec

    vehicle, driver, time_step_s = assemble([load_spec(REPO / "configs" / "focus.yaml")])
    schedules = {m: schedule_of(cycle_grid(m, resolve_cycle("udds"), time_step_s)) for m in KERNELS}
    expected = {m: run("compiled", m, vehicle, driver, schedules[m], True) for m in KERNELS}  # JIT, cached
    with tempfile.TemporaryDirectory() as folder:
        cc = CC("evsim_aot")
        cc.output_dir = folder
        for method, flags in KERNELS.items():
            compiled = kernel.kernel_for(*flags)  # its signature: the one `evsim run` just used
            cc.export(method, compiled.signatures[0])(compiled.py_func)
        started = time.perf_counter()
        cc.compile()
        build_s = time.perf_counter() - started
        size_mb = sum(p.stat().st_size for p in Path(folder).glob("evsim_aot*")) / 2**20
        inputs = {}
        for method, schedule in schedules.items():
            args = (pack(vehicle), lane(vehicle, 0), pack(driver), lane(driver, 0), *_schedule_args(schedule, driver))
            inputs[method] = (plain(args), (1, schedule.steps + 1, len(TRACE_COLUMNS)), len(TOTALS))
        Path(folder, "inputs.pkl").write_bytes(pickle.dumps(inputs))
        walls, imports = [], []
        for _ in range(5):
            started = time.perf_counter()
            done = subprocess.run([sys.executable, "-c", CALL, folder], check=True, capture_output=True, text=True)
            walls.append(time.perf_counter() - started)
            import_s, numba_imported = done.stdout.split()
            imports.append(float(import_s))
        results = pickle.loads(Path(folder, "results.pkl").read_bytes())
    print(f"AOT prototype (numba.pycc), Python {sys.version.split()[0]}, {time.strftime('%Y-%m-%d')}")
    print(f"  build of the two kernels:                          {build_s:6.1f} s, {size_mb:.1f} MB")
    print(f"  fresh process: import numpy + the extension:        {statistics.median(imports):6.3f} s "
          f"(numba imported: {numba_imported})")  # fmt: skip
    print(f"  fresh process, both kernels driven (median of 5):   {statistics.median(walls):6.3f} s")
    for method, (rows, totals, call_s) in results.items():
        jit_totals, jit_rows, _ = expected[method]
        same = np.array_equal(totals, jit_totals) and np.array_equal(rows, jit_rows)
        print(f"  {method:8s} call {call_s * 1e3:6.2f} ms; bit for bit the JIT kernel's: {same}")


if __name__ == "__main__":
    main()
