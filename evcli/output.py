"""Writing results: all or nothing, never mixed with an older run, never half-written.

Everything is written into a hidden staging folder beside the target and moved into place with
one rename. An existing evsim result folder (a run's ``summary.json``, a batch's ``batch.json``
or a sweep's ``sweep.json``, written by evsim) is replaced, and the caller says so; any other existing,
non-empty folder is refused unless ``force`` is given. An interrupted write (an exception, Ctrl-C)
removes the staging folder and leaves the target as it was.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from concurrent.futures import Future
from contextlib import contextmanager
from pathlib import Path

from evcli.errors import OutputError

RUN_SCHEMA = "evsim.run/1"
BATCH_SCHEMA = "evsim.batch/1"
SWEEP_SCHEMA = "evsim.sweep/1"
_MARKERS = {"summary.json": RUN_SCHEMA, "batch.json": BATCH_SCHEMA, "sweep.json": SWEEP_SCHEMA}


MANIFEST = ".evsim-files"  # every file evsim wrote into a result folder, one relative path a line


def is_evsim_folder(path: Path) -> bool:
    """True if ``path`` holds a run, batch or sweep written by evsim (its summary file and its
    manifest)."""
    for name, schema in _MARKERS.items():
        try:
            if json.loads((path / name).read_text()).get("schema") == schema:
                return (path / MANIFEST).is_file()
        except (OSError, ValueError, AttributeError):
            continue
    return False


def _files_below(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if not p.is_dir()}


def foreign_files(path: Path) -> list[str]:
    """The files in an evsim result folder that evsim did not write (not in its manifest)."""
    try:
        written = set((path / MANIFEST).read_text(encoding="utf-8").splitlines())
    except (OSError, UnicodeDecodeError):
        return sorted(_files_below(path))
    return sorted(_files_below(path) - written - {MANIFEST})


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files(folder: Path, files: dict) -> None:
    """Write ``files`` into an existing folder, each flushed to disk. A value is text, bytes, a
    function that writes into the open text file (for contents too large to hold in memory), or a
    Future of text or bytes (drawn elsewhere meanwhile: files are written in order)."""
    for name, content in files.items():
        if isinstance(content, Future):
            content = content.result()
        text = {} if isinstance(content, bytes) else {"encoding": "utf-8", "newline": "\n"}
        with open(folder / name, "w" if text else "wb", **text) as f:
            if callable(content):
                content(f)
            else:
                f.write(content)
            f.flush()
            os.fsync(f.fileno())


def check_writable(target: Path) -> None:
    """Raise OutputError now if ``target`` could not be written (its nearest existing folder is
    not writable, or a file stands in the way), so that a simulation is not run for nothing."""
    target = Path(target)
    probe = target if target.exists() else target.parent
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if target.exists() and not target.is_dir():
        raise OutputError(f"{target}: exists and is not a folder; choose another --out")
    if not probe.is_dir():
        raise OutputError(f"{target}: cannot write output ({probe} is not a folder)")
    try:  # a folder made and removed where the output's folders will be made: the real test
        os.rmdir(tempfile.mkdtemp(prefix=f".{target.name or 'out'}.probe-", dir=probe))
    except OSError as exc:
        raise OutputError(f"{target}: cannot write output ({exc.strerror or exc})") from None


@contextmanager
def staged_folder(target: Path, force: bool = False) -> Iterator[tuple[Path, list[bool]]]:
    """Yield (staging folder, [replaced]) and, if the block succeeds, move it to ``target``.

    ``replaced[0]`` is True afterwards if an earlier evsim result in ``target`` was replaced.
    """
    target = Path(target)
    replaced = [target.exists()]
    if replaced[0]:
        if not target.is_dir():
            raise OutputError(f"{target}: exists and is not a folder; choose another --out")
        if any(target.iterdir()) and not is_evsim_folder(target) and not force:
            raise OutputError(
                f"{target}: folder exists and does not hold evsim results; "
                "pass --force to replace it, or choose another --out"
            )
        foreign = foreign_files(target) if is_evsim_folder(target) and not force else []
        if foreign:
            shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
            raise OutputError(
                f"{target}: holds files evsim did not write ({shown}); move them, pass --force to replace "
                "the folder (them included), or choose another --out"
            )
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
        staging.chmod(0o777 & ~_umask())  # mkdtemp makes it private; a result folder is not
    except OSError as exc:
        raise OutputError(f"{target}: cannot write output ({exc.strerror or exc})") from None
    try:
        yield staging, replaced
        (staging / MANIFEST).write_text("".join(f"{name}\n" for name in sorted(_files_below(staging))))
        if replaced[0]:
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
            os.rename(target, old / target.name)
            os.rename(staging, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(staging, target)
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise OutputError(f"{target}: cannot write output ({exc.strerror or exc})") from None
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def write_folder(target: Path, files: dict[str, str | bytes], force: bool = False) -> bool:
    """Write ``files`` (name -> text or bytes) as the folder ``target``, atomically; True if an
    earlier evsim result there was replaced."""
    with staged_folder(target, force) as (staging, replaced):
        write_files(staging, files)
    return replaced[0]
