"""Hostile inputs, extreme vehicles, interrupted and failing writes: evsim's own error or a valid
result, never another exception, never a NaN, never a partial file."""

from __future__ import annotations

import errno
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from evcli.errors import EvsimError
from evcli.inputs.cycles import bundled_cycle_names, load_cycle_csv, resolve_cycle
from evcli.inputs.spec import VehicleSpec, load_spec, spec_from_mapping
from evcli.outputs.run_report import report_markdown, summary_document
from evcli.studies.run import run_vehicles
from tests.conftest import FOCUS_YAML, REPO, constant_cycle, invoke, paper_driver, run_one, variant

FUZZ_EXAMPLES = 200  # per fuzz test; four fuzz tests: 800 examples in every CI run
FUZZ = settings(max_examples=FUZZ_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


# ---------------------------------------------------------------- fuzzing the loaders


def _spec_or_own_error(load, source: str) -> None:
    """``load()`` gives a valid spec, or evsim's own one-line error naming ``source``."""
    try:
        assert isinstance(load(), VehicleSpec)
    except EvsimError as exc:
        message = str(exc)
        assert message.startswith(f"{source}: ") and "\n" not in message and len(message) < 2000


def _cycle_or_own_error(path) -> None:
    """The cycle loader gives a sound cycle, or evsim's own one-line error naming the file."""
    try:
        cycle = load_cycle_csv(path)
        assert np.all(np.isfinite(cycle.speed_mps)) and np.all(cycle.speed_mps >= 0)
        assert np.all(np.diff(cycle.time_s) > 0) and np.all(np.isfinite(cycle.grade_frac))
    except EvsimError as exc:
        assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc)


@FUZZ
@given(st.binary(max_size=2000))
def test_config_loader_on_any_bytes(tmp_path, data):
    path = tmp_path / "fuzz.yaml"
    path.write_bytes(data)
    _spec_or_own_error(lambda: load_spec(path), str(path))


YAML_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True) | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3),
    max_leaves=8,
)


@FUZZ
@given(st.data())
def test_config_validation_on_mutated_specs(focus, data):
    spec = focus.model_dump(mode="json")
    section = data.draw(st.sampled_from(sorted(k for k, v in spec.items() if isinstance(v, dict))))
    key = data.draw(st.sampled_from([*spec[section], "typo_key"]))
    spec[section][key] = data.draw(YAML_VALUES)
    _spec_or_own_error(lambda: spec_from_mapping(spec, "fuzz.yaml"), "fuzz.yaml")


@FUZZ
@given(st.binary(max_size=2000))
def test_cycle_loader_on_any_bytes(tmp_path, data):
    path = tmp_path / "fuzz.csv"
    path.write_bytes(data)
    _cycle_or_own_error(path)


CSV_CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-100, 10_000).map(str),
    st.sampled_from(["", " ", "abc", "1e309", "-0", "nan", "inf", '"5"', "1,5"]),
)


@FUZZ
@given(
    st.sampled_from(["time_s,speed_kmh", "time_s,speed_mph,grade_pct", "time (s),speed [km/h]", "time_s", "t,v"]),
    st.lists(st.lists(CSV_CELLS, min_size=1, max_size=3), max_size=30),
    st.sampled_from(["\n", "\r\n"]),
    st.booleans(),
)
def test_cycle_loader_on_csv_like_text(tmp_path, header, rows, newline, bom):
    text = newline.join([header, *(",".join(r) for r in rows)]) + newline
    path = tmp_path / "fuzz.csv"
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode())
    _cycle_or_own_error(path)


# ---------------------------------------------------------------- cycle CSVs


def _write(tmp_path, text: str | bytes, name="trace.csv"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def test_logged_trace_with_bom_crlf_comments_units_duplicates_and_gaps(tmp_path):
    text = (
        "\ufeff# logged 2026-12-01\r\ntime (s),Speed [km/h],grade [%]\r\n"
        "0,0,0\r\n1,10,1\r\n1,10,1\r\n2,20,1\r\n40,0,0\r\n"
    )
    cycle = load_cycle_csv(_write(tmp_path, text))
    assert cycle.time_s.tolist() == [0, 1, 2, 40]
    assert cycle.speed_mps[2] == pytest.approx(20 / 3.6)
    notes = " ".join(cycle.notes)
    assert "1 duplicate row(s) dropped" in notes and "uneven time steps" in notes and "a gap of 38 s" in notes


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "empty file"),
        ("time_s,speed_kmh\n", "no data rows"),
        ("time_s,speed_kmh\n0,0\n", "only one data row"),
        ("time_s,speed_kmh\n0,0\n1,10000\n", "speed_kmh must be within [0, 500]"),
        ("time_s,speed_kmh,grade_pct\n0,0,0\n1,10,300\n", "grade_pct must be within [-100, 100]"),
        ("time_s,speed [furlong/fortnight]\n0,0\n1,1\n", "unknown unit for speed"),
        (b"time_s,speed_kmh\n0,0\n1,\xff\n", "not UTF-8"),
        (b"time_s,speed_kmh\n0,0\x00\n", "NUL"),
    ],
)
def test_bad_cycle_files_say_what_is_wrong(tmp_path, text, expected):
    with pytest.raises(EvsimError, match=None) as caught:
        load_cycle_csv(_write(tmp_path, text))
    assert expected in str(caught.value)


def test_a_10_hz_log_runs_on_its_own_samples_and_its_trace_is_written_in_blocks(tmp_path, monkeypatch):
    """An hour at 10 Hz (36,001 samples, UDDS over and over): the backward engine works on the
    samples as given, and the trace, formatted block by block to bound its memory
    (CSV_ROWS_PER_BLOCK rows a block; 3,000 here, so that the hour crosses twelve seams), has
    every sample once, in order. A day (864,001 samples) is the same code at 24 times the work."""
    from evcli.outputs import run_report

    monkeypatch.setattr(run_report, "CSV_ROWS_PER_BLOCK", 3_000)
    udds = resolve_cycle("udds")
    time_s = np.arange(0, 36_001) / 10.0
    speed_kmh = np.interp(time_s % udds.duration_s, udds.time_s, udds.speed_mps * 3.6)
    path = tmp_path / "hour.csv"
    np.savetxt(path, np.column_stack([time_s, speed_kmh]), fmt="%.1f,%.3f", header="time_s,speed_kmh", comments="")
    out = tmp_path / "out"
    result = invoke("run", FOCUS_YAML, "--cycle", path, "--method", "backward", "--out", out)
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())["methods"]["backward"]
    driven_km = np.trapezoid(np.round(speed_kmh, 3) / 3.6, time_s) / 1000  # the log's distance as written
    assert summary["distance_km"] == pytest.approx(driven_km, rel=1e-6)
    written = np.loadtxt(out / "backward.csv", delimiter=",", skiprows=1, usecols=0)
    np.testing.assert_allclose(written, time_s, rtol=0, atol=5e-5)  # every sample once, in order (%.7g)


# ---------------------------------------------------------------- YAML


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("name: !!python/object/apply:os.system ['true']\n", "could not determine a constructor"),
        ("name: a\nname: b\n", "duplicate key 'name'"),
        ("- 1\n- 2\n", "expected a mapping"),
        ("42\n", "expected a mapping"),
        ("a: &a [1, 2]\n" + "".join(f"k{i}: *a\n" for i in range(150)), "more than 100 aliases"),
    ],
)
def test_hostile_yaml_is_refused(tmp_path, text, expected):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    started = time.perf_counter()
    with pytest.raises(EvsimError) as caught:
        load_spec(path)
    assert expected in str(caught.value) and time.perf_counter() - started < 2.0


def test_safe_loading_constructs_no_object(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("name: !!python/name:os.system\n")
    with pytest.raises(EvsimError):
        load_spec(path)


# ---------------------------------------------------------------- physics edge cases


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_a_cycle_that_never_moves(focus, method):
    summary, trace = run_one(focus, constant_cycle(0.0, 120.0), method)
    assert summary["distance_km"] == 0.0 and math.isnan(summary["consumption_kwh_per_100km"])
    assert summary["aux_energy_kwh"] == pytest.approx(focus.auxiliaries.power_w * 120 / 3.6e6)
    assert all(np.all(np.isfinite(column)) for column in trace.values())


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_a_steep_downhill_regenerates_no_more_than_the_battery_accepts(focus, method):
    # 25 m/s down a 15 % slope: ~40 kW to brake, the battery takes 50 kW minus what it already has
    summary, trace = run_one(
        variant(focus, **{"battery.max_charge_power_kw": 20.0}), constant_cycle(25.0, 300.0, -0.15), method
    )
    assert trace["battery_power_w"].min() >= -20_000.0 * (1 + 1e-9)
    assert summary["friction_brake_kwh"] > 0.5 and abs(summary["ledger_residual_pct"]) < 1e-6


# ---------------------------------------------------------------- outputs


def _interrupted_run(signal_line: str, *args: str, **popen) -> subprocess.Popen:
    """`evsim run` in a process that signals itself (``signal_line``, Python) as soon as the
    simulation has returned and before anything is written: the signal comes at that moment
    whatever the machine's speed."""
    script = (
        "import os, signal, evcli.cli as cli\n"
        "simulate = cli.run_vehicle\n"
        "def run_vehicle(*a, **k):\n"
        "    outcome = simulate(*a, **k)\n"
        f"    {signal_line}\n"
        "    return outcome\n"
        "cli.run_vehicle = run_vehicle\n"
        "import sys; sys.argv = ['evsim', *sys.argv[1:]]\n"
        "from evcli import main; main()\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    command = [sys.executable, "-c", script, "run", str(FOCUS_YAML), "--cycle", "ece15", *args]
    return subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


def test_sigterm_leaves_no_partial_output(tmp_path):
    process = _interrupted_run("os.kill(os.getpid(), signal.SIGTERM)", "--out", str(tmp_path / "out"), "--no-plots")
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr  # 128 + SIGINT: unwound like Ctrl-C
    assert stderr == "evsim: interrupted; no results were written\n"
    assert list(tmp_path.iterdir()) == []  # no output folder, no staging folder


def test_ctrl_c_during_a_run_with_figures_is_one_line_and_leaves_nothing(tmp_path):
    """Ctrl-C reaches the whole process group: evsim says so in one line (no traceback) and
    exits 130."""
    process = _interrupted_run(
        "os.killpg(os.getpgid(0), signal.SIGINT)", "--out", str(tmp_path / "out"), start_new_session=True
    )
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert stderr == "evsim: interrupted; no results were written\n"
    assert list(tmp_path.iterdir()) == []


def test_an_unwritable_output_folder_is_a_clear_error(tmp_path):
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", "/proc/evsim-cannot-write-here")
    assert result.exit_code == 2
    assert result.stderr.startswith("evsim: error: /proc/evsim-cannot-write-here: cannot write output")


def test_a_full_disk_is_a_clear_error_and_leaves_nothing(tmp_path, monkeypatch):
    import evcli.outputs.folders

    def full(_fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(evcli.outputs.folders.os, "fsync", full)
    out = tmp_path / "out"
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", out)
    assert result.exit_code == 2 and "No space left on device" in result.stderr
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- no NaN anywhere


def _finite_or_null(document) -> bool:
    if isinstance(document, dict):
        return all(_finite_or_null(v) for v in document.values())
    if isinstance(document, list):
        return all(_finite_or_null(v) for v in document)
    return not isinstance(document, float) or math.isfinite(document)


def test_no_nan_or_infinity_in_any_trace_report_or_summary():
    configs = sorted((REPO / "configs").glob("*.yaml"))
    specs = [load_spec(p) for p in configs]
    for name in bundled_cycle_names():
        for outcome in run_vehicles(specs, [str(p) for p in configs], resolve_cycle(name)):
            for method in outcome.results:
                trace = outcome.trace(method)
                assert all(np.all(np.isfinite(v)) for v in trace.values()), (name, method)
            document = json.loads(json.dumps(summary_document(outcome), allow_nan=False))
            assert _finite_or_null(document)
            report = report_markdown(outcome)
            assert not any(token in report.lower().split() for token in ("nan", "inf", "-inf")), name


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_a_battery_at_its_power_limit_never_goes_below_its_minimum_voltage(focus, method):
    # V_min = 340 V of 350 V: eq. (15) allows 340 * 10 / 0.1 = 34 kW, far below the motor's 107 kW
    weak_pack = variant(focus, **{"battery.min_voltage_v": 340.0})
    summary, trace = run_one(weak_pack, resolve_cycle("us06"), method)
    assert summary["battery_power_limited_s"] > 10.0
    if method == "backward":  # backward meets the limit exactly
        assert trace["battery_voltage_v"].min() >= 340.0 * (1 - 1e-9)
        assert trace["battery_power_w"].max() <= 34_000.0 * (1 + 1e-9)
        return
    # the forward loop reads the limit at the mid-step speed predicted from the last step's
    # acceleration: it misses the step's own mean speed by the change of acceleration over the
    # step times dt / 2. Where the pedal moves smoothly (the PID alone) that is O(dt^2); where it
    # jumps (the feed-forward at each of a 1 Hz cycle's samples) O(dt): the miss halves with dt
    voltage_miss_v, power_over_w = [], []
    for step_s in (0.1, 0.05):
        _, trace = run_one(variant(weak_pack, **{"simulation.time_step_s": step_s}), resolve_cycle("us06"), method)
        voltage_miss_v.append(340.0 - trace["battery_voltage_v"].min())
        power_over_w.append(trace["battery_power_w"].max() - 34_000.0)
    # what is claimed is the order: a first-order miss halves with the step (a second-order one
    # would quarter, and one from anything else would not shrink); the caps say it stays a
    # numerical miss of a step's prediction, not a lost limit (measured 0.04 V and 120 W)
    assert voltage_miss_v[1] < 0.55 * voltage_miss_v[0] and power_over_w[1] < 0.55 * power_over_w[0]
    assert 0.0 < voltage_miss_v[0] < 340.0 * 2e-4 and 0.0 < power_over_w[0] < 34_000.0 * 5e-3
    _, paper = run_one(paper_driver(weak_pack), resolve_cycle("us06"), method)
    assert paper["battery_voltage_v"].min() >= 340.0 * (1 - 1e-5)  # 0.001 V: the PID alone's smooth pedal
    assert paper["battery_power_w"].max() <= 34_000.0 * (1 + 1e-4)


def test_a_weak_vehicle_reports_its_misses(tmp_path):
    weak = tmp_path / "weak.yaml"
    weak.write_text(FOCUS_YAML.read_text().replace("max_power_kw: 107", "max_power_kw: 20"))
    result = invoke("run", weak, "--cycle", "us06", "--out", tmp_path / "o")
    assert result.exit_code == 1
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    forward = summary["methods"]["forward"]
    assert forward["epa_excursions"] >= 1 and forward["speed_max_error_kmh"] > 3.2  # 2 mph
    assert forward["distance_short_km"] > 0 and not summary["valid"]
    assert any("excursion(s) from the EPA speed band" in p for p in summary["problems"])
    assert any(p.startswith("backward: the powertrain could not deliver") for p in summary["problems"])


# ---------------------------------------------------------------- fuzzing the sweep file, diff and names


def _own_error(action, source: str) -> None:
    """``action()`` returns, or raises evsim's own one-line error naming ``source``."""
    try:
        action()
    except EvsimError as exc:
        message = str(exc)
        assert source in message and "\n" not in message and len(message) < 2000, message


SWEEP_VALUES = st.one_of(
    YAML_VALUES,
    st.sampled_from(["1500:1900:3", "1500,1600", "1:2:0", "a:b:c", "1e309,1", "-1:1:2", "1500:1900:3:4"]),
)


@FUZZ
@given(
    st.dictionaries(
        st.sampled_from(["body.mass_kg", "battery.capacity_kwh", "name", "driver.feedforward", "body.mas_kg", ""]),
        SWEEP_VALUES,
        max_size=3,
    ),
    st.sampled_from([{}, {"samples": 3}, {"samples": True}, {"seed": -1}, {"seed": "x"}, {"method": "both"}]),
    st.sampled_from(["ece15", "nope", 5, None]),
)
def test_sweep_file_loader_on_random_plans(tmp_path, vary, extra, cycle):
    """A sweep file of random varied paths and values: a plan, or one line naming the file."""
    import yaml

    from evcli.inputs.spec import read_yaml
    from evcli.studies.sweep import plan_from_file

    path = tmp_path / "fuzz-sweep.yaml"
    path.write_text(yaml.safe_dump({"config": str(FOCUS_YAML), "cycle": cycle, "vary": vary, **extra}))
    _own_error(lambda: plan_from_file(path, read_yaml(path), "backward"), str(path))


@pytest.fixture(scope="module")
def run_summary(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("diff-base") / "run"
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", out).exit_code == 0
    return json.loads((out / "summary.json").read_text())


def _mutated(document, data, depth=0):
    """``document`` with one value somewhere in it replaced by a random YAML-like value."""
    if not isinstance(document, dict | list) or not document or depth > 4 or data.draw(st.booleans()):
        return data.draw(YAML_VALUES)
    keys = list(document) if isinstance(document, dict) else list(range(len(document)))
    key = data.draw(st.sampled_from(keys))
    copy = dict(document) if isinstance(document, dict) else list(document)
    copy[key] = _mutated(document[key], data, depth + 1)
    return copy


@FUZZ
@given(st.data())
def test_diff_loader_on_mutated_summaries(tmp_path, run_summary, data):
    """A run's summary.json with one value replaced anywhere: read, or one line naming the file."""
    from evcli.outputs.diff import diff_results, load_results

    path = tmp_path / "summary.json"
    path.write_text(json.dumps(_mutated(run_summary, data)))
    _own_error(lambda: diff_results(load_results(str(path)), load_results(str(path)), 1e-9, 1e-12), str(path))


@FUZZ
@given(st.binary(max_size=2000))
def test_diff_loader_on_any_bytes(tmp_path, data):
    from evcli.outputs.diff import load_results

    path = tmp_path / "summary.json"
    path.write_bytes(data)
    _own_error(lambda: load_results(str(path)), str(path))


@FUZZ
@given(st.text(max_size=40) | st.sampled_from(["EV $\\foo$", "a\u202eb", "x\x1by", "# h\n# i", "\x00", "é" * 201]))
def test_any_name_is_taken_as_printable_text_or_refused_in_one_line(focus, name):
    """A vehicle name with control characters, mathtext or too many characters: refused in one
    line, or taken; a taken name reaches the report as it is, and holds no control character."""
    import unicodedata

    data = focus.model_dump(mode="json")
    data["name"] = name
    try:
        spec = spec_from_mapping(data, "names.yaml")
    except EvsimError as exc:
        assert str(exc).startswith("names.yaml: name: ") and "\n" not in str(exc)
        return
    assert spec.name == name and 0 < len(name) <= 200
    assert not any(unicodedata.category(c) in ("Cc", "Cf", "Zl", "Zp") for c in name)
