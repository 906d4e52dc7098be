"""The process that draws figures: forked early, matplotlib imported there while evsim simulates.

matplotlib costs 0.6 s to import and about 0.11 s of CPU a figure, and holds the GIL while it
draws, so threads would not help. A forked process imports it on the other core while the caller
simulates; when the jobs come it forks a helper, matplotlib already loaded, and the two draw half
each. This module imports nothing heavy, so that the console script (``evcli.launch``) can fork
that process before evsim's own imports (typer, pydantic, numpy: another 0.6 s).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from concurrent.futures import Future, ProcessPoolExecutor
from multiprocessing import get_context

from evcli import interrupts

_early: ProcessPoolExecutor | None = None  # forked by start_early, until drawing_pool takes it


def drawing_pool(import_matplotlib: bool = True) -> ProcessPoolExecutor | None:
    """A forked process that imports matplotlib (unless ``import_matplotlib`` is False: a sweep
    formats part of its sweep.csv there) while the caller simulates, or None where that cannot be
    done (one core, not Linux, inside a daemon process). The one :func:`start_early` forked, if
    any, is handed over first."""
    global _early
    if _early is not None and import_matplotlib:
        pool, _early = _early, None
        return pool
    if not sys.platform.startswith("linux") or (os.cpu_count() or 1) < 2 or multiprocessing.current_process().daemon:
        return None
    pool = ProcessPoolExecutor(
        max_workers=1, mp_context=get_context("fork"), initializer=_start_worker, initargs=(import_matplotlib,)
    )
    with interrupts.held():  # an interrupt waits for the fork
        pool.submit(int)  # a pool forks its worker at its first job: now, so that it imports meanwhile
    return pool


def start_early() -> None:
    """Fork the drawing process now, for a command that will draw figures (see ``evcli.launch``)."""
    global _early
    _early = drawing_pool()


def discard_early() -> None:
    """End an early drawing process that no command took (bad input, say): at once, rather than
    wait for its import to finish at exit."""
    global _early
    if _early is None:
        return
    pool, _early = _early, None
    for process in list(getattr(pool, "_processes", {}).values()):  # no public way before Python 3.14
        process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def draw_on_two_cores(jobs: list[tuple]) -> list[bytes]:
    """Draw ``jobs`` (function, *args) in this process and a forked helper (matplotlib already
    loaded), alternately; PNG bytes in job order."""
    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("fork")) as helper:
        theirs = [helper.submit(draw, job) for job in jobs[1::2]]
        mine = [draw(job) for job in jobs[0::2]]
        drawn = [None] * len(jobs)
        drawn[0::2], drawn[1::2] = mine, [future.result() for future in theirs]
    return drawn


def nth(drawn: Future, index: int) -> Future:
    """A Future of item ``index`` of ``drawn``'s list."""
    item: Future = Future()
    drawn.add_done_callback(
        lambda done: item.set_exception(done.exception()) if done.exception() else item.set_result(done.result()[index])
    )
    return item


def draw(job: tuple) -> bytes:
    """A figure's PNG bytes from its job: (drawing function, *its arguments)."""
    function, *args = job
    return function(*args)


def draw_each(jobs: list[tuple]) -> list[bytes]:
    """:func:`draw` of each job, in order, in this process."""
    return [draw(job) for job in jobs]


def _start_worker(import_matplotlib: bool) -> None:
    interrupts.worker_signals()
    if import_matplotlib:
        _import_matplotlib()


def _import_matplotlib() -> None:
    import matplotlib.backends.backend_agg
    import matplotlib.figure  # noqa: F401
