"""Where a study's parts run: in this process, one after another (:class:`InProcess`, the
``local`` executor), or on a Dask cluster (:class:`DaskCluster`: an existing scheduler by its
address, or a ``LocalCluster`` sized to this machine). Either way the results come back in the
order of the tasks, whatever order the workers finish them in, so what is written from them is
the same, byte for byte.

A task is a plain function of picklable arguments (``sweep.simulate_part``, ``batch.run_group``).
On a cluster the part of the arguments every task shares (a sweep's plan) is sent to every
worker once; each worker process loads (or compiles) the kernels once, at its first task, and
keeps them; a worker that dies has its tasks run again elsewhere (the scheduler's own
rescheduling, and RETRIES more for a task that fails). See docs/cluster.md.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

from evcli.errors import ClusterError

CONNECT_TIMEOUT_S = 10.0  # how long to wait for a scheduler given by its address, handshake included
WORKERS_TIMEOUT_S = 120.0  # how long to wait for a cluster's first worker (a queued job may take a while)
RETRIES = 2  # runs more of a task that raised on a worker (a worker that died is the scheduler's)
AHEAD_PER_THREAD = 2  # tasks in flight per worker thread, beyond the one whose result is awaited
DASK_INSTALL_HINT = "pip install -e '.[dask]' (dask.distributed)"
# where a study runs: an engine by its name (compiled, numpy: this process) or dask; "local" is an
# older name of compiled, still accepted
STUDY_EXECUTORS = ("compiled", "numpy", "dask", "local")
WORKERS_PER_CORE = 4  # a local cluster's worker is a process of ~300 MB: more than a few a core only contend


def max_local_workers() -> int:
    """The most workers a local cluster may start: WORKERS_PER_CORE a core of this machine."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def check_workers(workers) -> None:
    """``workers`` (a local cluster's size, or None for one a core) is a whole number from 1 to
    :func:`max_local_workers`; the command line and the Python API both ask this."""
    if workers is None:
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= max_local_workers():
        raise ClusterError(
            f"--workers {workers!r}: expected a whole number from 1 to {max_local_workers()} "
            f"({WORKERS_PER_CORE} a core of this machine's {os.cpu_count() or 1})"
        )


def scheduler_address(address) -> str:
    """A Dask scheduler's address as evsim connects to it: ``tcp://HOST:PORT`` (or ``HOST:PORT``).
    Other protocols are refused before anything connects: tls:// needs certificates evsim does not
    take, and ucx://, inproc:// and ws:// are not for a scheduler on another machine."""
    from urllib.parse import urlsplit

    text = address if isinstance(address, str) else ""
    full = text if "://" in text else f"tcp://{text}"
    try:
        parts = urlsplit(full)
        port = parts.port
    except ValueError:
        parts, port = None, None
    if parts is None or parts.scheme != "tcp" or not parts.hostname or port is None or parts.path not in ("", "/"):
        shown = repr(address) if not isinstance(address, str) or not address else address
        raise ClusterError(f"--scheduler {shown}: expected a Dask scheduler's address, tcp://HOST:PORT")
    return full.rstrip("/")


@contextmanager
def dispatch_for(executor: str, scheduler: str | None = None, workers: int | None = None):
    """(the engine's executor, where the study's tasks run) for ``executor`` (STUDY_EXECUTORS),
    a Dask ``scheduler`` address and a local cluster's ``workers``: a context, the cluster let go
    at its end."""
    if executor not in STUDY_EXECUTORS:
        raise ClusterError(f"--executor {executor}: expected one of {', '.join(STUDY_EXECUTORS)}")
    if executor != "dask":
        for option, value in (("--scheduler", scheduler), ("--workers", workers)):
            if value is not None:
                raise ClusterError(f"{option} {value}: is for --executor dask (got --executor {executor})")
        with InProcess() as here:
            yield ("compiled" if executor == "local" else executor), here
        return
    if scheduler is not None and workers is not None:
        raise ClusterError(f"--workers {workers}: sizes the local cluster; a --scheduler's cluster has its own")
    check_workers(workers)
    if scheduler is not None:
        scheduler = scheduler_address(scheduler)
    with DaskCluster(scheduler, workers) as cluster:
        yield "compiled", cluster


class InProcess:
    """The tasks in this process, one after another, each when its result is asked for (a
    context manager too, like :class:`DaskCluster`, with nothing to set up)."""

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc_info) -> None:
        pass

    def ordered(self, function: Callable, tasks: Sequence[tuple], shared=None, options: tuple = ()) -> Iterator:
        """``function(shared, *task, *options)`` for each task, in order."""
        for task in tasks:
            yield function(shared, *task, *options)


class DaskCluster:
    """The tasks on a Dask cluster: ``scheduler`` an address (``tcp://host:8786``), or None for a
    ``LocalCluster`` of ``workers`` processes (default one a core), a thread each. Use as a
    context manager: it connects (or starts the local cluster) on entry and lets go on exit."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        self.scheduler = scheduler
        self.workers = workers
        self._client = None
        self._cluster = None
        self._quiet = contextlib.ExitStack()

    def __enter__(self) -> DaskCluster:
        try:
            import distributed
        except ImportError:
            raise ClusterError(
                f"--executor dask needs dask.distributed, which is not installed: {DASK_INSTALL_HINT}"
            ) from None
        if os.environ.get("EVSIM_DEBUG") != "1":  # Dask's own logging (heartbeats, lost workers) only when asked
            self._quiet.enter_context(_quiet_dask())
        try:
            self._connect(distributed)
            self._check_workers()
            from evcli.studies.dask_worker import EvsimWorker

            self._client.register_plugin(EvsimWorker(), name="evsim")
        except BaseException:
            self.close()
            raise
        return self

    def _connect(self, distributed) -> None:
        """A client of the scheduler at the address given (probed first), or of a new local cluster."""
        if self.scheduler is not None:
            _probe(distributed, self.scheduler)
            try:
                self._client = distributed.Client(self.scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
            except Exception as exc:
                raise ClusterError(
                    f"--scheduler {self.scheduler}: no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s "
                    f"({type(exc).__name__}: {_first_line(exc)})"
                ) from None
            return
        try:
            self._cluster = distributed.LocalCluster(
                n_workers=self.workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                silence_logs=logging.ERROR,
            )
            self._client = distributed.Client(self._cluster, set_as_default=False)
        except Exception as exc:
            raise ClusterError(f"the local Dask cluster did not start ({_first_line(exc)})") from None

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """Let go of the cluster (and stop the local one), cancelling what is still running."""
        client, cluster, self._client, self._cluster = self._client, self._cluster, None, None
        # on the way out of an interrupt or a lost cluster a close may fail too: what is being
        # unwound is what the user is told, not the close's own trouble
        with contextlib.suppress(Exception):
            if client is not None:
                client.close(timeout=CONNECT_TIMEOUT_S)
        with contextlib.suppress(Exception):
            if cluster is not None:
                cluster.close(timeout=CONNECT_TIMEOUT_S)
        self._quiet.close()

    @property
    def client(self):
        return self._client

    def _check_workers(self) -> None:
        """The cluster has a worker (within WORKERS_TIMEOUT_S), and every worker runs the evsim
        this process runs (the same source), or none is used."""
        try:
            self._client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
        except (TimeoutError, OSError):
            raise ClusterError(f"{self._where()}: no worker joined within {WORKERS_TIMEOUT_S:g} s") from None
        here = evsim_source_hash()
        try:
            hashes = self._client.run(_worker_source_hash)
        except Exception as exc:  # a worker without evsim cannot even unpickle the call
            raise ClusterError(f"{self._where()}: a worker cannot run evsim ({_first_line(exc)})") from None
        for address, theirs in sorted(hashes.items()):
            if theirs != here:
                raise ClusterError(
                    f"{self._where()}: worker {address} runs another evsim (source {theirs}, here {here}); "
                    "install the same evsim on every worker"
                )

    def _where(self) -> str:
        return f"--scheduler {self.scheduler}" if self.scheduler else "the local Dask cluster"

    def thread_total(self) -> int:
        return max(sum(self._client.nthreads().values()), 1)

    def ordered(self, function: Callable, tasks: Sequence[tuple], shared=None, options: tuple = ()) -> Iterator:
        """``function(shared, *task, *options)`` for each task on the cluster: at most
        AHEAD_PER_THREAD tasks a worker thread in flight past the one awaited, each result
        yielded in the order of the tasks."""
        client = self._client
        [shared_future] = client.scatter([shared], broadcast=True, hash=False)
        ahead = AHEAD_PER_THREAD * self.thread_total()
        futures: dict[int, object] = {}
        submitted = 0
        try:
            for index in range(len(tasks)):
                while submitted < len(tasks) and submitted <= index + ahead:
                    futures[submitted] = client.submit(
                        function, shared_future, *tasks[submitted], *options, retries=RETRIES, pure=False
                    )
                    submitted += 1
                yield futures.pop(index).result()
        finally:  # what is left in flight is not wanted (an interrupt, a failed part); the
            # client may be closed already when this runs, and then has nothing to cancel
            with contextlib.suppress(Exception):
                for future in futures.values():
                    future.cancel()
                shared_future.release()


def _probe(distributed, address: str) -> None:
    """Connect to ``address`` and shake hands as a Dask client, all within CONNECT_TIMEOUT_S, then
    let go: the client's own timeout bounds the TCP connect only, and whatever else answers there
    (a web server waiting for a request line, a proxy's HTTP 400 read as a frame length) would
    hang it or fail in its own ways. Every failure is one ClusterError."""
    import asyncio

    async def attempt() -> None:
        client = distributed.Client(address, asynchronous=True, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        try:
            await asyncio.wait_for(client, CONNECT_TIMEOUT_S)
        finally:
            with contextlib.suppress(BaseException):
                await asyncio.wait_for(client.close(), CONNECT_TIMEOUT_S)

    try:
        asyncio.run(attempt())
    except (TimeoutError, OSError):
        waited = f"no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s"
        raise ClusterError(f"--scheduler {address}: {waited}") from None
    except Exception as exc:  # something answered, not as a Dask scheduler (MemoryError: a frame length of text)
        raise ClusterError(
            f"--scheduler {address}: what answered there is not a Dask scheduler ({type(exc).__name__})"
        ) from None


@contextmanager
def _quiet_dask():
    """Dask's own loggers at ERROR and above only, while a connection is tried: its warnings of a
    failed handshake are what the one line evsim prints says."""
    names = ("distributed", "distributed.comm", "distributed.client", "distributed.core")
    loggers = [logging.getLogger(name) for name in names]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def evsim_source_hash() -> str:
    """The hash of every source file of the evcli package (``kernel_cache.source_hash``): two
    processes with the same hash give the same numbers."""
    from evcli.engine.kernel_cache import source_hash

    return source_hash(("",))


def _worker_source_hash() -> str:
    """:func:`evsim_source_hash` as a worker computes it (sent by name: the worker's own code)."""
    return evsim_source_hash()


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
