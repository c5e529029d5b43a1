"""Where a sweep's chunks run: a local process pool, or a Dask cluster.

Both are ``concurrent.futures`` executors, so the sweep has one code path. Dask is optional
(``pip install 'slingctl[dask]'``) and imported only when asked for.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from contextlib import contextmanager
from typing import Iterator

from .. import poolserver
from ..errors import SlingctlError
from . import worker


def worker_count(workers: int | None) -> int:
    """`workers`, checked, or every core for None."""
    workers = (os.cpu_count() or 1) if workers is None else workers
    if workers < 1:
        raise SlingctlError(f"the number of workers must be at least 1, not {workers}")
    return workers


#: Sweeps of at most this many launches run in the sweep's own process: starting a pool of
#: worker processes (about a second) costs more than the launches (some 0.2 ms each).
INLINE_LAUNCHES = 1000


class InlineExecutor(cf.Executor):
    """Runs each submitted call at once, in this process (a sweep too small for a pool)."""

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            future.set_exception(exc)
        return future


def local_executor(workers: int | None = None, launches: int | None = None) -> cf.Executor:
    """Where a sweep of `launches` runs by default: :func:`process_pool` of `workers`, or, when
    no number of workers is asked for and the sweep is small (at most :data:`INLINE_LAUNCHES`),
    this process."""
    if workers is None and launches is not None and launches <= INLINE_LAUNCHES:
        return InlineExecutor()
    return process_pool(workers)


def process_pool(workers: int | None = None) -> cf.ProcessPoolExecutor:
    """A pool of `workers` fresh processes (default: every core), forked from
    :mod:`slingctl.poolserver`'s fork server where there is one.

    Parameters
    ----------
    workers : int, optional
        Number of processes.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    return cf.ProcessPoolExecutor(max_workers=worker_count(workers),
                                  initializer=worker.init_pool_process,
                                  mp_context=poolserver.context())


def as_executor(runner) -> cf.Executor:
    """`runner` as an executor: an Executor as is, a ``distributed.Client`` as its executor."""
    if isinstance(runner, cf.Executor):
        return runner
    if hasattr(runner, "get_executor"):
        return runner.get_executor(pure=False)
    raise SlingctlError(f"cannot run a sweep on {type(runner).__name__}: give a "
                        "concurrent.futures.Executor or a distributed.Client")


def _distributed():
    try:
        import distributed
    except ImportError:
        raise SlingctlError("running on Dask needs dask.distributed: "
                            "pip install 'slingctl[dask]'") from None
    return distributed


@contextmanager
def dask_client(scheduler: str | None = None, local_workers: int | None = None,
                timeout: float = 20.0) -> Iterator:
    """A ``distributed.Client`` of a running scheduler, or of a new local cluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler, e.g. ``tcp://10.0.0.5:8786``.
    local_workers : int, optional
        Instead, start a ``LocalCluster`` of this many single-threaded worker processes
        (closed on exit).
    timeout : float
        Seconds to wait for the scheduler.
    """
    distributed = _distributed()
    if (scheduler is None) == (local_workers is None):
        raise SlingctlError("give either a scheduler address or a number of local workers")
    if local_workers is not None:
        if local_workers < 1:
            raise SlingctlError(f"a local cluster needs at least 1 worker, not {local_workers}")
        with distributed.LocalCluster(n_workers=local_workers, threads_per_worker=1,
                                      processes=True, dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            yield client
        return
    try:
        client = distributed.Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SlingctlError(f"cannot reach the Dask scheduler at {scheduler}: "
                            f"{' '.join(str(exc).split())}") from None
    with client:
        yield client
