"""Sweeps on a Dask LocalCluster against the local executor, on this machine: wall time and the
peak memory of the client and of each worker, for 1,000,000 backward and 100,000 forward UDDS
variants of the Focus; then the overhead Dask adds per part, and the part size at which it falls
below 5 % of the sweep's time.

Each sweep runs in a process of its own (so that each peak is its own), writes its table as
Parquet into a temporary folder, and prints one JSON line; this script gathers them into tables.

    python benchmarks/dask_sweep.py            # the whole study (about ten minutes on 2 cores)
    python benchmarks/dask_sweep.py --quick    # 100,000 backward and 10,000 forward variants
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tabulate import tabulate

WORKERS = 2
# the varied fields: three of them, `count` values each, so count^3 variants
FIELDS = ("body.mass_kg=1400:2000:{n}", "road_load.drag_coefficient=0.22:0.32:{n}", "battery.initial_soc_pct=60:84:{n}")


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def one_sweep(method: str, per_field: list[int], executor: str, part: int | None) -> dict:
    """One sweep in this process: its wall time, parts, and peak memory here and on each worker."""
    import evcli
    from evcli.outputs.sweep_report import write_sweep
    from evcli.studies.dispatch import DaskCluster, InProcess
    from evcli.studies.sweep import make_plan, part_count, sweep_parts, sweep_variants

    varies = [field.format(n=n) for field, n in zip(FIELDS, per_field, strict=False)]
    plan = make_plan("focus", evcli.load_spec("focus"), "udds", varies, (method,), None, 0)
    where_to = DaskCluster(None, WORKERS) if executor == "dask" else InProcess()
    with tempfile.TemporaryDirectory() as folder, where_to as where:
        start = time.perf_counter()
        variants = sweep_variants(plan)
        parts = sweep_parts(plan, variants, False, "compiled", part, where)
        write_sweep(Path(folder), plan, variants, parts, plots=False, table_format="parquet")
        wall_s = time.perf_counter() - start
        workers = sorted(where.client.run(_peak_rss_mib).values()) if executor == "dask" else []
        table_mb = (Path(folder) / "sweep.parquet").stat().st_size / 1e6
    return {"method": method, "variants": variants.count, "executor": executor, "parts": part_count(plan, part),
            "wall_s": wall_s, "client_mib": _peak_rss_mib(), "worker_mib": workers, "table_mb": table_mb}  # fmt: skip


def _run(method: str, per_field: list[int], executor: str, part: int | None = None) -> dict:
    """:func:`one_sweep` in a new process (a kernel compiled before is loaded from the cache)."""
    argv = [sys.executable, __file__, "--one", method, ",".join(map(str, per_field)), executor, str(part or 0)]
    done = subprocess.run(argv, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(quick: bool) -> None:
    big = {"backward": [100, 100, 100], "forward": [100, 100, 10]}
    if quick:
        big = {"backward": [100, 100, 10], "forward": [100, 10, 10]}
    _run("forward", [2], "local")  # compile (or load) every kernel once before anything is timed
    _run("backward", [2], "local")
    rows = []
    for method, per_field in big.items():
        for executor in ("local", "dask"):
            r = _run(method, per_field, executor)
            rows.append([method, f"{r['variants']:,}", executor, r["parts"], f"{r['wall_s']:.1f}",
                         f"{r['client_mib']:.0f}", ", ".join(f"{m:.0f}" for m in r["worker_mib"]) or "-",
                         f"{r['table_mb']:.0f}"])  # fmt: skip
    print(f"Whole sweeps over UDDS, the table as Parquet, {WORKERS} workers of a thread each:\n")
    headers = ["method", "variants", "executor", "parts", "wall s", "client peak MiB", "worker peaks MiB", "table MB"]
    print(tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True))
    print()
    overhead = {"forward": ([100, 10, 10], [64, 256, 1024]), "backward": ([100, 100, 10], [1024, 4096, 20480])}
    rows = []
    for method, (per_field, parts) in overhead.items():
        for part in parts:
            local, dask = _run(method, per_field, "local", part), _run(method, per_field, "dask", part)
            extra_s = dask["wall_s"] - local["wall_s"]
            rows.append([method, f"{local['variants']:,}", part, local["parts"], f"{local['wall_s']:.2f}",
                         f"{dask['wall_s']:.2f}", f"{extra_s / local['parts'] * 1000:.0f}",
                         f"{extra_s / local['wall_s'] * 100:+.1f}"])  # fmt: skip
    print("Dask's overhead against the part size (from the cluster's first task; its start and stop not included):\n")
    headers = ["method", "variants", "part", "parts", "local s", "dask s", "extra ms a part", "overhead %"]
    print(tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True))


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--one":
        method, counts, executor, part = sys.argv[2:6]
        print(json.dumps(one_sweep(method, [int(c) for c in counts.split(",")], executor, int(part) or None)))
    else:
        main(quick="--quick" in sys.argv)
