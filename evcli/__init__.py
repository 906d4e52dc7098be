"""evsim: energy use of a battery-electric vehicle over a drive cycle, backward and forward.

The Python API (``load_spec``, ``load_cycle``, ``load_drive``, ``import_track``, ``simulate``,
``label``, ``range_test``, ``fit``, ``sweep``, ``read_sweep``, ``Result``) lives in
:mod:`evcli.api`; its names are importable from here, and are loaded on first use so that
``import evcli`` (and the command line's start-up) stays cheap.
"""

__version__ = "0.1.0"

_API = (
    "Result",
    "config_path",
    "fit",
    "import_track",
    "label",
    "load_cycle",
    "load_drive",
    "load_spec",
    "range_test",
    "read_sweep",
    "simulate",
    "sweep",
)
__all__ = ["EvsimError", *_API, "__version__"]


def main() -> None:
    """The ``evsim`` console script: the interrupts taken over first, then the CLI (whose
    imports take a few tenths of a second: Ctrl-C or SIGTERM meanwhile is one line, exit 130)."""
    import sys

    from evcli import interrupts

    try:
        interrupts.install()
        from evcli.cli import main as cli_main
    except KeyboardInterrupt:
        print("evsim: interrupted; no results were written", file=sys.stderr)
        sys.exit(130)
    cli_main()


def __getattr__(name: str):
    if name in _API:
        from evcli import api

        return getattr(api, name)
    if name == "EvsimError":
        from evcli.errors import EvsimError

        return EvsimError
    raise AttributeError(f"module 'evcli' has no attribute {name!r}")
