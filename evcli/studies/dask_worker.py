"""What every Dask worker that runs evsim's tasks is set up with (imported only with
dask.distributed, by ``studies.dispatch``)."""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

from evcli.engine.threads import set_thread_count


class EvsimWorker(WorkerPlugin):
    """Set up on every worker, those that join later too: evsim's compiled loops spread over the
    worker's own threads, not one a core (the machine's other workers have theirs)."""

    def setup(self, worker) -> None:
        set_thread_count(worker.state.nthreads)
