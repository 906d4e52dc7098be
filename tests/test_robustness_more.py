"""Robustness, round two (issue 14): each case a test, with its exit code and its one line."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from tests.conftest import FOCUS_YAML, focus_sweep, invoke


@pytest.mark.parametrize(
    ("old", "new"),
    [("  mass_kg: 1700 ", "  mass_kg: yes "), ("efficiency_pct: 97 ", "efficiency_pct: true ")],
)
def test_booleans_are_not_numbers(tmp_path, old, new):
    config = tmp_path / "bool.yaml"
    config.write_text(FOCUS_YAML.read_text().replace(old, new, 1))
    result = invoke("validate", config)
    assert result.exit_code == 2
    assert "expected a number, not a true/false value (got True)" in result.stderr


def test_a_string_is_not_a_boolean(tmp_path):
    config = tmp_path / "on.yaml"
    config.write_text(FOCUS_YAML.read_text().replace("feedforward: true ", "feedforward: 'on' "))
    result = invoke("validate", config)
    assert result.exit_code == 2 and "driver.feedforward" in result.stderr


def test_mathtext_in_a_vehicle_name_is_drawn_literally(tmp_path):
    config = tmp_path / "m.yaml"
    config.write_text(FOCUS_YAML.read_text().replace("name: Ford Focus Electric 2013", "name: 'EV $\\foo$'"))
    result = invoke("run", config, "--cycle", "ece15", "--out", tmp_path / "out", "--plots")
    assert result.exit_code == 0, result.output
    assert len(list((tmp_path / "out").glob("*.png"))) == 8


def test_a_config_file_name_that_is_not_utf8_is_shown_escaped(tmp_path):
    import os

    name = os.fsdecode(b"\xff.yaml")
    config = tmp_path / name
    config.write_text(FOCUS_YAML.read_text())
    result = invoke("run", config, "--cycle", "ece15", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "\\xff.yaml" in (tmp_path / "out" / "report.md").read_text()
    assert "\\xff.yaml" in json.loads((tmp_path / "out" / "summary.json").read_text())["vehicle"]["config"]


def test_a_sweep_whose_every_variant_is_invalid_says_so(tmp_path):
    """Its folder is written (the reasons are in sweep.md), and it exits 1: a sweep with no
    result is not a success (it exited 0 before)."""
    out = tmp_path / "sweep"
    result = invoke(*focus_sweep("battery.soc_min_pct=90,91"), "--out", out)
    assert result.exit_code == 1, result.output
    assert "0 of 2 variants simulated" in result.output and "none of the 2 variants could be simulated" in result.stderr
    assert "No backward variant was simulated" in (out / "sweep.md").read_text()


def test_diff_catches_a_figure_that_became_nan_and_writes_only_json(tmp_path):
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", tmp_path / "a").exit_code == 0
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    (tmp_path / "b").mkdir()
    summary["methods"]["forward"]["distance_km"] = math.nan
    summary["methods"]["backward"]["motor_loss_kwh"] = 1e308
    (tmp_path / "b" / "summary.json").write_text(json.dumps(summary))
    result = invoke("diff", tmp_path / "a", tmp_path / "b", "--format", "json")
    assert result.exit_code == 1
    report = json.loads(result.output)  # strict JSON: no NaN, no Infinity
    beyond = {(c["method"], c["metric"]) for c in report["changes"] if c["beyond_tolerance"]}
    assert beyond == {("forward", "distance_km"), ("backward", "motor_loss_kwh")}
    assert "NaN" not in result.output and "Infinity" not in result.output


@pytest.mark.parametrize("special", ["/dev/zero", "/dev/urandom", "fifo"])
def test_special_files_are_refused_before_any_read(tmp_path, special):
    """A device or a pipe is refused at once (the size limit cannot hold for them, and a FIFO would
    block for ever): one line, exit 2, for a config and for a cycle alike."""
    import os

    if special == "fifo":
        special = str(tmp_path / "f.yaml")
        os.mkfifo(special)
    config = invoke("validate", special)
    assert config.exit_code == 2 and "is not a regular file" in config.stderr
    cycle = invoke("run", FOCUS_YAML, "--cycle", special, "--out", tmp_path / "out")
    assert cycle.exit_code == 2 and "is not a regular file" in cycle.stderr
    assert not (tmp_path / "out").exists()


def test_a_path_too_long_for_the_os_is_one_line(tmp_path):
    result = invoke("validate", "a" * 300 + ".yaml")
    assert result.exit_code == 2 and result.stderr.count("\n") == 1
    assert "cannot read (File name too long)" in result.stderr


@pytest.mark.parametrize(
    ("where", "expected"),
    [
        (["--samples", "5", "--seed", "-1"], "seed: expected a whole number >= 0 (got -1)"),
        (["--samples", "0"], "samples: expected a whole number >= 1 (got 0)"),
    ],
)
def test_sweep_samples_and_seed_are_checked(tmp_path, where, expected):
    result = invoke(*focus_sweep("body.mass_kg=1500:1700:3"), *where, "--out", tmp_path / "o")
    assert result.exit_code == 2 and expected in result.stderr and not (tmp_path / "o").exists()


@pytest.mark.parametrize(("line", "expected"), [("seed: abc", "(got 'abc')"), ("seed: 1.5", "(got 1.5)"),
                                                 ("samples: true", "(got True)")])  # fmt: skip
def test_a_sweep_file_s_samples_and_seed_are_checked(tmp_path, line, expected):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"config: {FOCUS_YAML}\ncycle: ece15\nvary:\n  body.mass_kg: 1500:1700:3\n{line}\n")
    result = invoke("sweep", sweep, "--out", tmp_path / "o")
    assert result.exit_code == 2 and f"{sweep}:" in result.stderr and expected in result.stderr


def test_batch_and_sweep_report_what_the_cycle_loader_repaired(tmp_path):
    cycle = tmp_path / "dup.csv"
    cycle.write_text("time_s,speed_kmh\n0,0\n1,10\n1,10\n2,20\n3,0\n")
    note = "1 duplicate row(s) dropped"
    assert note in invoke("batch", FOCUS_YAML, "--cycles", cycle, "--out", tmp_path / "b").stderr
    assert note in invoke("sweep", FOCUS_YAML, "--cycle", cycle, "--vary", "body.mass_kg=1500,1700",
                          "--out", tmp_path / "s").stderr  # fmt: skip


@pytest.mark.parametrize(
    "tamper",
    ["metric is text", "methods deleted", "cycle hash deleted", "nested deep"],
)
def test_diff_refuses_tampered_summaries_in_one_line(tmp_path, tamper):
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", tmp_path / "a").exit_code == 0
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    (tmp_path / "b").mkdir()
    if tamper == "metric is text":
        summary["methods"]["forward"]["distance_km"] = "abc"
    elif tamper == "methods deleted":
        del summary["methods"]
    elif tamper == "cycle hash deleted":
        del summary["cycle"]["sha256"]
    text = "[" * 100_000 + "]" * 100_000 if tamper == "nested deep" else json.dumps(summary)
    (tmp_path / "b" / "summary.json").write_text(text)
    result = invoke("diff", tmp_path / "a", tmp_path / "b")
    assert result.exit_code == 2 and result.stderr.startswith("evsim: error: ") and result.stderr.count("\n") == 1


def test_work_beyond_the_limits_is_refused_before_any_simulation(tmp_path):
    """Values inside the documented bounds that would ask for impossible work or memory: a one-line
    error with the figure and the limit, exit 2, nothing written (row 6)."""
    tiny = tmp_path / "tiny.yaml"
    tiny.write_text(FOCUS_YAML.read_text().replace("time_step_s: 0.1 ", "time_step_s: 1.0e-9 "))
    long_cycle = tmp_path / "long.csv"
    long_cycle.write_text("time_s,speed_kmh\n0,0\n1e300,100\n")
    cases = [
        (["run", tiny, "--cycle", "udds"], "evsim runs at most 20,000,000 a cycle"),
        (["run", FOCUS_YAML, "--cycle", long_cycle], "evsim runs at most 20,000,000 a cycle"),
        ([*focus_sweep("body.mass_kg=1500:1900:1000000000")], "a sweep has at most 10,000,000 variants"),
        (
            [*focus_sweep("body.mass_kg=1500:1900:10000", "road_load.drag_coefficient=0.2:0.3:10000")],
            "the sweep has 100,000,000 variants",
        ),
    ]
    for args, expected in cases:
        result = invoke(*args, "--out", tmp_path / "out")
        assert result.exit_code == 2 and expected in result.stderr and result.stderr.count("\n") == 1, args
        assert not (tmp_path / "out").exists()


def test_a_cycle_of_a_nanosecond_runs_without_asking_for_a_billion_samples(tmp_path):
    """The EPA band's +/-1 s window on a 1e-9 s step is the whole schedule, not a pad of 1e9."""
    cycle = tmp_path / "short.csv"
    cycle.write_text("time_s,speed_kmh\n0,0\n1e-9,100\n")
    result = invoke("run", FOCUS_YAML, "--cycle", cycle, "--out", tmp_path / "out")
    assert result.exit_code in (0, 1) and (tmp_path / "out" / "summary.json").is_file()


def test_replacing_a_result_folder_never_deletes_files_evsim_did_not_write(tmp_path):
    """Row 12: a note left in a run folder, an input CSV kept in --out, or a folder that only
    looks like a result: evsim refuses to replace them (exit 2) and they stay."""
    out = tmp_path / "out"
    args = ["run", FOCUS_YAML, "--cycle", "ece15", "--out", out]
    assert invoke(*args).exit_code == 0
    assert invoke(*args).exit_code == 0  # its own files only: replaced
    (out / "notes.txt").write_text("mine")
    refused = invoke(*args)
    assert refused.exit_code == 2 and "holds files evsim did not write (notes.txt)" in refused.stderr
    assert (out / "notes.txt").read_text() == "mine"
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "summary.json").write_text('{"schema": "evsim.run/1"}')
    (fake / "data.csv").write_text("precious")
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", fake).exit_code == 2
    assert (fake / "data.csv").read_text() == "precious"
    assert invoke(*args, "--force").exit_code == 0 and not (out / "notes.txt").exists()  # asked for


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("x: " + "[" * 5000 + "]" * 5000 + "\n", "YAML nested too deep"),
        ("name: x\n? [a, b]\n: 1\n", "a key that is not a plain value"),
        ("name: " + "9" * 5000 + "\n", "a value evsim cannot read"),
    ],
    ids=["deep nesting", "unhashable key", "5000-digit integer"],
)
def test_yaml_beyond_a_config_is_one_line(tmp_path, text, expected):
    """Row 2: YAML that the loader itself cannot take is evsim's one-line error, exit 2."""
    config = tmp_path / "c.yaml"
    config.write_text(text)
    result = invoke("validate", config)
    assert result.exit_code == 2 and expected in result.stderr and result.stderr.count("\n") == 1


def test_an_unwritable_out_is_found_before_the_simulation(tmp_path, monkeypatch):
    """Row 1: `--out` where nothing can be written fails at once, before any simulation."""
    import evcli.cli

    def must_not_run(*args, **kwargs):
        raise AssertionError("simulated although the output could not be written")

    monkeypatch.setattr(evcli.cli, "run_vehicle", must_not_run)
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", "/proc/evsim-cannot/out")
    assert result.exit_code == 2 and "cannot write output" in result.stderr
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", blocker / "out")
    assert result.exit_code == 2 and "is not a folder" in result.stderr


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("radius_m: 0.321", "radius_m: 1.0e-300", "wheels.radius_m: must be >= 0.01 (got 1e-300)"),
        ("capacity_kwh: 23", "capacity_kwh: 5.0e-324", "battery.capacity_kwh: must be >= 0.001 (got 5e-324)"),
        ("internal_resistance_ohm: 0.", "internal_resistance_ohm: 1.0e-300 #", "battery.internal_resistance_ohm"),
    ],
)
def test_values_beyond_floating_point_are_refused_as_input(tmp_path, old, new, expected):
    """Row 7: a wheel of 1e-300 m (an infinite equivalent mass), a battery of 5e-324 kWh (an
    infinite SOC drop): values inside "positive" that the model cannot compute are bad input."""
    text = FOCUS_YAML.read_text()
    assert old in text
    config = tmp_path / "absurd.yaml"
    config.write_text(text.replace(old, new, 1))
    result = invoke("validate", config)
    assert result.exit_code == 2 and expected in result.stderr and result.stderr.count("\n") == 1


def test_a_result_with_infinite_figures_is_never_valid(focus):
    """Row 7, behind the spec's floors: a battery record of 5e-324 Ah put straight into the engine
    gives an infinite SOC drop; the result is invalid for that reason, in both methods."""
    from evcli.engine.assembly import assemble
    from evcli.engine.simulation import cycle_grid, simulate
    from evcli.engine.validity import invalid_because, is_valid
    from evcli.inputs.cycles import resolve_cycle

    vehicle, driver, dt = assemble([focus, focus])
    vehicle.battery.capacity_ah[0] = 5e-324
    for method in ("backward", "forward"):
        summary = simulate(method, vehicle, driver, cycle_grid(method, resolve_cycle("ece15"), dt), False).summary
        assert math.isinf(summary["soc_drop_pct"][0]) and math.isfinite(summary["soc_drop_pct"][1])
        assert list(invalid_because(method, summary)["not_computable"]) == [True, False]
        assert not is_valid(method, summary)[0]


def test_an_alias_chain_in_a_sweep_file_is_one_line_not_a_hang(tmp_path):
    """Row 10: 48 aliases (under the limit of 100), each doubling the one before: 2**48 values
    once expanded. Refused as it is read, in a subprocess so that a regression cannot hang the suite."""
    chain = ["  a0: &a0 [1, 1]"] + [f"  a{i}: &a{i} [*a{i - 1}, *a{i - 1}]" for i in range(1, 49)]
    sweep = tmp_path / "chain.yaml"
    sweep.write_text(f"config: {FOCUS_YAML}\ncycle: ece15\nvary:\n  body.mass_kg: 1500:1700:3\n"
                     "seed:\n" + "\n".join(chain) + "\nsamples: *a48\n")  # fmt: skip
    done = subprocess.run([sys.executable, "-m", "evcli", "sweep", str(sweep), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 2 and "aliases expand to more than 100,000 values" in done.stderr
    assert done.stderr.count("\n") == 1 and not (tmp_path / "o").exists()


def test_control_characters_in_a_file_name_are_escaped_in_the_report(tmp_path):
    """A cycle CSV whose name holds ESC and a newline: the report shows them as escapes, so that
    neither a terminal nor the markdown acts on them."""
    cycle = tmp_path / "trip\x1b[31m\nX.csv"
    cycle.write_text("time_s,speed_kmh\n0,0\n10,30\n20,0\n")
    out = tmp_path / "out"
    assert invoke("run", FOCUS_YAML, "--cycle", cycle, "--out", out).exit_code == 0
    report = (out / "report.md").read_text()
    assert "\x1b" not in report and "trip\\x1b[31m\\nX" in report
    assert report.splitlines()[0].startswith("# evsim energy report: Ford Focus Electric 2013 on trip\\x1b")
