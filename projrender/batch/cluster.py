"""Rendering on a dask.distributed cluster, through its concurrent.futures
executor: a scheduler's address, or a LocalCluster of worker processes
(``pip install "projrender[dask]"``)."""

from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, Future, wait

from ..errors import ConfigError
from ..pipeline.jobs import Job
from .processes import JobSpec, render_task


def _collect(futures: list[Future], finished) -> int:
    peak = 0
    remaining = set(futures)
    while remaining:
        done, remaining = wait(remaining, return_when=FIRST_COMPLETED)
        for f in done:
            record, rss = f.result()
            peak = max(peak, rss)
            finished(record)
    return peak


def run_dask(job: Job, todo: list[int], scheduler: str | None, workers: int, threads: int | None,
              finished) -> int:
    """On a dask.distributed cluster through its concurrent.futures executor:
    the scheduler at ``scheduler``, or a LocalCluster of ``workers`` processes;
    ``threads`` tracing threads per process (None: each worker's cores)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("executor dask needs dask.distributed: pip install 'projrender[dask]'") from None
    if not todo:
        return 0
    cluster = None
    spec = JobSpec.of(job, threads)
    if scheduler:
        try:
            client = Client(scheduler)
        except OSError as exc:
            raise OSError(f"scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        shipped = client.scatter(spec, broadcast=True)  # the config and geometry go to each worker once
        pool = client.get_executor(pure=False)
        return _collect([pool.submit(render_task, shipped, k) for k in todo], finished)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
