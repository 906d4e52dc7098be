"""How evsim's processes take Ctrl-C and SIGTERM: the main process unwinds (KeyboardInterrupt:
staging folders are removed on the way out, and the CLI says what was written); a process it
forked (a batch's workers) leaves the interrupt to it, ignoring Ctrl-C and
ending quietly at SIGTERM.

The console script (``evcli.main``) installs this from its first line (:func:`install`). Around
a fork and around the two renames that put a result in place, the interrupts are held
(:func:`held`): a signal then waits until the block is done, instead of landing in a fork hook
(where Python would print and drop the KeyboardInterrupt) or between the renames.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager

INTERRUPTS = (signal.SIGINT, signal.SIGTERM)
_main_pid = os.getpid()


def interrupted(signum, frame) -> None:
    """The handler of both signals. In the main process: KeyboardInterrupt (a second SIGTERM is
    ignored while the first unwinds). In a forked worker, should the signal come before
    :func:`worker_signals` has run: Ctrl-C ignored, SIGTERM's default action (a quiet end)."""
    if os.getpid() != _main_pid:
        if signum == signal.SIGTERM:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
        return
    if signum == signal.SIGTERM:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise KeyboardInterrupt


def worker_signals() -> None:
    """A worker's signals: Ctrl-C is the main process's to handle, SIGTERM ends the worker."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def install() -> None:
    """The main process's handlers, and a worker's signals in every process forked from it
    (once a process: the console script and the CLI both ask)."""
    global _main_pid
    if signal.getsignal(signal.SIGTERM) is interrupted:
        return
    _main_pid = os.getpid()
    for signum in INTERRUPTS:
        signal.signal(signum, interrupted)
    os.register_at_fork(after_in_child=_worker_start)


def _worker_start() -> None:
    worker_signals()
    signal.pthread_sigmask(signal.SIG_UNBLOCK, INTERRUPTS)  # held over the fork (see held)


def ignore() -> None:
    """From now on, ignore both signals (the process is on its way out with its result)."""
    for signum in INTERRUPTS:
        signal.signal(signum, signal.SIG_IGN)


@contextmanager
def held() -> Iterator[None]:
    """Ctrl-C and SIGTERM wait until the block is done (in this thread; elsewhere, or where the
    OS has no signal masks, the block runs as it is)."""
    try:
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, INTERRUPTS)
    except (AttributeError, OSError, ValueError):
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
