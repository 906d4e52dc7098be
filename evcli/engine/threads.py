"""How evsim's compiled loops share their work out to threads (they release the GIL): one a core
by default; a Dask worker sets its own number (``studies.dispatch``), so that the workers of one
machine do not each start a thread a core."""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

_threads: int | None = None


def thread_count() -> int:
    """Threads a compiled drive or rating spreads over: as set, else one a core."""
    return _threads or os.cpu_count() or 1


def set_thread_count(count: int | None) -> None:
    """Spread over ``count`` threads from now on in this process (None: one a core)."""
    global _threads
    _threads = None if count is None else max(int(count), 1)


def share_out(work: Callable[[int, int], None], count: int, unit: int = 1, alone_below: int = 1) -> None:
    """``work(first, last)`` over items 0 to ``count - 1``: in this thread for fewer than
    ``alone_below`` items (a thread's start is not worth it) or a single thread, else a share a
    thread, each share whole ``unit``s of items (the kernel's blocks)."""
    threads = thread_count()
    if count < alone_below or threads == 1:
        work(0, count)
        return
    share = -(-count // (threads * unit)) * unit
    with ThreadPoolExecutor(max_workers=threads) as pool:
        runs = [pool.submit(work, first, min(first + share, count)) for first in range(0, count, share)]
        for run in runs:
            run.result()
