"""The ``dask`` executor: an experiment's runs on a Dask ``distributed`` cluster (extra ``dask``).

* **Cluster.** Without a scheduler address, a ``LocalCluster`` of ``workers`` single-threaded
  worker processes (each under a nanny that restarts it if it dies) is started for the sweep
  and closed after it; with ``--scheduler ADDRESS`` (``tcp://host:8786``) the runs go to an
  existing cluster, whose workers must run the same sharedtable code (checked first: a run's
  identity includes the code's fingerprint).
* **Results.** Each run is one task, keyed by its ``run_id``; its row comes back to this
  process, which saves it in the results folder (the workers need no shared filesystem). At
  most ``WINDOW_PER_THREAD`` tasks per worker thread are in flight, so a sweep of 10^5 runs
  does not hold 10^5 futures at once.
* **No loss.** When a worker dies, the scheduler re-runs the tasks it held (finished or not)
  on the other workers; a run is a pure function of its seed, so the row is the same. Rows
  already received are saved by the runner as usual; an interrupted sweep resumes from them.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator

from sharedtable.errors import SharedTableError
from sharedtable.experiments.executors import RunFn
from sharedtable.experiments.spec import Run

WINDOW_PER_THREAD = 8  # tasks in flight per worker thread
CONNECT_TIMEOUT_S = 30.0  # [s] to reach an existing scheduler


def _stamp() -> dict:
    from sharedtable.provenance import version_stamp

    return version_stamp()


class DaskExecutor:
    """Runs on a Dask cluster (see the module docstring).

    Args:
        workers: worker processes of the local cluster (ignored with ``scheduler``).
        scheduler: address of an existing scheduler, or None for a local cluster.
    """

    def __init__(self, workers: int, scheduler: str | None = None) -> None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise SharedTableError(
                "--executor dask needs the extra 'dask': pip install 'sharedtable[dask]'"
            ) from None
        self.scheduler = scheduler
        self.workers = max(1, workers)

    def _client(self):
        from distributed import Client, LocalCluster

        if self.scheduler is None:
            cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            return Client(cluster), cluster
        try:
            client = Client(self.scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise SharedTableError(
                f"cannot reach the Dask scheduler {self.scheduler}: {exc}"
            ) from None
        return client, None

    def execute(self, fn: RunFn, runs: list[Run], name: str) -> Iterator[dict]:
        from distributed import as_completed

        if not runs:
            return
        client, cluster = self._client()
        try:
            stamps = client.run(_stamp)
            mine = _stamp()
            other = {w: s for w, s in stamps.items() if s != mine}
            if other:
                worker, stamp = next(iter(other.items()))
                raise SharedTableError(
                    f"Dask worker {worker} runs sharedtable {stamp['version']} code "
                    f"{stamp['code']}, this process {mine['version']} code {mine['code']}: "
                    "install the same code on every worker"
                )
            threads = sum(client.nthreads().values()) or 1
            self.workers = len(stamps)
            todo = iter(runs)
            window = as_completed(with_results=True)

            def submit(n: int) -> None:
                for run in todo:
                    window.add(client.submit(fn, run, name, key=f"run-{run.run_id}", pure=False))
                    n -= 1
                    if n == 0:
                        return

            submit(WINDOW_PER_THREAD * threads)
            for future, row in window:
                future.release()
                yield row
                submit(1)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
