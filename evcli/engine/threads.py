"""How many threads evsim's compiled loops share their work out to: one a core by default; a
Dask worker sets its own number (``studies.dispatch``), so that the workers of one machine do
not each start a thread a core."""

from __future__ import annotations

import os

_threads: int | None = None


def thread_count() -> int:
    """Threads a compiled drive or rating spreads over: as set, else one a core."""
    return _threads or os.cpu_count() or 1


def set_thread_count(count: int | None) -> None:
    """Spread over ``count`` threads from now on in this process (None: one a core)."""
    global _threads
    _threads = None if count is None else max(int(count), 1)
