"""The process that a local pool's workers start from, and starting it early.

Worker processes are not forked from the sweep's own process, which may hold threads (a
progress bar, a Dask client) and a loaded FMU: they fork from a fork server that has imported
:data:`PRELOAD` once, or are spawned where there is no fork server. This module imports nothing
of slingctl, so the command line can start the server (:func:`start`) before it imports a
command: the server's imports then run on another core while the command's own run here.
"""

from __future__ import annotations

import multiprocessing

#: What the fork server imports: one BLAS/OpenMP thread per worker first (a worker is one of
#: as many processes as cores; idle BLAS threads spinning beside it take CPU from the others;
#: it is outside slingctl.sweep, whose package imports numpy), then the worker module.
PRELOAD = ["slingctl.worker_threads", "slingctl.sweep.worker"]


def context() -> multiprocessing.context.BaseContext:
    """The multiprocessing context of local pools: the fork server where there is one, else
    spawn."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    forkserver = multiprocessing.get_context("forkserver")
    forkserver.set_forkserver_preload(PRELOAD)
    return forkserver


def start() -> None:
    """Start the fork server now (a no-op where there is none or it runs already)."""
    if context().get_start_method() == "forkserver":
        from multiprocessing import forkserver
        forkserver.ensure_running()
