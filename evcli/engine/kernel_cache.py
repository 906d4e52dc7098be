"""How evsim compiles its kernels (numba, ``cached_in_evsim_cache``), and where they are cached,
keyed by the model's source.

numba's cache checks only the source file of the kernel itself, not the physics it calls; so the
cache lives in a folder named by a hash of every source file the kernel compiles, and an edit of
any equation compiles afresh instead of running a stale kernel.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

# every source the kernels compile, relative to the package
MODEL_SOURCES = ("physics", "control", "engine/step.py", "engine/totals.py", "engine/drive.py", "engine/records.py",
                 "engine/lanes.py", "engine/kernel.py", "engine/drive_quality.py", "smoothing.py",
                 "units.py")  # fmt: skip
OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}

# numba's array functions probe SciPy's BLAS when they are imported (for one np.correlate helper):
# that imports SciPy's linalg and numpy.f2py and starts OpenBLAS's threads, 0.16 s of every
# `evsim run` on a machine with SciPy. The kernels use no linear algebra, so they are imported
# with SciPy's linalg hidden; SciPy imports as usual afterwards.
_HIDDEN_FROM_THE_PROBE = ("scipy.linalg", "scipy.linalg.cython_blas")


def _import_numba_arrays_without_blas_probe() -> None:
    if "numba.np.arraymath" in sys.modules or any(name in sys.modules for name in _HIDDEN_FROM_THE_PROBE):
        return
    for name in _HIDDEN_FROM_THE_PROBE:
        sys.modules[name] = None  # `import` of a module mapped to None raises ImportError
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        for name in _HIDDEN_FROM_THE_PROBE:
            del sys.modules[name]


def cached_in_evsim_cache(function):
    """``numba.njit(**OPTIONS)``, its cache in evsim's folder for this model source
    (:func:`kernel_cache_dir`): numba reads the folder when the decorator sets up the cache."""
    _import_numba_arrays_without_blas_probe()
    import numba

    previous, numba.config.CACHE_DIR = numba.config.CACHE_DIR, str(kernel_cache_dir())
    try:
        return numba.njit(**OPTIONS)(function)
    finally:
        numba.config.CACHE_DIR = previous


@functools.cache  # read once a process: the note before compiling and the kernel's import both ask
def model_source_hash() -> str:
    """:func:`source_hash` of the model's source files (MODEL_SOURCES)."""
    return source_hash(MODEL_SOURCES)


def source_hash(entries) -> str:
    """SHA-256 (first 16 hex digits) of the package's source files ``entries`` (files, or folders
    and every .py below them), each with its path in the package."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for entry in entries:
        path = root / entry
        for file in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            digest.update(str(file.relative_to(root)).encode() + b"\0" + file.read_bytes())
    return digest.hexdigest()[:16]


def kernel_cache_dir() -> Path:
    """``$EVSIM_CACHE_DIR`` (or ``$XDG_CACHE_HOME/evsim``, ``~/.cache/evsim``) / numba / hash."""
    base = os.environ.get("EVSIM_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "evsim"
    )
    return Path(base) / "numba" / model_source_hash()


@contextlib.contextmanager
def note_before_compiling(say: Callable[[], None]) -> Iterator[None]:
    """Within the context, ``say()`` once, just before numba first compiles anything: numba
    broadcasts its ``numba:compile`` event only for what is not in its cache (numba's event API),
    so a kernel loaded from the cache says nothing, and every path that compiles (a run, a sweep,
    the J2951 rating, a kind's first use) says it before it starts."""
    from numba.core import event

    lock, said = threading.Lock(), [False]  # the kernels may compile in the threads that share out a sweep

    class _Note(event.Listener):
        def on_start(self, _event) -> None:
            with lock:
                first, said[0] = not said[0], True
            if first:
                say()

        def on_end(self, _event) -> None:
            pass

    listener = _Note()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
