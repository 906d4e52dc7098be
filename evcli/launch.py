"""The ``evsim`` console script: forks the figure-drawing process first, then imports the CLI.

`evsim run` draws its figures in a forked process that has imported matplotlib (0.6 s). Forked
here, before the CLI's own imports (another 0.6 s), the two imports run side by side on the two
cores instead of one after the other. Every other command starts as before.
"""

from __future__ import annotations

import os
import signal
import sys


def draws_figures(args: list[str]) -> bool:
    """Whether the command line ``args`` (program name excluded) is an `evsim run` with figures."""
    return bool(args) and args[0] == "run" and not {"--no-plots", "--help", "-h"} & set(args)


def terminated(signum, frame) -> None:
    """SIGTERM unwinds like Ctrl-C, from the first instant of evsim's own code; a second one is
    ignored while the first unwinds (the staging folder is being removed)."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise KeyboardInterrupt


# Every process the CLI forks (the drawing process, batch workers) takes a worker's signals from
# its first instant: Ctrl-C is the main process's to handle, and SIGTERM ends the worker quietly.
# The two signals are held over the fork, so that none reaches the child before it has them.
_INTERRUPTS = {signal.SIGINT, signal.SIGTERM}
_mask_before_fork: list[set] = []


def _hold_interrupts() -> None:
    _mask_before_fork.append(signal.pthread_sigmask(signal.SIG_BLOCK, _INTERRUPTS))


def _release_interrupts() -> None:
    signal.pthread_sigmask(signal.SIG_SETMASK, _mask_before_fork.pop())


def _worker_signals() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _release_interrupts()


def main() -> None:
    signal.signal(signal.SIGTERM, terminated)
    os.register_at_fork(before=_hold_interrupts, after_in_parent=_release_interrupts, after_in_child=_worker_signals)
    drawing = None
    try:
        from evcli import drawing

        if draws_figures(sys.argv[1:]):
            drawing.start_early()
        from evcli.cli import main as cli_main

        cli_main()
    except KeyboardInterrupt:  # during the imports; cli.main handles it from then on
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        print("evsim: interrupted; no results were written", file=sys.stderr)
        sys.exit(130)
    finally:
        if drawing is not None:
            drawing.discard_early()
