"""The ``evsim`` console script: forks the figure-drawing process first, then imports the CLI.

`evsim run` draws its figures in a forked process that has imported matplotlib (0.6 s). Forked
here, before the CLI's own imports (another 0.6 s), the two imports run side by side on the two
cores instead of one after the other. Every other command starts as before.
"""

from __future__ import annotations

import sys

from evcli import interrupts


def draws_figures(args: list[str]) -> bool:
    """Whether the command line ``args`` (program name excluded) is an `evsim run` with figures."""
    return bool(args) and args[0] == "run" and not {"--no-plots", "--help", "-h"} & set(args)


def main() -> None:
    drawing = None
    try:
        interrupts.install()  # SIGTERM unwinds like Ctrl-C from here on
        from evcli import drawing

        if draws_figures(sys.argv[1:]):
            drawing.start_early()
        from evcli.cli import main as cli_main

        cli_main()
    except KeyboardInterrupt:  # during the imports; cli.main handles it from then on
        print("evsim: interrupted; no results were written", file=sys.stderr)
        sys.exit(130)
    finally:
        if drawing is not None:
            drawing.discard_early()
