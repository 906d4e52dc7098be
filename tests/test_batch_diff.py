"""evsim batch and evsim diff: equal to separate runs, diffs that mark what should move."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import REPO, invoke

CONFIGS = sorted(str(p) for p in (REPO / "configs").glob("*.yaml"))


def _heavier(tmp_path: Path, factor: float) -> Path:
    text = (REPO / "configs" / "focus.yaml").read_text()
    path = tmp_path / "heavy.yaml"
    path.write_text(text.replace("mass_kg: 1700 ", f"mass_kg: {1700 * factor:g} "))
    return path


UNCHANGED_BY_MASS = {  # backward: the schedule's speeds do not depend on the mass
    "distance_km",
    "duration_s",
    "initial_soc_pct",
    "aux_energy_kwh",
    "aero_work_kwh",
    "grade_work_kwh",
    "kinetic_change_kwh",
    "speed_rms_error_kmh",
    "speed_max_error_kmh",
    "epa_band_outside_s",
    "epa_band_inside_pct",
    "epa_excursions",
    "battery_power_limited_s",
    "epa_longest_excursion_s",
    "distance_short_km",
    "shortfall_time_s",
    "shortfall_longest_s",
    "shortfall_max_n",
    "shortfall_energy_kwh",
    "first_shortfall_time_s",
    "soc_floor_time_s",
    "soc_floor_distance_km",
    "range_at_soc_floor",  # the floor is not reached: the range is projected either way
    "undriven_schedule_km",
    "undriven_schedule_s",
    # an isothermal pack (the Focus's): its temperature is the conditions', and it stores no heat
    "battery_start_c",
    "battery_end_c",
    "battery_max_c",
    "battery_heat_stored_kwh",
    "regen_refused_kwh",  # ... and refuses no regeneration
    "regen_refused_pct",
    "battery_management_energy_kwh",  # ... and has no heater or chiller
    "battery_management_heat_kwh",
    # no cabin model (the Focus's): no HVAC draw, the cabin at the conditions' temperature
    "hvac_energy_kwh",
    "cabin_start_c",
    "cabin_end_c",
}
ROUNDING_ONLY = {"ledger_residual_kwh", "ledger_residual_pct", "mechanical_residual_kwh"}
DOWN_WITH_MASS = {"final_soc_pct", "range_km"}
EITHER_WAY = {"regen_efficiency_pct"}  # a ratio of two energies that both grow


def test_heavier_car_moves_exactly_the_energy_metrics(tmp_path):
    base, heavy = tmp_path / "base", tmp_path / "heavy"
    assert invoke("run", REPO / "configs" / "focus.yaml", "--cycle", "udds", "--out", base).exit_code == 0
    assert invoke("run", _heavier(tmp_path, 1.1), "--cycle", "udds", "--out", heavy).exit_code == 0
    result = invoke("diff", base, heavy, "--format", "json")
    assert result.exit_code == 1
    report = json.loads(result.output)
    assert report["provenance"] == {"focus/udds vs heavy/udds": ["config changed"]}
    backward = {c["metric"]: c for c in report["changes"] if c["method"] == "backward"}
    every = set(json.loads((base / "summary.json").read_text())["methods"]["backward"])
    should_move = every - UNCHANGED_BY_MASS - ROUNDING_ONLY
    assert {m for m, c in backward.items() if c["beyond_tolerance"]} == should_move
    assert not set(backward) & UNCHANGED_BY_MASS
    for metric in should_move - EITHER_WAY:
        sign = -1 if metric in DOWN_WITH_MASS else 1
        assert sign * backward[metric]["change"] > 0, metric
    # a 10 % heavier car: rolling resistance work scales with the mass exactly
    assert backward["rolling_work_kwh"]["change_pct"] == pytest.approx(10.0, rel=1e-9)


def test_two_identical_runs_have_no_changes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert invoke("run", REPO / "configs" / "focus.yaml", "--cycle", "ece15", "--out", out).exit_code == 0
    result = invoke("diff", a, b / "summary.json")
    assert result.exit_code == 0 and "No changes." in result.output


def test_batch_equals_separate_runs_file_for_file(tmp_path):
    """Every config over three cycles in one batch (the configs of each set of kinds one engine
    call a cycle, the runs shared out): each run's files are those of `evsim run` alone. Three
    short cycles show it as the CI's UDDS, NEDC and WLTP would."""
    assert len(CONFIGS) >= 3
    out = tmp_path / "batch"
    result = invoke("batch", *CONFIGS, "--cycles", "ece15,eudc,nycc", "--out", out, "--quiet")
    assert result.exit_code == 0, result.output
    folders = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(folders) == len(CONFIGS) * 3
    for config in CONFIGS:
        for cycle, name in (("ece15", "ece15"), ("eudc", "eudc"), ("nycc", "nycc")):
            alone = tmp_path / f"alone-{Path(config).stem}-{name}"
            assert invoke("run", config, "--cycle", cycle, "--out", alone, "--quiet").exit_code == 0
            in_batch = out / f"{Path(config).stem}-{name}"
            for file in ("backward.csv", "forward.csv", "report.md", "summary.json"):
                assert (in_batch / file).read_bytes() == (alone / file).read_bytes(), (in_batch, file)
    summary = (out / "summary.md").read_text()
    runs = len(CONFIGS) * 3
    assert summary.count("| backward |") == runs and summary.count("| forward  |") == runs
    rows = (out / "summary.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * runs
    batch = json.loads((out / "batch.json").read_text())
    assert batch["schema"] == "evsim.batch/1" and len(batch["runs"]) == runs


def test_diff_of_batches_lists_a_run_missing_on_one_side(tmp_path):
    full, part = tmp_path / "full", tmp_path / "part"
    focus, leaf = REPO / "configs" / "focus.yaml", REPO / "configs" / "leaf2013.yaml"
    assert (
        invoke("batch", focus, leaf, "--cycles", "ece15", "--out", full, "--quiet", "--method", "backward").exit_code
        == 0
    )
    assert invoke("batch", focus, "--cycles", "ece15", "--out", part, "--quiet", "--method", "backward").exit_code == 0
    result = invoke("diff", full, part)
    assert result.exit_code == 1
    assert f"Only in {full}: leaf2013/ece15" in result.output
    assert "0 metrics changed" in result.output


def test_diff_lists_a_metric_one_side_lacks_and_compares_the_rest(tmp_path):
    """Results of an evsim that had one figure fewer (range_km dropped from forward) are compared
    on the figures both have; the one-sided metric is listed, and counts as a difference (exit 1:
    the older results want regenerating), not as bad input."""
    out = tmp_path / "run"
    assert invoke("run", REPO / "configs" / "focus.yaml", "--cycle", "ece15", "--out", out, "--quiet").exit_code == 0
    document = json.loads((out / "summary.json").read_text())
    del document["methods"]["forward"]["range_km"]
    document["methods"]["backward"]["distance_km"] *= 1.01
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(document))
    result = invoke("diff", out, edited)
    assert result.exit_code == 1, result.stderr
    assert f"Metrics only in {out}: range_km (1 result)" in result.output
    assert "1 metric changed, 1 beyond tolerance; 0 run(s) on one side only; 1 metric(s) on one side only" in (
        result.output
    )
    report = json.loads(invoke("diff", out, edited, "--format", "json").output)
    assert report["metrics_only_a"] == {"range_km": ["focus/ece15 (forward)"]} and report["metrics_only_b"] == {}


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            ["batch", REPO / "configs" / "focus.yaml", "--cycles", "udds,nedcc"],
            ["unknown cycle 'nedcc'", "did you mean 'nedc'"],
        ),
        (["diff", REPO / "configs", REPO / "configs"], ["holds no evsim results"]),
    ],
)
def test_batch_and_diff_bad_input(tmp_path, args, expected):
    result = invoke(*args, *(["--out", tmp_path / "o"] if args[0] == "batch" else []))
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and all(fragment in lines[0] for fragment in expected), lines
    assert not (tmp_path / "o").exists()


def test_one_invalid_config_among_several_is_named_and_nothing_runs(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((REPO / "configs" / "focus.yaml").read_text().replace("gear_ratio: 7.82", "gear_ratio: -7.82"))
    out = tmp_path / "o"
    result = invoke("batch", *CONFIGS, bad, "--cycles", "udds", "--out", out)
    assert result.exit_code == 2
    line = result.stderr.strip()
    assert "bad.yaml: transmission.gear_ratio: must be > 0" in line and "nothing was simulated" in line
    assert "\n" not in line and not out.exists()
