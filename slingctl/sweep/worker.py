"""What runs in a worker process: a chunk of parameter sets through a cached Simulator.

Each worker thread loads the FMU once and keeps its Simulator for every later chunk (a
Simulator is not picklable and not shared between threads); a chunk is a plain, picklable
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

from ..simulator import Simulator, remove_extractions
from .evaluate import LaunchSettings, evaluate, row_values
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


def cached_simulator(fmu: str, interface: str) -> Simulator:
    """This thread's Simulator of `fmu`, loaded on first use and again if the file changes."""
    stat = os.stat(fmu)
    key = (fmu, stat.st_mtime_ns, stat.st_size, interface)
    if getattr(_local, "key", None) != key:
        if getattr(_local, "simulator", None) is not None:
            _local.simulator.close()
        _local.simulator, _local.key = Simulator(fmu=fmu, interface=interface), key
    return _local.simulator


def run_chunk(chunk: Chunk) -> list[list[str]]:
    """Launch every set of `chunk`; returns each one's row of CSV cells, in order.

    The cells are formatted here, in the worker, so the sweep's process only writes them.
    """
    sim = cached_simulator(chunk.fmu, chunk.interface)
    return [format_row(row_values(index, parameters, chunk.names,
                                  evaluate(sim, chunk.settings, parameters)))
            for index, parameters in chunk.items]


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
