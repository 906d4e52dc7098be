"""The command line: outputs, reruns, and every kind of bad input (one line, exit 2, nothing left)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from evcli.engine.trace import TRACE_COLUMNS
from tests.conftest import FOCUS_YAML, invoke


def test_run_writes_traces_report_and_summary(tmp_path):
    out = tmp_path / "focus-udds"
    result = invoke("run", FOCUS_YAML, "--cycle", "udds", "--out", out)
    assert result.exit_code == 0, result.output
    written = ["backward.csv", "forward.csv", "report.md", "summary.json"]
    assert sorted(p.name for p in out.iterdir()) == [".evsim-files", *written]
    assert (out / ".evsim-files").read_text().split() == written  # the manifest of what evsim wrote
    for method in ("backward", "forward"):
        header = (out / f"{method}.csv").read_text().splitlines()[0]
        assert header.split(",") == TRACE_COLUMNS
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cycle"]["name"] == "udds" and len(summary["vehicle"]["config_sha256"]) == 64
    assert summary["methods"]["forward"]["distance_km"] == pytest.approx(11.99, abs=0.01)
    report = (out / "report.md").read_text()
    for heading in ("side by side", "tracking quality", "Energy ledger", "Table 2"):
        assert heading in report


def test_same_command_twice_gives_identical_files(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert invoke("run", FOCUS_YAML, "--cycle", "nedc", "--out", a).exit_code == 0
    assert invoke("run", FOCUS_YAML, "--cycle", "nedc", "--out", b).exit_code == 0
    for name in ("forward.csv", "backward.csv", "report.md", "summary.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_rerun_replaces_an_evsim_folder_and_says_so(tmp_path):
    out = tmp_path / "run"
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", out).exit_code == 0
    again = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", out)
    assert again.exit_code == 0 and "replaced the earlier results" in again.stderr
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging folders left


def test_a_folder_that_is_not_an_evsim_run_is_refused(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", out)
    assert result.exit_code == 2 and "--force" in result.stderr
    assert (out / "thesis.tex").read_text() == "precious"
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", out, "--force").exit_code == 0
    assert not (out / "thesis.tex").exists()


def test_a_vehicle_that_cannot_follow_exits_1_unless_allowed(tmp_path):
    weak = tmp_path / "weak.yaml"
    weak.write_text(FOCUS_YAML.read_text().replace("max_power_kw: 107", "max_power_kw: 20"))
    result = invoke("run", weak, "--cycle", "us06", "--out", tmp_path / "o")
    assert result.exit_code == 1
    assert "not a valid cycle result" in result.stderr
    assert "Not a valid cycle result" in (tmp_path / "o" / "report.md").read_text()
    assert invoke("run", weak, "--cycle", "us06", "--out", tmp_path / "o", "--allow-invalid").exit_code == 0


def test_bundled_configs_and_cycles_are_found_from_any_folder(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    done = subprocess.run(
        [sys.executable, "-m", "evcli.cli", "run", "focus", "--cycle", "wltp", "--method", "backward", "--out", "o"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["cycle"]["name"] == "wltc_class3b"


def test_the_console_script_draws_the_same_figures_and_fails_cleanly(tmp_path):
    """`python -m evcli` (what the evsim script runs) writes the figures an in-process run writes,
    byte for byte; on bad input the error is the usual one line, exit 2."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    args = ["run", str(FOCUS_YAML), "--cycle", "ece15"]
    done = subprocess.run(
        [sys.executable, "-m", "evcli", *args, "--out", str(tmp_path / "script")], env=env, capture_output=True
    )
    assert done.returncode == 0, done.stderr
    assert invoke(*args, "--plots", "--out", tmp_path / "inside").exit_code == 0
    pngs = sorted(p.name for p in (tmp_path / "inside").glob("*.png"))
    assert len(pngs) == 8
    for name in pngs:
        assert (tmp_path / "script" / name).read_bytes() == (tmp_path / "inside" / name).read_bytes(), name
    bad = subprocess.run(
        [sys.executable, "-m", "evcli", "run", str(tmp_path / "missing.yaml"), "--cycle", "udds"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and bad.stderr.startswith("evsim: error:") and len(bad.stderr.splitlines()) == 1


def test_help_explains_every_command_without_python_types():
    assert "backward" in invoke("--help").output
    from evcli.cli import app

    for command in app.registered_commands:
        name = command.name or command.callback.__name__
        result = invoke(name, "--help")
        first_line = command.callback.__doc__.strip().splitlines()[0]
        assert result.exit_code == 0 and first_line.split()[0] in result.output, name
        assert "<bool>" not in result.output and "<int>" not in result.output, name


def test_validate_prints_the_resolved_spec():
    result = invoke("validate", FOCUS_YAML)
    assert result.exit_code == 0
    assert "body.mass_kg: 1700.0" in result.output and "battery.soc_min_pct: 20.0" in result.output


def test_cycles_lists_the_bundled_cycles_with_their_statistics():
    result = invoke("cycles")
    line = next(row for row in result.output.splitlines() if row.startswith("udds"))
    # cycles/README.md: UDDS 1369 s, 11.990 km, 91.25 km/h max, 31.53 km/h mean
    assert line.split()[1:5] == ["1369", "11.990", "91.2", "31.5"]
    assert "wltp" in result.output


def _focus_with(tmp_path, old: str, new: str) -> Path:
    path = tmp_path / "cfg.yaml"
    text = FOCUS_YAML.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    return path


def _csv(tmp_path, text: str) -> Path:
    path = tmp_path / "trace.csv"
    path.write_text(text)
    return path


BAD_INPUTS = {
    "missing config": (lambda t: ["run", t / "nope.yaml", "--cycle", "udds"], ["nope.yaml", "not found"]),
    "yaml syntax": (
        lambda t: ["run", _focus_with(t, "mass_kg: 1700", "mass_kg: [1700"), "--cycle", "udds"],
        ["cfg.yaml", "line", "YAML syntax error"],
    ),
    "unknown key": (
        lambda t: ["run", _focus_with(t, "mass_kg:", "mas_kg:"), "--cycle", "udds"],
        ["cfg.yaml", "body.mas_kg", "did you mean 'mass_kg'"],
    ),
    "negative mass": (
        lambda t: ["run", _focus_with(t, "mass_kg: 1700", "mass_kg: -1700"), "--cycle", "udds"],
        ["cfg.yaml", "body.mass_kg", "must be >= 1.0", "-1700"],
    ),
    "missing column": (
        lambda t: ["run", FOCUS_YAML, "--cycle", _csv(t, "time_s\n0\n1\n")],
        ["trace.csv", "row 1", "speed column"],
    ),
    "nan": (
        lambda t: ["run", FOCUS_YAML, "--cycle", _csv(t, "time_s,speed_kmh\n0,0\n1,nan\n")],
        ["trace.csv", "row 3", "speed_kmh", "finite number"],
    ),
    "time not increasing": (
        lambda t: ["run", FOCUS_YAML, "--cycle", _csv(t, "time_s,speed_kmh\n0,0\n2,5\n1,6\n")],
        ["trace.csv", "row 4", "time_s must increase"],
    ),
    "conflicting duplicate time": (
        lambda t: ["run", FOCUS_YAML, "--cycle", _csv(t, "time_s,speed_kmh\n0,0\n2,5\n2,6\n")],
        ["trace.csv", "row 4", "repeats row 3 with a different value"],
    ),
    "negative speed": (
        lambda t: ["run", FOCUS_YAML, "--cycle", _csv(t, "time_s,speed_mps\n0,0\n1,-3\n")],
        ["trace.csv", "row 3", "speed_mps must be >= 0", "-3"],
    ),
    "unknown cycle": (
        lambda t: ["run", FOCUS_YAML, "--cycle", "udsd"],
        ["unknown cycle 'udsd'", "did you mean 'udds'"],
    ),
}


@pytest.mark.parametrize("case", BAD_INPUTS)
def test_bad_input_is_one_clear_line_exit_2_and_no_output(tmp_path, case):
    make_args, expected = BAD_INPUTS[case]
    out = tmp_path / "out"
    result = invoke(*make_args(tmp_path), "--out", out)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("evsim: error: ")
    for fragment in expected:
        assert fragment in lines[0], (fragment, lines[0])
    assert "Traceback" not in result.output
    assert not out.exists()
