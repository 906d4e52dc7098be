"""evsim's own errors, every module's, here. Each maps to an exit code; the CLI prints the message as one line.

Exit codes follow ruff: 0 all fine, 1 a run finished but a check failed, 2 bad input or options;
3 is the CLI's own for an exception that is not one of these (a bug), and 130 an interrupt.
"""


class EvsimError(Exception):
    """Base of every error evsim reports to the user (exit code 2, no traceback)."""

    exit_code = 2


class ConfigError(EvsimError):
    """A vehicle spec that cannot be read or does not validate."""


class CycleError(EvsimError):
    """A drive cycle that cannot be found, read or validated."""


class OutputError(EvsimError):
    """An output folder that cannot be written or would overwrite something unexpected."""


class SimulationError(EvsimError):
    """A simulation that cannot be set up (e.g. a batch with mixed time steps)."""


class SpecProblems(ConfigError):
    """A config with one or more problems: the message is the first (and how many more), and
    ``problems`` holds every one, a line each (``evsim validate`` prints them all)."""

    def __init__(self, problems: list[str]):
        more = f" (and {len(problems) - 1} more problem{'s' if len(problems) > 2 else ''})" if len(problems) > 1 else ""
        super().__init__(problems[0] + more)
        self.problems = problems


class SweepError(EvsimError):
    """A sweep that cannot be set up (bad --vary, bad sweep file)."""


class DiffInputError(EvsimError):
    """A diff input that is not evsim results, or results that cannot be compared."""


class ClusterError(EvsimError):
    """A Dask cluster that cannot be reached or used (or dask.distributed not installed)."""
