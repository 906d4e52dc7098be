"""Writing a run's files: all or nothing, never mixed with an older run, never half-written.

Files are written into a temporary folder beside the target and moved into place with one
rename. An existing evsim run folder (it has a ``summary.json`` written by evsim) is replaced, and
the caller says so; any other existing, non-empty folder is refused unless ``force`` is given.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from evcli.errors import OutputError

RUN_SCHEMA = "evsim.run/1"


def is_evsim_run_folder(path: Path) -> bool:
    """True if ``path`` holds a summary.json written by evsim."""
    try:
        return json.loads((path / "summary.json").read_text()).get("schema") == RUN_SCHEMA
    except (OSError, ValueError, AttributeError):
        return False


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_folder(target: Path, files: dict[str, str | bytes], force: bool = False) -> bool:
    """Write ``files`` (name -> content) as the folder ``target``, atomically.

    Returns True if an earlier run in ``target`` was replaced. Raises OutputError when the target
    cannot be written or holds something that is not an evsim run (without ``force``).
    """
    target = Path(target)
    replaced = target.exists()
    if replaced:
        if not target.is_dir():
            raise OutputError(f"{target}: exists and is not a folder; choose another --out")
        if any(target.iterdir()) and not is_evsim_run_folder(target) and not force:
            raise OutputError(
                f"{target}: folder exists and does not hold an evsim run; "
                "pass --force to replace it, or choose another --out"
            )
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
        staging.chmod(0o777 & ~_umask())  # mkdtemp makes it private; a result folder is not
    except OSError as exc:
        raise OutputError(f"{target}: cannot write output ({exc.strerror or exc})") from None
    try:
        for name, content in files.items():
            mode = "wb" if isinstance(content, bytes) else "w"
            with open(staging / name, mode, **({} if mode == "wb" else {"encoding": "utf-8", "newline": "\n"})) as f:
                f.write(content)
                f.flush()
                os.fsync(f.fileno())
        if replaced:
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
    return replaced
