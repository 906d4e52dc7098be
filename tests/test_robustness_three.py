"""Robustness, round three: each root cause of the adversarial round, held to the promise the
README makes (one line, the right exit code, nothing lost, no traceback). Each test failed on the
commit before the fixes."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading

import numpy as np
import pytest
import yaml

import evcli
from evcli.outputs import folders
from evcli.studies import dispatch
from tests.conftest import FOCUS_YAML, focus_sweep, invoke


def errors_of(result) -> list[str]:
    """What a command printed on stderr besides its notes (a first compile's note, say)."""
    return [line for line in result.stderr.splitlines() if not line.startswith("evsim: note:")]


def write_config(path, **changes) -> None:
    """The Focus's config with dotted-path changes, as YAML at ``path``."""
    data = yaml.safe_load(FOCUS_YAML.read_text())
    for dotted, value in changes.items():
        section, field = dotted.split(".")
        data[section][field] = value
    path.write_text(yaml.safe_dump(data))


def test_a_users_folder_named_like_a_leftover_is_never_removed(tmp_path):
    """Row 1: `.results.old-2024-06-01` and `.results.tmp-1999-draft` were deleted as leftovers
    of a killed evsim (a name pattern anyone can match). Now a leftover is a folder whose name
    and marker both say it is evsim's, of a process that is gone: those are removed, nothing else."""
    for name in (".results.old-2024-06-01", ".results.tmp-1999-draft", ".results.evsim-old-999999999-x"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "thesis.tex").write_text("precious")
    leftover = tmp_path / ".results.evsim-tmp-999999999-abc"  # no such pid: a killed evsim's, marked
    leftover.mkdir()
    (leftover / folders.LEFTOVER_MARKER).write_text(folders._marker_text("results", "tmp", 999999999))
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", tmp_path / "results")
    assert result.exit_code == 0, result.output
    for name in (".results.old-2024-06-01", ".results.tmp-1999-draft", ".results.evsim-old-999999999-x"):
        assert (tmp_path / name / "thesis.tex").read_text() == "precious"
    assert not leftover.exists() and "removed" in result.stderr
    hidden = {p.name for p in tmp_path.iterdir() if p.name.startswith(".")}  # no working folder of this run left
    assert hidden == {".results.old-2024-06-01", ".results.tmp-1999-draft", ".results.evsim-old-999999999-x"}


@pytest.fixture()
def silent_server():
    """A TCP server on loopback that accepts and never answers (as a web server waits for a
    request line): the port."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    accepted = []
    stop = threading.Event()

    def serve():
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join()
    for connection in accepted:
        connection.close()
    server.close()


def test_a_scheduler_address_that_never_shakes_hands_is_one_line(tmp_path, monkeypatch, silent_server):
    """Row 2: only the TCP connect was bounded, and a server that accepts and says nothing hung
    the sweep for ever. The whole handshake is bounded (here at 1 s) and is one line, exit 2."""
    pytest.importorskip("distributed")
    monkeypatch.setattr(dispatch, "CONNECT_TIMEOUT_S", 1.0)
    address = f"tcp://127.0.0.1:{silent_server}"
    result = invoke(*focus_sweep("body.mass_kg=1500:1900:5"), "--executor", "dask", "--scheduler", address,
                    "--out", tmp_path / "s")  # fmt: skip
    assert result.exit_code == 2 and errors_of(result) == [f"evsim: error: --scheduler {address}: no Dask "
                                                           "scheduler answered within 1 s"]  # fmt: skip
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    "address",
    [
        "tls://127.0.0.1:1",
        "ucx://127.0.0.1:1",
        "foo://127.0.0.1:8786",
        "",
        "not a url",
        "inproc://x",
        "tcp://[::1",
        "http://127.0.0.1:1",
        "tcp://127.0.0.1",
    ],
)
@pytest.mark.parametrize("command", ["sweep", "batch"])
def test_a_scheduler_address_evsim_cannot_use_is_one_line_before_any_client(tmp_path, address, command):
    """Rows 3 and 4: tls:// and ucx:// ended in exit 3, other addresses in a Client.__del__
    traceback 20 s after the error. The address is checked before any client exists."""
    args = focus_sweep("body.mass_kg=1500:1900:5") if command == "sweep" else ["batch", FOCUS_YAML, "--cycles", "ece15"]
    result = invoke(*args, "--executor", "dask", "--scheduler", address, "--out", tmp_path / "s")
    assert result.exit_code == 2 and len(errors_of(result)) == 1
    assert "expected a Dask scheduler's address, tcp://HOST:PORT" in result.stderr


@pytest.mark.parametrize("workers", [0, -1, 10_000])
def test_a_local_clusters_size_is_bounded_in_the_cli_and_the_api(tmp_path, workers):
    """Rows 5 and 7: --workers 10000 tried to start 10,000 processes; the API took 0 as one a
    core and waited 120 s on -1. One check, at most four a core, for both faces."""
    most = dispatch.max_local_workers()
    if workers > 0:
        result = invoke(*focus_sweep("body.mass_kg=1500:1900:5"), "--executor", "dask", "--workers", workers,
                        "--out", tmp_path / "s")  # fmt: skip
        assert result.exit_code == 2 and f"from 1 to {most}" in result.stderr
    with pytest.raises(evcli.EvsimError, match=f"expected a whole number from 1 to {most}"):
        evcli.sweep("focus", "ece15", ["body.mass_kg=1500:1600:3"], tmp_path / "api", method="backward",
                    executor="dask", workers=workers)  # fmt: skip


@pytest.mark.parametrize("special", ["fifo", "zero"])
def test_a_special_file_in_the_output_folder_is_refused_without_blocking(tmp_path, special):
    """Row 6: a FIFO named summary.json blocked `evsim run` for ever, /dev/zero behind it was a
    MemoryError. Result files are read through the one guarded reader: regular files only."""
    out = tmp_path / "d"
    out.mkdir()
    if special == "fifo":
        os.mkfifo(out / "summary.json")
    else:
        (out / "summary.json").symlink_to("/dev/zero")
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", out)
    assert result.exit_code == 2 and "does not hold evsim results" in result.stderr


def test_a_huge_summary_is_refused_unread(tmp_path):
    """Row 6: a 1 GB summary.json was read whole by `evsim diff` (and before a folder was
    refused); past the bound for a result file it is one line, unread."""
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", tmp_path / "a").exit_code == 0
    (tmp_path / "b").mkdir()
    with open(tmp_path / "b" / "summary.json", "wb") as f:
        f.truncate(folders.MAX_RESULT_FILE_BYTES + 1)  # sparse: costs no disk
    result = invoke("diff", tmp_path / "a", tmp_path / "b")
    assert result.exit_code == 2 and "larger than" in result.stderr and len(errors_of(result)) == 1


def test_a_sweep_file_and_a_clashing_command_line_option_are_refused(tmp_path):
    """Row 8: `evsim sweep my_sweep.yaml --cycle udds` ran the file's HWFET without a word, and
    --vary and --samples were ignored too. Refused, naming the file and the option."""
    (tmp_path / "my_sweep.yaml").write_text(f"config: {FOCUS_YAML}\ncycle: hwfet\nvary:\n  body.mass_kg: 1500:1900:3\n")
    for option in (["--cycle", "udds"], ["--vary", "body.mass_kg=1:2:2"], ["--samples", "5"], ["--seed", "3"]):
        result = invoke("sweep", tmp_path / "my_sweep.yaml", *option, "--out", tmp_path / "s")
        assert result.exit_code == 2 and f"{option[0]} on the command line would be ignored" in result.stderr
        assert not (tmp_path / "s").exists()


def test_a_label_of_a_battery_at_its_capacity_floor_is_invalid_not_a_crash(tmp_path):
    """Row 9: battery.capacity_kwh at its documented floor gave a ZeroDivisionError (exit 3) in
    the combined range, a harmonic mean of 0 km ranges: it combines to 0, and the label is an
    invalid result (exit 1) that writes no NaN."""
    write_config(tmp_path / "tiny.yaml", **{"battery.capacity_kwh": 0.001})
    result = invoke("label", tmp_path / "tiny.yaml", "--out", tmp_path / "label")
    assert result.exit_code == 1, result.output
    document = json.loads((tmp_path / "label" / "label.json").read_text())
    assert [document["methods"][m]["combined"]["range_km"] for m in ("backward", "forward")] == [0.0, 0.0]
    assert "nan" not in (tmp_path / "label" / "label.md").read_text().lower()


@pytest.mark.parametrize("number", ["9" * 4000, "1e400"])
def test_diff_reports_a_number_beyond_a_float_as_a_change(tmp_path, number):
    """Row 11: a 4,000-digit integer in a summary was an OverflowError (exit 3): it is a number
    beyond a float, infinite, and the comparison reports it beyond tolerance (exit 1), as it
    does a figure that became infinite."""
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", tmp_path / "a").exit_code == 0
    (tmp_path / "b").mkdir()
    text = (tmp_path / "a" / "summary.json").read_text()
    distance = json.loads(text)["methods"]["forward"]["distance_km"]
    (tmp_path / "b" / "summary.json").write_text(text.replace(f'"distance_km": {distance}', f'"distance_km": {number}'))
    result = invoke("diff", tmp_path / "a", tmp_path / "b")
    assert result.exit_code == 1 and "distance_km" in result.stdout and not errors_of(result)


def test_an_infinite_smoothing_window_is_refused(tmp_path):
    """Row 12: --smooth-m inf was an OverflowError (exit 3)."""
    result = invoke("cycles", "import", tmp_path / "t.gpx", "--smooth-m", "inf")
    assert result.exit_code == 2 and "--smooth-m" in result.stderr


def api_calls(tmp_path):
    """Row 14: the Python API's calls with a wrong type or value, each of which raised a raw
    AttributeError, ValueError, TypeError, KeyError or a pandas or pyarrow error."""
    spec, cycle = evcli.load_spec("focus"), evcli.load_cycle("ece15")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "sweep.csv").write_text('a,"b\n1,2,3,4\n')
    (tmp_path / "badp").mkdir()
    (tmp_path / "badp" / "sweep.parquet").write_text("not parquet")
    vary = ["body.mass_kg=1500:1600:3"]

    def sweep(**options):
        return lambda: evcli.sweep(
            spec, "ece15", vary, options.pop("out", tmp_path / "s"), method="backward", **options
        )

    return {
        "load_spec(None)": lambda: evcli.load_spec(None),
        "load_spec(3)": lambda: evcli.load_spec(3),
        "load_cycle()": lambda: evcli.load_cycle(),
        "simulate([], cycle)": lambda: evcli.simulate([], cycle),
        "sweep(vary=None)": lambda: evcli.sweep(spec, "ece15", None, tmp_path / "s"),
        "sweep(vary=[3])": lambda: evcli.sweep(spec, "ece15", [3], tmp_path / "s"),
        "with_values(None)": lambda: spec.with_values(None),
        "with_values(list)": lambda: spec.with_values([("body.mass_kg", 1)]),
        "with_values({1: 2})": lambda: spec.with_values({1: 2}),
        "load_cycle(text)": lambda: evcli.load_cycle(time_s="abc", speed_mps="def"),
        "load_cycle(dict in list)": lambda: evcli.load_cycle(time_s=[0, {}], speed_mps=[0, 1]),
        "load_cycle(number)": lambda: evcli.load_cycle(3.5),
        "simulate(None)": lambda: evcli.simulate(None, cycle),
        "simulate(spec, None)": lambda: evcli.simulate(spec, None),
        "simulate(executor=gpu)": lambda: evcli.simulate(spec, cycle, executor="gpu"),
        "simulate(method=sideways)": lambda: evcli.simulate(spec, cycle, method="sideways"),
        "summary of a method not run": lambda: evcli.simulate(spec, cycle, method="backward").summary("forward"),
        "trace(sideways)": lambda: evcli.simulate(spec, cycle, method="backward").trace("sideways"),
        "sweep(table_format=xlsx)": sweep(table_format="xlsx"),
        "sweep(chunk=1.5)": sweep(chunk=1.5),
        "sweep(chunk=-5)": sweep(chunk=-5),
        "sweep(chunk=0)": sweep(chunk=0),
        "sweep(samples=0)": sweep(samples=0),
        "sweep(out=None)": sweep(out=None),
        "sweep(executor=gpu)": sweep(executor="gpu"),
        "read_sweep(None)": lambda: evcli.read_sweep(None),
        "read_sweep(broken csv)": lambda: evcli.read_sweep(tmp_path / "bad"),
        "read_sweep(broken parquet)": lambda: evcli.read_sweep(tmp_path / "badp"),
    }


def test_every_wrong_argument_of_the_python_api_is_an_evsim_error(tmp_path):
    """Row 14: "every problem is an evcli.EvsimError" holds for each call, with a one-line
    message; and no sweep folder was written by any of them."""
    for name, call in api_calls(tmp_path).items():
        with pytest.raises(evcli.EvsimError) as raised:
            call()
        assert "\n" not in str(raised.value), name
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    ("arrays", "message"),
    [
        ({"time_s": [0, 1, 2], "speed_mps": [0, 10, 0], "grade_frac": [0, 5, 0]}, r"row 1: grade_pct must be within"),
        ({"time_s": [0, 1, 2], "speed_mps": [0, 1e6, 0]}, r"row 1: speed_mps must be within \[0, 138.889\]"),
        ({"time_s": [0, 1, 1], "speed_mps": [0, 1, 2]}, r"row 2: time_s 1 repeats row 1 with a different value"),
        ({"time_s": [0, np.nan], "speed_mps": [0, 1]}, r"row 1: time_s: expected a finite number"),
    ],
)
def test_a_cycle_of_arrays_is_held_to_the_csv_loaders_rules(arrays, message):
    """Row 15: a 500 % grade given as arrays was a valid result (the CSV loader refuses beyond
    100 %), a speed of 1e6 m/s accepted: arrays go through the loader's own checks."""
    with pytest.raises(evcli.EvsimError, match=message):
        evcli.load_cycle(**arrays)


def test_a_motor_map_file_that_is_not_one_is_not_echoed(tmp_path):
    """Row 17: `motor.map_file: /etc/passwd` printed the file's first line: a config could make
    evsim echo any readable file. A first row that is not column names is not shown."""
    (tmp_path / "secret.csv").write_text("root:x:0:0:secret-password:/root:/bin/bash\n1,2,3\n")
    data = yaml.safe_load(FOCUS_YAML.read_text())
    data["motor"] = {"kind": "loss_map", "map_file": "secret.csv", "inverter_in_map": True}
    (tmp_path / "car.yaml").write_text(yaml.safe_dump(data))
    result = invoke("validate", tmp_path / "car.yaml")
    assert result.exit_code == 2 and "secret.csv" in result.stderr
    assert "secret-password" not in result.stderr and "root:x" not in result.stderr


def test_a_result_beyond_floating_point_writes_no_nan(tmp_path):
    """Row 18: `inverter_efficiency_pct: 1e-300` is rightly invalid, but report.md wrote nan in
    two residual rows and backward.csv held inf: evsim never writes NaN or inf (n/a in the
    report, a blank cell in a CSV)."""
    write_config(tmp_path / "car.yaml", **{"motor.inverter_efficiency_pct": 1e-300})
    result = invoke("run", tmp_path / "car.yaml", "--cycle", "ece15", "--out", tmp_path / "r")
    assert result.exit_code == 1, result.output
    for name in ("report.md", "backward.csv", "forward.csv"):
        text = (tmp_path / "r" / name).read_text().lower()
        cells = [cell for line in text.splitlines() for cell in line.replace("|", ",").split(",")]
        assert not {"nan", "inf", "-inf"} & {cell.strip() for cell in cells}, name


def test_a_failure_to_print_after_the_results_are_written_is_its_own_code(tmp_path):
    """Row 19: `evsim run ... > /dev/full` said "exit 2, nothing written" with the outputs
    written whole. It names what was written and exits 4."""
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "evcli", "run", str(FOCUS_YAML), "--cycle", "ece15", "--no-plots", "--out",
             str(tmp_path / "r")], stdout=full, stderr=subprocess.PIPE, text=True, check=False,
        )  # fmt: skip
    assert done.returncode == 4, done.stderr
    assert f"wrote {tmp_path / 'r'}, whole" in done.stderr and (tmp_path / "r" / "summary.json").is_file()


def test_a_full_disk_and_a_folder_as_input_are_named_rightly(tmp_path, monkeypatch):
    """Row 20: a full disk while writing the cycle said "cannot write to standard output"; a
    folder given as the track said "cannot write to 3: Is a directory" (a read called a write,
    a file named by its descriptor)."""
    (tmp_path / "d.gpx").mkdir()
    result = invoke("cycles", "import", tmp_path / "d.gpx", "-o", tmp_path / "x.csv")
    assert result.exit_code == 2 and "d.gpx: is a folder" in result.stderr
    (tmp_path / "log.csv").write_text("time_s,speed_kmh\n0,0\n1,10\n2,0\n")

    def full_disk(*_):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(folders.os, "replace", full_disk)
    result = invoke("cycles", "import", tmp_path / "log.csv", "-o", tmp_path / "x.csv")
    assert result.exit_code == 2 and "x.csv: cannot write (No space left on device)" in result.stderr
    assert "standard output" not in result.stderr and not list(tmp_path.glob(".x.csv*"))


def test_a_log_with_a_duplicate_column_is_refused(tmp_path):
    """Row 21: the second of two elevation_m columns won (the cycle loader refuses such a file)."""
    (tmp_path / "log.csv").write_text("time_s,speed_kmh,elevation_m,elevation_m\n0,0,1,2\n1,10,1,2\n2,0,1,2\n")
    result = invoke("cycles", "import", tmp_path / "log.csv", "-o", tmp_path / "x.csv")
    assert result.exit_code == 2 and "duplicate column 'elevation_m'" in result.stderr


def test_an_error_about_many_cycles_names_a_few_and_a_count(tmp_path):
    """Row 23: `evsim range --cycle` with 5,000 names gave a 30 KB line."""
    result = invoke("range", FOCUS_YAML, "--cycle", ",".join(["udds"] * 5000), "--out", tmp_path / "r")
    assert result.exit_code == 2 and "(5000 cycles)" in result.stderr
    assert max(len(line) for line in result.stderr.splitlines()) < 400


def test_a_boolean_for_a_number_says_what_it_got_once(tmp_path):
    """Row 24: "(got True) (got True)"."""
    write_config(tmp_path / "car.yaml", **{"body.mass_kg": True})
    result = invoke("validate", tmp_path / "car.yaml")
    assert result.exit_code == 2 and result.stderr.count("(got True)") == 1
    with pytest.raises(evcli.EvsimError) as raised:
        evcli.load_spec("focus").with_values({"body.mass_kg": True})
    assert str(raised.value).count("(got True)") == 1


@pytest.mark.parametrize("fmt", ["%.7g", ["%d", "%.10g", "%.10g", "%.3f"]])
def test_csv_numbers_are_savetxt_s_text_with_every_undefined_cell_blank(fmt):
    """The block formatter writes numpy's savetxt text, cell for cell, with a blank wherever the
    value is not finite: in the first, the last and adjacent cells, in every row."""
    import io
    import re

    from evcli.outputs.run_report import csv_numbers

    rng = np.random.default_rng(3)
    numbers = rng.normal(size=(40, 4)) * 10.0 ** rng.integers(-8, 9, size=(40, 4))
    numbers[:, 0] = np.round(numbers[:, 0])  # an integer column (for %d)
    undefined = rng.random((40, 4)) < 0.3
    undefined[:, 0] = False if isinstance(fmt, list) else undefined[:, 0]  # %d columns are never undefined
    numbers[undefined] = rng.choice([np.nan, np.inf, -np.inf], size=int(undefined.sum()))
    expected = io.StringIO()
    np.savetxt(expected, numbers, fmt=fmt, delimiter=",")
    cells = [line.split(",") for line in expected.getvalue().splitlines()]
    blanked = [["" if re.fullmatch(r"-?(nan|inf)", cell) else cell for cell in row] for row in cells]
    assert csv_numbers(numbers, fmt).splitlines() == [",".join(row) for row in blanked]
    assert sum(cell == "" for row in blanked for cell in row) == undefined.sum() > 0
