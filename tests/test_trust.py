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
