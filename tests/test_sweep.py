"""evsim sweep: variants equal their own runs; bad input; invalid variants; sampling; sweep files."""

from __future__ import annotations

import csv
import itertools
import json

import numpy as np
import pytest

import evcli
from tests.conftest import FOCUS_YAML, focus_sweep, invoke


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_sweep_variants_equal_their_own_runs(tmp_path):
    out = tmp_path / "sweep"
    varies = ("body.mass_kg=1500:1900:3", "road_load.drag_coefficient=0.24,0.30")
    result = invoke(*focus_sweep(*varies, method=None), "--out", out, "--quiet")
    assert result.exit_code == 0, result.output
    rows = _rows(out / "sweep.csv")
    assert len(rows) == 6 and all(r["valid"] == "1" for r in rows)
    text = FOCUS_YAML.read_text()
    for row in (rows[0], rows[5]):  # the first and the last variant
        mass, drag = float(row["body.mass_kg"]), float(row["road_load.drag_coefficient"])
        config = tmp_path / f"v{row['variant']}.yaml"
        config.write_text(
            text.replace("mass_kg: 1700 ", f"mass_kg: {mass!r} ").replace(
                "drag_coefficient: 0.26 ", f"drag_coefficient: {drag!r} "
            )
        )
        run_out = tmp_path / f"run{row['variant']}"
        assert invoke("run", config, "--cycle", "ece15", "--out", run_out, "--quiet").exit_code == 0
        single = json.loads((run_out / "summary.json").read_text())["methods"]
        for method, metrics in single.items():
            for key, value in metrics.items():
                cell = row[f"{method}.{key}"]
                if value is None:
                    assert cell == ""
                else:
                    assert float(cell) == pytest.approx(value, rel=1e-9, abs=1e-12), (method, key)
    md = (out / "sweep.md").read_text()
    assert "sensitivity" in md and "best and worst" in md


def test_invalid_variants_are_listed_and_the_rest_run(tmp_path):
    out = tmp_path / "sweep"
    # an SOC floor of 85 % lies above the Focus's initial 80.7 %: those variants are invalid
    result = invoke(*focus_sweep("battery.soc_min_pct=10,20,85", "body.mass_kg=1600,1800"), "--out", out)
    assert result.exit_code == 0, result.output
    assert "variant 4 is invalid" in result.stderr and "initial_soc_pct" in result.stderr
    rows = _rows(out / "sweep.csv")
    invalid = [r for r in rows if r["valid"] == "0"]
    assert [int(r["variant"]) for r in invalid] == [4, 5]  # the product runs the last --vary fastest
    assert all(r["backward.net_battery_energy_kwh"] == "" and r["problem"] for r in invalid)
    assert all(float(r["backward.net_battery_energy_kwh"]) > 0 for r in rows if r["valid"] == "1")
    assert "Invalid variants" in (out / "sweep.md").read_text()


def test_latin_hypercube_samples_one_per_stratum_and_repeat_with_the_seed(tmp_path):
    varies = ("body.mass_kg=1400:2000:2", "road_load.drag_coefficient=0.2:0.3:2")
    args = [*focus_sweep(*varies), "--samples", "20", "--seed", "3", "--quiet"]
    assert invoke(*args, "--out", tmp_path / "a").exit_code == 0
    assert invoke(*args, "--out", tmp_path / "b").exit_code == 0
    a, b = _rows(tmp_path / "a" / "sweep.csv"), _rows(tmp_path / "b" / "sweep.csv")
    assert a == b and len(a) == 20
    mass = np.array([float(r["body.mass_kg"]) for r in a])
    strata = np.floor((mass - 1400) / 600 * 20).astype(int)
    assert sorted(strata) == list(range(20))  # exactly one sample in each twentieth of the range


def test_a_sweep_file_runs_like_the_options(tmp_path):
    sweep_file = tmp_path / "mass.yaml"
    sweep_file.write_text(
        f"config: {FOCUS_YAML}\ncycle: ece15\nmethod: backward\nvary:\n  body.mass_kg: [1500, 1900]\n"
    )
    assert invoke("sweep", sweep_file, "--out", tmp_path / "f", "--quiet").exit_code == 0
    assert invoke(*focus_sweep("body.mass_kg=1500,1900"), "--out", tmp_path / "o", "--quiet").exit_code == 0
    assert (tmp_path / "f" / "sweep.csv").read_text() == (tmp_path / "o" / "sweep.csv").read_text()


@pytest.mark.parametrize(
    ("vary", "expected"),
    [
        ("body.mas_kg=1:2:3", ["unknown field 'body.mas_kg'", "did you mean 'body.mass_kg'"]),
        ("name=1,2", ["name is not a numeric field"]),
        ("driver.feedforward=0,1", ["driver.feedforward is not a numeric field"]),
        ("body.mass_kg=1500:1900:0", ["has no points"]),
        ("body.mass_kg=1500,heavy", ["'heavy' is not a number"]),
        ("body.mass_kg=1500,-5", ["body.mass_kg: must be >= 1.0", "-5"]),
        ("body.mass_kg", ["expected PATH=start:stop:count"]),
    ],
)
def test_bad_vary_is_one_line_exit_2(tmp_path, vary, expected):
    out = tmp_path / "o"
    result = invoke(*focus_sweep(vary, method=None), "--out", out)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and all(fragment in lines[0] for fragment in expected), lines
    assert not out.exists()


def test_traces_are_written_only_when_asked_and_with_a_size_warning(tmp_path):
    args = focus_sweep("body.mass_kg=1500,1700")
    assert invoke(*args, "--out", tmp_path / "plain").exit_code == 0
    assert not (tmp_path / "plain" / "traces").exists()
    result = invoke(*args, "--out", tmp_path / "traced", "--traces")
    assert result.exit_code == 0 and "warning: --traces writes one CSV per variant" in result.stderr
    traces = sorted(p.name for p in (tmp_path / "traced" / "traces").iterdir())
    assert traces == ["backward-0.csv", "backward-1.csv"]
    # the trace of variant 1 is the trace evsim run writes for that vehicle
    config = tmp_path / "v1.yaml"
    config.write_text(FOCUS_YAML.read_text().replace("mass_kg: 1700 ", "mass_kg: 1700.0 "))
    assert invoke("run", config, "--cycle", "ece15", "--method", "backward", "--out", tmp_path / "run").exit_code == 0
    assert (tmp_path / "traced" / "traces" / "backward-1.csv").read_bytes() == (
        tmp_path / "run" / "backward.csv"
    ).read_bytes()


def test_a_sweep_file_is_read_with_the_guarded_yaml_loader(tmp_path):
    sweep_file = tmp_path / "dup.yaml"
    sweep_file.write_text(f"config: {FOCUS_YAML}\ncycle: ece15\ncycle: udds\nvary:\n  body.mass_kg: [1500]\n")
    result = invoke("sweep", sweep_file, "--out", tmp_path / "o")
    assert result.exit_code == 2 and "duplicate key 'cycle'" in result.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("table_format", ["csv", "parquet"])
def test_the_table_has_a_row_per_variant_with_its_reason(tmp_path, table_format):
    """The table, written part by part: a row per variant in order; an invalid variant's reason
    (a comma in it, quoted in the CSV) in its own row, its metrics blank; a valid one's problem
    empty; a first part with no valid variant waits for the columns the next one brings."""
    from evcli.outputs.sweep_report import open_table
    from evcli.studies.sweep import SweepPart, SweepVariants

    count = 1003
    rng = np.random.default_rng(1)
    table = {"body.mass_kg": rng.uniform(1400, 2000, count)}
    valid = rng.random(count) > 0.1
    valid[:7] = False
    problems = [(int(i), f"reason, {i}") for i in np.flatnonzero(~valid)]
    consumption = np.where(valid, rng.uniform(10, 20, count), np.nan)
    with open_table(tmp_path, SweepVariants(table, valid, problems), table_format) as written:
        for first, size in ((0, 7), (7, 500), (507, 496)):
            mine = slice(first, first + size)
            summaries = {"backward": {"consumption_kwh_per_100km": consumption[mine]}} if valid[mine].any() else {}
            written.add(SweepPart(first, size, summaries, None))
    rows = evcli.read_sweep(tmp_path)
    assert list(rows.index) == list(range(count))
    np.testing.assert_allclose(rows["body.mass_kg"], table["body.mass_kg"], rtol=1e-9)
    np.testing.assert_allclose(rows["backward.consumption_kwh_per_100km"], consumption, rtol=1e-9)
    for index, reason in problems:
        assert rows.loc[index, "problem"] == reason and np.isnan(rows.loc[index, "backward.consumption_kwh_per_100km"])
    assert rows.loc[valid, "problem"].isna().all()


def _compiling_kernels(monkeypatch):
    """Each kernel the drive asks for compiles a small function first (one in no cache: numba
    compiles it, and broadcasts that it does), as a kernel not in the cache would."""
    import numba

    from evcli.engine import kernel

    real = kernel.kernel_for

    def kernel_for(*flags):
        fresh = numba.njit(lambda x: x + 1.0)  # a new function each time: never cached
        drive = real(*flags)

        def compile_then_drive(*args):
            fresh(1.0)
            return drive(*args)

        return compile_then_drive

    monkeypatch.setattr(kernel, "kernel_for", kernel_for)


@pytest.mark.parametrize(
    "command",
    [
        pytest.param(lambda: [*focus_sweep("body.mass_kg=1500,1700", method=None)], id="sweep"),
        pytest.param(lambda: ["run", FOCUS_YAML, "--cycle", "ece15"], id="run"),
        pytest.param(lambda: ["batch", FOCUS_YAML, "--cycles", "ece15,eudc", "--jobs", "1"], id="batch"),
    ],
)
def test_a_command_says_once_before_it_compiles_and_never_when_it_loads(tmp_path, monkeypatch, command):
    """The note comes from numba's own compile event: a command whose kernels are cached says
    nothing; one that compiles (several kernels: both methods, several cycles) says it once."""
    from evcli.engine.executors import COMPILE_NOTICE

    warm = invoke(*command(), "--out", tmp_path / "warm")
    assert warm.exit_code == 0 and "compiling" not in warm.stderr
    _compiling_kernels(monkeypatch)
    first = invoke(*command(), "--out", tmp_path / "first")
    assert first.exit_code == 0
    assert [line for line in first.stderr.splitlines() if "compiling" in line] == [f"evsim: note: {COMPILE_NOTICE}"]
    quiet = invoke(*command(), "--out", tmp_path / "quiet", "--quiet")
    assert quiet.exit_code == 0 and "compiling" not in quiet.stderr


def test_the_statistics_merged_part_by_part_are_those_of_the_whole():
    """sweep.md's spread and sensitivities come from moments merged part by part: for parts of
    any sizes they are numpy's standard deviation and least-squares slope of all the values."""
    from evcli.outputs.sweep_report import _Moments

    rng = np.random.default_rng(7)
    x = rng.uniform(1400, 2000, 1000)
    y = 0.004 * x + rng.normal(0.0, 0.5, 1000) + 6.0
    moments = _Moments()
    edges = [0, 1, 1, 7, 300, 301, 999, 1000]  # parts of one, of none, large and small
    for first, last in itertools.pairwise(edges):
        moments.add(x[first:last], y[first:last])
    slope, elasticity = moments.sensitivity()
    assert moments.n == 1000 and (moments.min_x, moments.max_x) == (x.min(), x.max())
    assert slope == pytest.approx(np.polyfit(x, y, 1)[0], rel=1e-10)
    assert elasticity == pytest.approx(slope * x.mean() / y.mean(), rel=1e-12)
    assert moments.std_y == pytest.approx(np.std(y), rel=1e-12)
