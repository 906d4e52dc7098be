"""Exit paths (issue 14): a bug is exit 3, an interrupt is exit 130 with the truth about what was
written, an option error is one line, and no exit leaves evsim's hidden folders or the folders
it made for --out behind."""

from __future__ import annotations

import errno
import json
import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest

import evcli.outputs.folders
from tests.conftest import FOCUS_YAML, REPO, focus_sweep, invoke, invoke_raw

RUN = ["run", FOCUS_YAML, "--cycle", "ece15"]


def _hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def _dead_pid() -> int:
    """The pid of a process that has ended (a run killed with -9 leaves such a pid in its names)."""
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


def test_a_bug_is_exit_3_with_one_line_and_the_traceback_in_a_file(monkeypatch):
    import evcli.cli

    def broken(name):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(evcli.cli, "resolve_cycle", broken)
    result = invoke_raw(*RUN, "--no-plots")
    assert result.exit_code == 3 and result.stderr.count("\n") == 1, result.stderr
    assert "evsim: internal error: ZeroDivisionError: float division by zero" in result.stderr
    log = Path(re.search(r"the traceback is in (\S+);", result.stderr)[1])
    assert "Traceback" in log.read_text() and "broken" in log.read_text()
    log.unlink()
    monkeypatch.setenv("EVSIM_DEBUG", "1")
    assert "Traceback" in invoke_raw(*RUN, "--no-plots").stderr


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["run", "focus", "--cycle", "udds", "--method", "sideways"], "'sideways' is not one of"),
        (["run", "focus", "--cycle", "udds", "--nope"], "No such option: --nope"),
        (["validate"], "Missing argument"),
        (["sweep", "focus", "--cycle", "udds", "--samples", "many"], "Invalid value for '--samples'"),
    ],
)
def test_an_option_error_is_one_line(args, expected):
    """Row 23: not typer's five-line usage box."""
    result = invoke_raw(*args)
    assert result.exit_code == 2 and result.stderr.count("\n") == 1 and expected in result.stderr, result.stderr
    assert result.stderr.startswith("evsim: error: ") and "--help" in result.stderr


def test_a_full_stdout_is_one_line():
    """Row 23: `evsim cycles > /dev/full`."""
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "evcli", "cycles"], stdout=full, stderr=subprocess.PIPE, text=True)
    expected = "evsim: error: cannot write to standard output: No space left on device; nothing was written\n"
    assert done.returncode == 2 and done.stderr == expected


@pytest.mark.parametrize("out", ["", "."])
def test_an_out_that_names_no_folder_is_refused(tmp_path, monkeypatch, out):
    """Row 13: `--out ''` is the working folder itself; nothing is made or left there."""
    monkeypatch.chdir(tmp_path)
    result = invoke(*RUN, "--out", out)
    assert result.exit_code == 2 and "names no folder of its own" in result.stderr and result.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("failure", [OSError(errno.ENOSPC, "No space left on device"), KeyboardInterrupt()])
def test_the_folders_made_for_out_go_when_the_write_fails(tmp_path, monkeypatch, failure):
    """Row 14: a full disk or an interrupt while writing leaves neither the staging folder nor the
    parents made for --out."""

    def fails(folder, files):
        raise failure

    monkeypatch.setattr(evcli.outputs.folders, "write_files", fails)
    result = invoke(*RUN, "--out", tmp_path / "small" / "a" / "b" / "out")
    if isinstance(failure, OSError):
        assert result.exit_code == 2 and "cannot write output (No space left on device)" in result.stderr
    else:
        assert result.exit_code == 130 and result.stderr == "evsim: interrupted; no results were written\n"
    assert list(tmp_path.iterdir()) == []


def test_a_failed_final_rename_puts_the_earlier_results_back(tmp_path, monkeypatch):
    """Row 13: the earlier run is set aside, the new one cannot be moved in: the earlier is back,
    and no `.old-` folder stays."""
    out = tmp_path / "out"
    assert invoke(*RUN, "--out", out).exit_code == 0
    before = (out / "summary.json").read_bytes()
    rename = os.rename

    def refuses_the_staging_folder(source, destination):
        if ".evsim-tmp-" in str(source):
            raise OSError(errno.EXDEV, "Invalid cross-device link")
        rename(source, destination)

    monkeypatch.setattr(evcli.outputs.folders.os, "rename", refuses_the_staging_folder)
    result = invoke(*RUN, "--out", out, "--method", "backward")
    assert result.exit_code == 2 and "cannot write output (Invalid cross-device link)" in result.stderr
    assert (out / "summary.json").read_bytes() == before and _hidden(tmp_path) == []


def test_an_interrupt_after_the_results_are_in_place_says_so(tmp_path, monkeypatch):
    """Row 15: SIGTERM while the replaced folder is deleted: the new results are in place, and the
    message says so (not "no results were written")."""
    out = tmp_path / "out"
    assert invoke(*RUN, "--out", out).exit_code == 0
    rmtree = evcli.outputs.folders.shutil.rmtree

    def interrupted_on_the_old_folder(path, *args, **kwargs):
        if ".evsim-old-" in str(path):
            raise KeyboardInterrupt
        rmtree(path, *args, **kwargs)

    monkeypatch.setattr(evcli.outputs.folders.shutil, "rmtree", interrupted_on_the_old_folder)
    result = invoke(*RUN, "--out", out, "--method", "backward")
    assert result.exit_code == 130 and result.stderr.startswith("evsim: interrupted after the results were written")
    assert list(json.loads((out / "summary.json").read_text())["methods"]) == ["backward"]  # the new run


def test_what_a_killed_run_left_is_removed_by_the_next_run_there(tmp_path):
    """A staging folder and a set-aside folder of a process that is gone, each marked as evsim's,
    are removed (and said); one of a live process (a run writing there now) is left alone, as is
    one beside another target."""
    dead, alive = _dead_pid(), os.getpid()
    made = {
        ".out.evsim-tmp-{}-abc": ("out", "tmp", dead),
        ".out.evsim-old-{}-def": ("out", "old", dead),
        ".out.evsim-tmp-{}-ghi": ("out", "tmp", alive),
        ".other.evsim-tmp-{}-jkl": ("other", "tmp", dead),  # beside another target: not this run's business
    }
    for pattern, (name, kind, pid) in made.items():
        (tmp_path / pattern.format(pid)).mkdir()
        (tmp_path / pattern.format(pid) / evcli.outputs.folders.LEFTOVER_MARKER).write_text(
            evcli.outputs.folders._marker_text(name, kind, pid)
        )
    (tmp_path / f".out.evsim-old-{dead}-def" / "out").mkdir()
    result = invoke(*RUN, "--out", tmp_path / "out")
    assert result.exit_code == 0 and result.stderr.count("evsim: note: removed ") == 2
    assert _hidden(tmp_path) == [f".other.evsim-tmp-{dead}-jkl", f".out.evsim-tmp-{alive}-ghi"]


# The console script, with SIGTERM sent to its whole process group from inside one phase of its
# work (the phase's function wrapped, as the signal would find it there): deterministic, where a
# signal after a delay would land in whichever phase a machine's speed put there.
SIGTERM_IN = """
import os, signal, sys
phase, argv = sys.argv[1], sys.argv[2:]

def signalled(function):  # the signal just after the function (set-ups) or as it starts (work)
    after = phase == "first line"
    def wrapper(*args, **kwargs):
        result = function(*args, **kwargs) if after else None
        os.killpg(0, signal.SIGTERM)  # the group: this process and its workers
        return result if after else function(*args, **kwargs)
    return wrapper

import evcli.engine.simulation, evcli.interrupts, evcli.outputs.figures, evcli.outputs.folders, evcli.studies.run
target = {
    "first line": (evcli.interrupts, "install"),
    "drawing figures": (evcli.outputs.figures, "run_figures"),
    "simulating": (evcli.studies.run, "run_vehicle"),
    "simulating a sweep": (evcli.engine.simulation, "simulate"),
    "writing": (evcli.outputs.folders, "write_files"),
}[phase]
setattr(target[0], target[1], signalled(getattr(*target)))
sys.argv = ["evsim", *argv]
from evcli import main
main()
"""


def _group(pgid: int) -> list[int]:
    """The live (not zombie) processes of a process group, from /proc."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()  # after "pid (command)"
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def _group_ends(pgid: int, timeout_s: float = 30.0) -> bool:
    """Wait for every process of the group to end (each one's pidfd turns readable when it does)."""
    deadline = time.monotonic() + timeout_s
    for pid in _group(pgid):
        try:
            fd = os.pidfd_open(pid)
        except ProcessLookupError:
            continue
        try:
            select.select([fd], [], [], max(deadline - time.monotonic(), 0.0))
        finally:
            os.close(fd)
    return not _group(pgid)


def _sigterm_in(phase: str, *argv) -> subprocess.CompletedProcess:
    """The console script with ``argv``, SIGTERM to its process group in ``phase``; its group ended."""
    child = subprocess.Popen([sys.executable, "-c", SIGTERM_IN, phase, *map(str, argv)], cwd=REPO,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    stderr = child.communicate(timeout=120)[1]
    assert _group_ends(child.pid), f"a process of the run outlived it ({phase})"
    return subprocess.CompletedProcess(child.args, child.returncode, "", stderr)


@pytest.mark.parametrize("phase", ["first line", "simulating", "drawing figures", "writing"])
def test_sigterm_in_any_phase_of_a_run_ends_it_cleanly(tmp_path, phase):
    """Rows 14 and 17: SIGTERM to the process group at evsim's first line, while simulating, while
    drawing the figures, while writing: exit 130 with one line; no traceback, no process left, no
    folder made for --out, no hidden staging folder."""
    out = tmp_path / "deep" / "er" / "out"
    done = _sigterm_in(phase, "run", FOCUS_YAML, "--cycle", "udds", "--out", out)
    assert done.returncode == 130, (phase, done.stderr)
    assert done.stderr == "evsim: interrupted; no results were written\n", (phase, done.stderr)
    assert list(tmp_path.iterdir()) == []


def test_sigterm_to_a_sweep_s_process_group_is_one_line(tmp_path):
    """Row 16: SIGTERM to the process group while the sweep simulates (its threads at work): the
    main process says it was interrupted, nothing is left."""
    out = tmp_path / "out"
    done = _sigterm_in("simulating a sweep", *focus_sweep("body.mass_kg=1500:1900:3"), "--out", out)
    assert done.returncode == 130 and done.stderr == "evsim: interrupted; no results were written\n", done.stderr
    assert list(tmp_path.iterdir()) == []
