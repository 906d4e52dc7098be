"""Where the compiled kernel is cached, keyed by the model's source.

numba's cache checks only the source file of the kernel itself, not the physics it calls; so the
cache lives in a folder named by a hash of every source file the kernel compiles, and an edit of
any equation compiles afresh instead of running a stale kernel.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

# every source the kernel compiles, relative to the package
MODEL_SOURCES = ("physics", "control", "engine/step.py", "engine/totals.py", "engine/drive.py", "engine/records.py",
                 "engine/lanes.py", "engine/kernel.py", "units.py")  # fmt: skip


@functools.cache  # read once a process: the note before compiling and the kernel's import both ask
def model_source_hash() -> str:
    """SHA-256 (first 16 hex digits) of the model's source files."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for entry in MODEL_SOURCES:
        path = root / entry
        for file in sorted(path.glob("*.py")) if path.is_dir() else [path]:
            digest.update(file.name.encode() + b"\0" + file.read_bytes())
    return digest.hexdigest()[:16]


def kernel_cache_dir() -> Path:
    """``$EVSIM_CACHE_DIR`` (or ``$XDG_CACHE_HOME/evsim``, ``~/.cache/evsim``) / numba / hash."""
    base = os.environ.get("EVSIM_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "evsim"
    )
    return Path(base) / "numba" / model_source_hash()
