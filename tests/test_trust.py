"""Results a user can trust: a config that validates never ends in a traceback, and the paper's
comparison appears for the paper's vehicle (by its numbers, not its name) and only then."""

from __future__ import annotations

from tests.conftest import FOCUS_YAML, invoke

PAPER_SECTION = "## Against the paper's Table 2 (UDDS)"


def _config(tmp_path, replacements: dict[str, str], name: str = "edited.yaml"):
    text = FOCUS_YAML.read_text()
    for old, new in replacements.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_fraction_typed_for_a_percent_runs_to_an_invalid_result_without_a_traceback(tmp_path):
    config = _config(tmp_path, {"efficiency_pct: 97 ": "efficiency_pct: 0.97 "})  # both efficiencies
    result = invoke("run", config, "--cycle", "udds", "--out", tmp_path / "out")
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "not a valid cycle result" in result.stderr


def test_a_driver_with_every_gain_zero_runs_to_an_invalid_result_without_a_traceback(tmp_path):
    config = _config(tmp_path, {"kp_per_mps: 0.5 ": "kp_per_mps: 0 ", "ki_per_m: 0.2 ": "ki_per_m: 0 ",
                                "kd_s_per_m: 0.02 ": "kd_s_per_m: 0 "})  # fmt: skip
    result = invoke("run", config, "--cycle", "udds", "--out", tmp_path / "out")
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    report = (tmp_path / "out" / "report.md").read_text()
    assert PAPER_SECTION in report and "n/a" in report  # the paper's vehicle, whose forward run never moved


def test_the_paper_comparison_is_chosen_by_the_vehicle_s_numbers_not_its_name(tmp_path):
    assert invoke("run", FOCUS_YAML, "--cycle", "udds", "--out", tmp_path / "paper").exit_code == 0
    assert PAPER_SECTION in (tmp_path / "paper" / "report.md").read_text()
    heavier = _config(tmp_path, {"mass_kg: 1700 ": "mass_kg: 1900 "})  # name unchanged, Table 1 not
    assert invoke("run", heavier, "--cycle", "udds", "--out", tmp_path / "heavy").exit_code == 0
    assert PAPER_SECTION not in (tmp_path / "heavy" / "report.md").read_text()
    renamed = _config(tmp_path, {"name: Ford Focus Electric 2013": "name: My test car"}, "renamed.yaml")
    assert invoke("run", renamed, "--cycle", "udds", "--out", tmp_path / "renamed").exit_code == 0
    assert PAPER_SECTION in (tmp_path / "renamed" / "report.md").read_text()


def test_sweep_statistics_use_valid_results_only(tmp_path):
    """The issue's sweep: a variant whose battery reached its floor or that left the EPA band is
    not a valid result; the spread, best and worst and figures use the valid ones and say how
    many were left out and why."""
    import numpy as np

    import evcli

    out = tmp_path / "sweep"
    varies = ["battery.soc_min_pct=5:40:8", "battery.initial_soc_pct=30:90:7", "motor.max_power_kw=40:150:5"]
    args = ["sweep", "focus", "--cycle", "hwfet", *[x for v in varies for x in ("--vary", v)]]
    result = invoke(*args, "--samples", "200", "--seed", "3", "--out", out, "--plots")
    assert result.exit_code == 0, result.output
    table = evcli.read_sweep(out)
    markdown = (out / "sweep.md").read_text()
    for method, limit in (("backward", "shortfall_time_s"), ("forward", "epa_longest_excursion_s")):
        simulated = table["valid"] == 1
        floor = table[f"{method}.range_at_soc_floor"] == 1
        off_cycle = table[f"{method}.{limit}"] >= 2.0
        expected = simulated & ~floor & ~off_cycle
        assert floor.sum() > 0  # the sweep really has variants that empty their battery
        assert (table[f"{method}.valid"] == 1).sum() == expected.sum()
        assert f"{expected.sum()} of {simulated.sum()} simulated variants are valid {method} results" in markdown
        assert f"{floor.sum()} reached the SOC floor" in markdown
        best_worst = markdown.split(f"### {method}: best and worst consumption")[1].split("###")[0]
        for line in best_worst.splitlines():
            if line.startswith(("| best", "| worst")):
                variant = int(line.split("|")[2])
                assert table.loc[variant, f"{method}.valid"] == 1, line
        valid_consumption = table.loc[expected, f"{method}.consumption_kwh_per_100km"]
        assert f"| consumption_kwh_per_100km | {valid_consumption.min():.4g}" in markdown
    assert np.isfinite(table["forward.valid"][table["valid"] == 1]).all()


def test_batch_rows_carry_each_method_s_own_validity(tmp_path):
    """The Focus on US06: the forward drive stays in the EPA band (valid), the backward demand is
    missed for 2 s (not valid): each row says its own."""
    out = tmp_path / "batch"
    result = invoke("batch", FOCUS_YAML, "--cycles", "us06", "--out", out)
    assert result.exit_code == 1
    rows = {line.split(",")[4]: line.split(",")[5] for line in (out / "summary.csv").read_text().splitlines()[1:]}
    assert rows == {"backward": "False", "forward": "True"}
