"""What runs in a worker process: a chunk of parameter sets through a cached Simulator.

Each worker thread loads the batch library (or, where it does not fit, the FMU) once and keeps
it for every later chunk (neither is picklable or shared between threads); a chunk is a plain, picklable
:class:`Chunk`, and its result a list of rows of text cells, so any ``concurrent.futures`` executor
(a local process pool, Dask) can run it.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
from dataclasses import dataclass

from ..errors import SlingctlError
from ..simulator import Simulator, remove_extractions
from .evaluate import LaunchSettings, evaluate, evaluate_batch, row_values
from .store import format_row

_local = threading.local()


@dataclass(frozen=True)
class Chunk:
    """A batch of parameter sets for one worker.

    Attributes
    ----------
    fmu : str
        Absolute path of the FMU (a worker must see it at that path).
    interface : str
        ``"cs"`` or ``"me"``.
    settings : LaunchSettings
        What every launch shares.
    names : tuple of str
        The sweep's parameter columns.
    items : tuple of (int, dict)
        The sets to launch, each with its index in the sweep.
    """

    fmu: str
    interface: str
    settings: LaunchSettings
    names: tuple
    items: tuple


def _cached(kind: str, fmu: str, interface: str, make):
    """This thread's `kind` object for `fmu`, made on first use and again if the file changes."""
    stat = os.stat(fmu)
    key = (fmu, stat.st_mtime_ns, stat.st_size, interface)
    cache = _local.__dict__.setdefault(kind, {})
    if cache.get("key") != key:
        if hasattr(cache.get("value"), "close"):
            cache["value"].close()
        cache["value"], cache["key"] = make(), key
    return cache["value"]


def cached_simulator(fmu: str, interface: str) -> Simulator:
    """This thread's Simulator of `fmu`, loaded on first use and again if the file changes."""
    return _cached("simulator", fmu, interface, lambda: Simulator(fmu=fmu, interface=interface))


def cached_launcher(fmu: str, interface: str):
    """This thread's batch launcher for `fmu`, or None where launches go through the FMU (Model
    Exchange, no batch library for this platform, or an FMU it was not built from)."""
    def make():
        from ..batch import BatchLauncher
        try:
            return BatchLauncher(fmu) if interface == "cs" else None
        except SlingctlError:
            return None
    return _cached("launcher", fmu, interface, make)


def run_chunk(chunk: Chunk) -> list[list[str]]:
    """Launch every set of `chunk`; returns each one's row of CSV cells, in order.

    The cells are formatted here, in the worker, so the sweep's process only writes them.
    """
    launcher = cached_launcher(chunk.fmu, chunk.interface)
    if launcher is not None:
        results = evaluate_batch(launcher, chunk.settings, [p for _, p in chunk.items])
    else:
        sim = cached_simulator(chunk.fmu, chunk.interface)
        results = [evaluate(sim, chunk.settings, parameters) for _, parameters in chunk.items]
    return [format_row(row_values(index, parameters, chunk.names, result))
            for (index, parameters), result in zip(chunk.items, results)]


def run_block(fmu: str, settings: LaunchSettings, names: tuple, rows, outputs: tuple):
    """Launch one block of a study: `rows` (a float array, one column per name of `names`) on
    top of the settings' preset and overrides, in one call of the batch library; each launch is
    read as its own values say (:mod:`slingctl.readout`).

    Returns
    -------
    ndarray
        One row per launch, one column per metric of `outputs` (as
        :meth:`slingctl.batch.BatchLauncher.metric_arrays` names them); NaN where the metric
        does not exist or the launch failed.
    """
    import numpy as np

    from ..parameters import resolve
    launcher = cached_launcher(fmu, "cs")
    if launcher is None:
        raise SlingctlError(f"{fmu}: a study needs slingctl's batch library for this FMU "
                            "(build it with `python build_fmu.py`)")
    base = resolve(launcher.fmu, settings.preset, settings.overrides)
    extra = [name for name in base if name not in names]
    matrix = np.column_stack([np.asarray(rows, dtype=float)]
                             + [np.full(len(rows), float(base[name])) for name in extra])
    columns = list(names) + extra
    numbers, _ = launcher.launch(columns, matrix, stop_time=settings.stop_time)
    arrays = launcher.metric_arrays(numbers, launcher.readouts(columns, matrix))
    return np.column_stack([arrays[name] for name in outputs])


def _exit_with(sentinel: int) -> None:
    multiprocessing.connection.wait([sentinel])
    remove_extractions()
    os._exit(1)


def init_pool_process() -> None:
    """Initializer of a local pool's worker processes.

    Ctrl-C is left to the sweep's process (which saves finished chunks and cancels the rest),
    and a worker exits as soon as the sweep's process is gone, so a killed sweep leaves no
    processes behind.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent.sentinel,), daemon=True).start()
