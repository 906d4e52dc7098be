"""Sweeps and batches on a Dask cluster (``--executor dask``): the same results, bit for bit, as
the local executor's, whatever the workers and the order they finish in; a worker killed
mid-sweep costs nothing but time; the Parquet table reads back; an unreachable scheduler, a
missing dask and an interrupted sweep each end in one line, with nothing written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import evcli
from tests.conftest import FOCUS_YAML, REPO, focus_sweep, invoke

distributed = pytest.importorskip("distributed")  # the test extra installs it: CI runs these

# a sweep of both methods in parts of 7 variants, its first 9 invalid (an SOC floor of 85 % above
# the initial 80.7 %), so that its first part is all invalid and its second mixed
SWEEP = [*focus_sweep("battery.soc_min_pct=85,10,20,30", "road_load.drag_coefficient=0.22:0.32:9", cycle="ece15",
                      method=None), "--chunk", "7"]  # fmt: skip


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of two worker processes, a thread each, for the module's tests."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
        yield c


def _files(folder) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file() and p.name != ".evsim-files"}


def test_a_sweep_on_two_workers_is_the_local_sweep_bit_for_bit(cluster, tmp_path):
    local = invoke(*SWEEP, "--out", tmp_path / "local")
    assert local.exit_code == 0, local.output
    on_dask = invoke(*SWEEP, "--executor", "dask", "--scheduler", cluster.scheduler_address, "--out", tmp_path / "dask")
    assert on_dask.exit_code == 0, on_dask.output
    assert _files(tmp_path / "dask") == _files(tmp_path / "local")
    table = evcli.read_sweep(tmp_path / "local")
    assert len(table) == 36 and (table["valid"] == 0).sum() == 9  # the premise: invalid variants among them
    # each worker made (compiled, or loaded from the cache) each kernel it needed once, and took
    # it again for its later parts: 5 parts simulated (the first is all invalid), each asking for
    # the backward and the forward drive, 10 asks in all, at most 2 of them made on each worker
    with distributed.Client(cluster) as client:
        kernels = client.run(_kernels_made_and_reused)
    assert len(kernels) == 2 and sum(made + reused for made, reused in kernels.values()) == 10, kernels
    assert all(made <= 2 for made, _ in kernels.values()), kernels


def _kernels_made_and_reused() -> tuple[int, int]:
    from evcli.engine import kernel

    info = kernel.kernel_for.cache_info()
    return info.misses, info.hits


def test_a_worker_killed_mid_sweep_changes_nothing(tmp_path):
    """One of two workers is killed (SIGKILL) while it holds a task, as soon as a written part
    finds one busy: its tasks run again, and the sweep is whole and the same as the local one."""
    from evcli.outputs.sweep_report import write_sweep
    from evcli.studies.dispatch import DaskCluster
    from evcli.studies.sweep import make_plan, part_count, sweep_parts, sweep_variants

    spec = evcli.load_spec("focus")
    plan = make_plan("focus", spec, "udds", ["body.mass_kg=1400:2000:640"], ("forward",), None, 0)
    variants = sweep_variants(plan)
    (tmp_path / "local").mkdir()
    write_sweep(tmp_path / "local", plan, variants, sweep_parts(plan, variants, False, size=64), plots=False)
    killed, written = [], []
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as local,
        DaskCluster(local.scheduler_address) as dask,
    ):

        def kill_a_busy_worker(_done):
            written.append(1)
            busy = [address for address, tasks in dask.client.processing().items() if tasks]
            if busy and not killed:
                pid = dask.client.run(os.getpid, workers=[busy[0]])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(len(written))

        (tmp_path / "dask").mkdir()
        parts = sweep_parts(plan, variants, False, size=64, dispatch=dask)
        write_sweep(tmp_path / "dask", plan, variants, parts, plots=False, progress=kill_a_busy_worker)
    assert killed and killed[0] < part_count(plan, 64)  # the premise: killed while parts were left
    assert _files(tmp_path / "dask") == _files(tmp_path / "local")


def test_a_batch_on_the_cluster_is_the_local_batch(cluster, tmp_path):
    args = ["batch", FOCUS_YAML, REPO / "configs" / "leaf2013.yaml", "--cycles", "ece15,hwfet", "--quiet"]
    assert invoke(*args, "--out", tmp_path / "local").exit_code == 0
    done = invoke(*args, "--executor", "dask", "--scheduler", cluster.scheduler_address, "--out", tmp_path / "dask")
    assert done.exit_code == 0, done.output
    for name in ("batch.json", "summary.csv", "summary.md"):
        assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name


def test_the_parquet_table_reads_back_as_the_csv_table(tmp_path):
    """The same sweep as sweep.csv and as sweep.parquet: the same columns, units in their names,
    the same rows; the CSV's numbers to its 10 significant digits, the Parquet's in full."""
    assert invoke(*SWEEP, "--out", tmp_path / "csv").exit_code == 0
    assert invoke(*SWEEP, "--format", "parquet", "--out", tmp_path / "pq").exit_code == 0
    assert not (tmp_path / "pq" / "sweep.csv").exists() and (tmp_path / "pq" / "sweep.parquet").is_file()
    from_csv, from_parquet = evcli.read_sweep(tmp_path / "csv"), evcli.read_sweep(tmp_path / "pq")
    assert list(from_parquet.columns) == list(from_csv.columns)
    assert "forward.j2951_iwr_pct" in from_parquet.columns and "backward.net_battery_energy_kwh" in from_parquet
    assert list(from_parquet.index) == list(from_csv.index)
    numbers = [c for c in from_csv.columns if c != "problem"]
    np.testing.assert_allclose(from_parquet[numbers].to_numpy(float), from_csv[numbers].to_numpy(float), rtol=1e-9)
    assert (from_parquet["problem"].isna() == from_csv["problem"].isna()).all()


def test_an_unreachable_scheduler_is_one_line_naming_it(tmp_path, monkeypatch):
    from evcli.studies import dispatch

    monkeypatch.setattr(dispatch, "CONNECT_TIMEOUT_S", 1.0)
    address = "tcp://127.0.0.1:9"  # the discard port: nothing listens there
    result = invoke(*SWEEP, "--executor", "dask", "--scheduler", address, "--out", tmp_path / "out")
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and f"--scheduler {address}: no Dask scheduler answered" in result.stderr
    assert not (tmp_path / "out").exists()


def test_without_dask_the_cli_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` then fails
    result = invoke(*SWEEP, "--executor", "dask", "--out", tmp_path / "out")
    assert result.exit_code == 2 and result.stderr.count("\n") == 1
    assert "pip install -e '.[dask]'" in result.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("option", [["--scheduler", "tcp://127.0.0.1:8786"], ["--workers", "2"]])
def test_a_cluster_option_without_dask_is_refused(tmp_path, option):
    result = invoke(*SWEEP, *option, "--out", tmp_path / "out")
    assert result.exit_code == 2 and f"{option[0]} {option[1]}: is for --executor dask" in result.stderr


# Ctrl-C as a terminal sends it, to the whole process group (evsim and the local cluster's
# workers), the moment the sweep's first part comes in
CTRL_C_AT_FIRST_PART = """
import os, signal, sys
import evcli.outputs.sweep_report as report

original = report.SweepTable.add
def add(self, part):
    os.killpg(0, signal.SIGINT)
    return original(self, part)
report.SweepTable.add = add
sys.argv = ["evsim", *sys.argv[1:]]
from evcli import main
main()
"""


def test_ctrl_c_during_a_sweep_on_a_local_cluster_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    argv = [*SWEEP, "--executor", "dask", "--workers", "2", "--out", out, "--no-plots"]
    child = subprocess.Popen([sys.executable, "-c", CTRL_C_AT_FIRST_PART, *map(str, argv)], cwd=REPO,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    stderr = child.communicate(timeout=180)[1]
    assert child.returncode == 130, stderr
    assert stderr.endswith("evsim: interrupted; no results were written\n"), stderr
    assert list(tmp_path.iterdir()) == []


def test_the_python_api_sweeps_on_the_cluster(cluster, tmp_path):
    """``evcli.sweep(..., executor="dask")``, the API's match of the option: the same table."""
    args = ("focus", "ece15", ["body.mass_kg=1500:1900:9"])
    local = evcli.sweep(*args, tmp_path / "local", method="backward", chunk=4)
    on_dask = evcli.sweep(*args, tmp_path / "dask", method="backward", chunk=4, executor="dask",
                          scheduler=cluster.scheduler_address, table_format="parquet")  # fmt: skip
    from_csv, from_parquet = evcli.read_sweep(local), evcli.read_sweep(on_dask)
    assert list(from_parquet.columns) == list(from_csv.columns) and len(from_parquet) == 9
    np.testing.assert_allclose(from_parquet["backward.net_battery_energy_kwh"],
                               from_csv["backward.net_battery_energy_kwh"], rtol=1e-9)  # fmt: skip
    assert from_parquet["backward.net_battery_energy_kwh"].is_monotonic_increasing


def test_a_worker_with_another_evsim_is_refused(cluster, tmp_path, monkeypatch):
    """The client's evsim differs from the workers' (as if edited after they started): refused in
    one line naming a worker, before anything runs."""
    from evcli.studies import dispatch

    real = dispatch.evsim_source_hash
    monkeypatch.setattr(dispatch, "evsim_source_hash", lambda: "0" * 16)  # this process only
    result = invoke(*SWEEP, "--executor", "dask", "--scheduler", cluster.scheduler_address, "--out", tmp_path / "o")
    assert result.exit_code == 2 and result.stderr.count("\n") == 1, result.stderr
    assert f"runs another evsim (source {real()}, here {'0' * 16})" in result.stderr
    assert not (tmp_path / "o").exists()
