"""Writing results: all or nothing, never mixed with an older run, never half-written.

Everything is written into a hidden staging folder beside the target and moved into place with
one rename. An existing evsim result folder (a run's ``summary.json``, a batch's ``batch.json``,
a sweep's ``sweep.json``, a range test's ``range.json`` or a label's ``label.json``, written by
evsim) is replaced, and the caller says so; any other existing, non-empty folder is refused
unless ``force`` is given. An interrupted write (an exception, Ctrl-C, SIGTERM) removes the
staging folder and the folders it made above it, and leaves the target as it was; the renames
that put the result in place finish before a signal is taken. Hidden folders that a killed evsim
left beside a target are removed by the next write there.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from evcli import interrupts
from evcli.errors import OutputError
from evcli.inputs.resources import read_input

RUN_SCHEMA = "evsim.run/1"
BATCH_SCHEMA = "evsim.batch/1"
SWEEP_SCHEMA = "evsim.sweep/1"
RANGE_SCHEMA = "evsim.range/1"
LABEL_SCHEMA = "evsim.label/1"
_MARKERS = {
    "summary.json": RUN_SCHEMA,
    "batch.json": BATCH_SCHEMA,
    "sweep.json": SWEEP_SCHEMA,
    "range.json": RANGE_SCHEMA,
    "label.json": LABEL_SCHEMA,
}


MANIFEST = ".evsim-files"  # every file evsim wrote into a result folder, one relative path a line


MAX_RESULT_FILE_BYTES = 64 * 2**20  # a result's own JSON or manifest: a batch of thousands of runs is a few MB


def read_result_file(path: Path) -> str:
    """The text of a file in a folder evsim may have written (a result's JSON, its manifest, a
    leftover's marker), through the one guarded reader (``resources.read_input``): a regular file
    only (a pipe, a device or a socket is refused without blocking), at most
    MAX_RESULT_FILE_BYTES; anything else is an OutputError."""
    return read_input(path, MAX_RESULT_FILE_BYTES, "result", OutputError).decode("utf-8")


def is_evsim_folder(path: Path) -> bool:
    """True if ``path`` holds a run, batch or sweep written by evsim (its summary file and its
    manifest)."""
    for name, schema in _MARKERS.items():
        try:
            if json.loads(read_result_file(path / name)).get("schema") == schema:
                return (path / MANIFEST).is_file()
        except (OutputError, ValueError, AttributeError, RecursionError):
            continue
    return False


def _files_below(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if not p.is_dir()}


def foreign_files(path: Path) -> list[str]:
    """The files in an evsim result folder that evsim did not write (not in its manifest)."""
    try:
        written = set(read_result_file(path / MANIFEST).splitlines())
    except (OutputError, UnicodeDecodeError):
        return sorted(_files_below(path))
    return sorted(_files_below(path) - written - {MANIFEST})


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files(folder: Path, files: dict) -> None:
    """Write ``files`` into an existing folder, each flushed to disk. A value is text, bytes, or a
    function that writes into the open text file (for contents too large to hold in memory)."""
    for name, content in files.items():
        text = {} if isinstance(content, bytes) else {"encoding": "utf-8", "newline": "\n"}
        with open(folder / name, "w" if text else "wb", **text) as f:
            if callable(content):
                content(f)
            else:
                f.write(content)
            f.flush()
            os.fsync(f.fileno())


def check_import_target(source: Path, target: Path, force: bool) -> None:
    """``target`` may receive what evsim makes of ``source``: never ``source`` itself (not even
    with ``force``: the user's input would be lost), never something other than a regular file
    (a device, a folder, a pipe: replacing it is not writing a file), and an existing file only
    with ``force``."""
    if not os.path.lexists(target):
        return
    try:
        same = os.path.exists(source) and os.path.samefile(source, target)
    except OSError:
        same = False
    if same:
        raise OutputError(f"{target}: is the input itself; give --out another file (evsim never writes over its input)")
    if not target.is_file() or target.is_symlink():
        raise OutputError(f"{target}: exists and is not a regular file; give --out a file to write")
    if not force:
        raise OutputError(f"{target}: exists; give --force to replace it, or --out another file")


def write_file(target: Path, text: str) -> None:
    """Write one text file whole or not at all: into a hidden file beside it, flushed, then
    renamed over ``target``."""
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"{target}: the folder {folder} does not exist")
    handle, staging = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".evsim-partial", dir=folder)
    try:
        with os.fdopen(handle, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(staging, 0o666 & ~_umask())
        os.replace(staging, target)
        _committed.append(target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(staging)
        if isinstance(exc, OSError):  # a full disk, a quota: the file's trouble, not the terminal's
            raise OutputError(f"{target}: cannot write ({exc.strerror or exc}); nothing was written") from None
        raise


_committed: list[Path] = []  # result folders (and single files) moved into place by this process, in order


def committed_folders() -> list[Path]:
    """The result folders (and single files, a track import's cycle) this process has moved into
    place so far (an interrupt after one of them came too late to stop it)."""
    return list(_committed)


def _check_names_a_folder(target: Path) -> None:
    """``target`` names a folder of its own, and no file stands where it would be."""
    if target.name in ("", ".", ".."):
        raise OutputError(f"--out {str(target)!r}: names no folder of its own; give a path such as outputs/run")
    if target.exists() and not target.is_dir():
        raise OutputError(f"{target}: exists and is not a folder; choose another --out")


def check_writable(target: Path) -> None:
    """Raise OutputError now if ``target`` could not be written (its nearest existing folder is
    not writable, or a file stands in the way), so that a simulation is not run for nothing."""
    target = Path(target)
    _check_names_a_folder(target)
    probe = target if target.exists() else target.parent
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"{target}: cannot write output ({probe} is not a folder)")
    try:  # a folder made and removed where the output's folders will be made: the real test
        os.rmdir(tempfile.mkdtemp(prefix=_hidden_prefix(target, "probe"), dir=probe))
    except OSError as exc:
        raise OutputError(f"{target}: cannot write output ({exc.strerror or exc})") from None


# --- the hidden folders beside a target: named by their kind and the pid of the process that made
# them, in a form no user would choose, and marked inside as evsim's (a name alone proves nothing)


def _hidden_prefix(target: Path, kind: str) -> str:
    return f".{target.name}.evsim-{kind}-{os.getpid()}-"


_HIDDEN = re.compile(r"\.(?P<name>.+)\.evsim-(?P<kind>tmp|old|probe)-(?P<pid>\d+)-[^/]+")
LEFTOVER_MARKER = ".evsim-working-folder"  # written first into every hidden folder evsim makes


def _marker_text(name: str, kind: str, pid: int) -> str:
    return f"evsim {kind} folder of process {pid} for {name}\n"


def _hidden_folder(target: Path, kind: str) -> Path:
    """A new hidden folder beside ``target``, marked as evsim's before anything goes into it."""
    folder = Path(tempfile.mkdtemp(prefix=_hidden_prefix(target, kind), dir=target.parent))
    (folder / LEFTOVER_MARKER).write_text(_marker_text(target.name, kind, os.getpid()), encoding="utf-8")
    return folder


def _is_leftover(entry: Path, target: Path) -> bool:
    """Whether ``entry`` is a hidden folder an evsim made for ``target`` and left (its process is
    gone: a live one may be writing there now): its name and its marker both say so."""
    match = _HIDDEN.fullmatch(entry.name)
    if not match or match["name"] != target.name or entry.is_symlink() or not entry.is_dir():
        return False
    try:
        marked = read_result_file(entry / LEFTOVER_MARKER) == _marker_text(
            target.name, match["kind"], int(match["pid"])
        )
    except (OutputError, UnicodeDecodeError):
        return False
    return marked and not _alive(int(match["pid"]))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # it exists, and is someone else's
        return True
    return True


def remove_leftovers(target: Path) -> list[Path]:
    """Remove the hidden staging and old folders beside ``target`` that a killed evsim left
    (their process is gone: a live one may be writing there now); return what was removed."""
    removed = []
    try:
        entries = list(target.parent.iterdir()) if target.parent.is_dir() else []
    except OSError:
        return removed
    for entry in entries:
        if _is_leftover(entry, target):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


def _missing_parents(folder: Path) -> list[Path]:
    """The folders above ``folder`` that do not exist yet, nearest first."""
    missing = []
    for parent in folder.parents:
        if parent.exists():
            break
        missing.append(parent)
    return missing


def _remove_if_empty(folders: list[Path]) -> None:
    for folder in folders:  # nearest first
        try:
            folder.rmdir()
        except OSError:
            return


@dataclass
class Outcome:
    """What writing a result folder did besides writing it."""

    replaced: bool = False  # an earlier evsim result there was replaced
    leftovers: list[Path] = field(default_factory=list)  # hidden folders of a killed run, removed


def _check_replaceable(target: Path, force: bool) -> None:
    if force:
        return
    evsim_results = is_evsim_folder(target)
    if any(target.iterdir()) and not evsim_results:
        raise OutputError(
            f"{target}: folder exists and does not hold evsim results; "
            "pass --force to replace it, or choose another --out"
        )
    foreign = foreign_files(target) if evsim_results else []
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise OutputError(
            f"{target}: holds files evsim did not write ({shown}); move them, pass --force to replace "
            "the folder (them included), or choose another --out"
        )


def _move_into_place(staging: Path, target: Path, replacing: bool) -> None:
    """Rename ``staging`` to ``target`` (the earlier ``target`` first set aside, then removed)."""
    old = _hidden_folder(target, "old") if replacing else None
    try:
        with interrupts.held():  # never half of the two renames
            if old is not None:
                os.rename(target, old / target.name)
            try:
                os.rename(staging, target)
            except OSError:
                if old is not None:  # put the earlier results back
                    os.rename(old / target.name, target)
                raise
            _committed.append(target)
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


@contextmanager
def staged_folder(target: Path, force: bool = False) -> Iterator[tuple[Path, Outcome]]:
    """Yield (staging folder, outcome) and, if the block succeeds, move it to ``target``.

    On any failure or interrupt the staging folder, and the folders made above it, are removed and
    ``target`` is as it was.
    """
    target = Path(target)
    _check_names_a_folder(target)
    outcome = Outcome(replaced=target.exists())
    if outcome.replaced:
        _check_replaceable(target, force)
    made = _missing_parents(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        outcome.leftovers = remove_leftovers(target)
        staging = _hidden_folder(target, "tmp")
        staging.chmod(0o777 & ~_umask())  # mkdtemp makes it private; a result folder is not
    except OSError as exc:
        _remove_if_empty(made)
        raise OutputError(f"{target}: cannot write output ({exc.strerror or exc})") from None
    try:
        yield staging, outcome
        (staging / LEFTOVER_MARKER).unlink()  # a result folder, no longer a working one
        (staging / MANIFEST).write_text("".join(f"{name}\n" for name in sorted(_files_below(staging))))
        _move_into_place(staging, target, outcome.replaced)
    except BaseException as exc:
        shutil.rmtree(staging, ignore_errors=True)
        _remove_if_empty(made)
        if isinstance(exc, OSError):
            raise OutputError(f"{target}: cannot write output ({exc.strerror or exc})") from None
        raise


def write_folder(target: Path, files: dict, force: bool = False) -> Outcome:
    """Write ``files`` (name -> content, as :func:`write_files` takes it) as the folder ``target``,
    atomically."""
    with staged_folder(target, force) as (staging, outcome):
        write_files(staging, files)
    return outcome
