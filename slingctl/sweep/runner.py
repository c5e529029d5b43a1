"""Run a sweep: parameter sets in chunks on an executor, rows streamed to a CSV file."""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import math
from contextlib import nullcontext
from pathlib import Path
from typing import Mapping, Sequence

from .. import provenance
from ..errors import SlingctlError
from ..locate import fmu_path
from ..parameters import resolve, settable
from ..readout import RISE_SAMPLES
from ..serialization import jsonable
from ..simulator import INTERFACES, time_grid
from .evaluate import OUTPUT_INTERVAL, LaunchSettings, columns
from .executors import as_executor, local_executor, worker_count
from .results import SweepResult
from .store import ResultFile, format_row
from .worker import Chunk, cached_launcher, run_chunk

#: Most launches in one chunk (about 0.1 s of work at the reference parameters).
MAX_CHUNK = 50
#: Fewest chunks a sweep is cut into when it has that many sets (so every worker gets some).
MIN_CHUNKS = 16
#: What a sweep's metrics settle at (slingctl.sweep.evaluate), as its sidecar records it.
FINAL_VALUE = "the rest point, y = 0 m"


def metric_convention(fmu: Path, interface: str) -> str:
    """How the workers will read the launches: "events" through the batch library, where it
    runs this FMU, else "interpolated" on the output grid (see :mod:`slingctl.sweep.worker`)."""
    return "events" if cached_launcher(str(fmu), interface) is not None else "interpolated"


def chunk_size_for(launches: int) -> int:
    """Default chunk size: at most :data:`MAX_CHUNK`, at least :data:`MIN_CHUNKS` chunks."""
    return max(1, min(MAX_CHUNK, math.ceil(launches / MIN_CHUNKS)))


def _input_names(sets: Sequence[Mapping]) -> list[str]:
    names: dict[str, None] = {}
    for parameters in sets:
        names.update(dict.fromkeys(parameters))
    return list(names)


def _settings(fmu: Path, base, stop_time: float, output_interval: float,
              rise_samples: int) -> LaunchSettings:
    """The checked launch settings; `base` is a preset name or a mapping of values."""
    preset, overrides = (base, {}) if isinstance(base, str) else ("sim1", dict(base))
    resolve(fmu, preset, overrides)  # a bad base is a mistake of the whole sweep: fail now
    time_grid(stop_time, output_interval)  # checks the horizon and grid
    if rise_samples < 0:
        raise SlingctlError(f"rise_samples must be 0 (no refinement) or more, not {rise_samples}")
    return LaunchSettings(preset, overrides, stop_time, output_interval, rise_samples)


def _check_names(fmu: Path, names: Sequence[str]) -> None:
    known = settable(fmu)
    unknown = [name for name in names if name not in known]
    if unknown:
        raise SlingctlError(f"unknown parameter{'s' if len(unknown) > 1 else ''} in the "
                            f"parameter sets: {', '.join(unknown)} (`slingctl params` lists them)")


def _check_resumed(store: ResultFile, sets: Sequence[Mapping], names: Sequence[str]) -> None:
    """Fail if the rows already in the file were not made from these parameter sets."""
    for index, cells in store.done.items():
        if index >= len(sets) or cells[1:1 + len(names)] != format_row(
                [sets[index].get(name) for name in names]):
            raise SlingctlError(f"{store.path} holds another sweep: its row {index} does not "
                                "match this sweep's parameter set (use another output file, "
                                "or --overwrite)")


def sets_digest(sets: Sequence[Mapping]) -> dict:
    """The parameter sets in a sidecar: how many, and a SHA-256 of their exact values."""
    text = json.dumps(jsonable(list(sets)), allow_nan=False, separators=(",", ":"))
    return {"count": len(sets), "sha256": hashlib.sha256(text.encode()).hexdigest()}


def _record(fmu: Path, interface: str, base, settings: LaunchSettings, sets, names,
            extra: Mapping | None) -> dict:
    """The sidecar of a sweep: what `run_sweep` knows, then what the caller adds (`extra`)."""
    items = {"preset": base if isinstance(base, str) else None, "set": [],
             "base_values": dict(settings.overrides), "design": None,
             "parameter_sets": sets_digest(sets), "stop_time_s": settings.stop_time,
             "output_interval_s": settings.output_interval,
             "rise_samples": settings.rise_samples, "metric_convention": metric_convention(fmu, interface),
             "final_value": FINAL_VALUE, **(extra or {})}
    return provenance.record("slingctl sweep", fmu, interface, columns(names), **items)


def _executor(executor, workers: int | None, launches: int):
    """A context giving the executor to use: `executor`, or a new local one (a pool, or this
    process for a small sweep) shut down on exit."""
    return (local_executor(workers, launches) if executor is None
            else nullcontext(as_executor(executor)))


def _progress_bar(total: int, initial: int, enabled: bool):
    if not enabled:
        return nullcontext(None)
    try:
        from tqdm.auto import tqdm
    except ImportError:
        raise SlingctlError("the progress bar needs tqdm, a dependency of slingctl: "
                            "reinstall slingctl (or turn progress off)") from None
    return tqdm(total=total, initial=initial, unit="launch", desc="sweep", dynamic_ncols=True)


def _run_chunks(executor: cf.Executor, chunks: Sequence[Chunk], store: ResultFile,
                bar) -> None:
    """Submit every chunk; write each one's rows as it finishes; cancel the rest on any exit."""
    futures = [executor.submit(run_chunk, chunk) for chunk in chunks]
    try:
        for future in cf.as_completed(futures):
            rows = future.result()
            store.append(rows)
            if bar is not None:
                bar.update(len(rows))
    finally:
        for future in futures:
            future.cancel()


def run_sweep(parameter_sets: Sequence[Mapping], *, output, base: str | Mapping = "sim1",
              executor=None, workers: int | None = None, chunk_size: int | None = None,
              resume: bool = False, overwrite: bool = False, progress: bool = True,
              stop_time: float = 0.2, output_interval: float = OUTPUT_INTERVAL,
              rise_samples: int = RISE_SAMPLES, fmu=None, fmi_version: str = "2",
              interface: str = "cs", record: Mapping | None = None) -> SweepResult:
    """Launch every parameter set and write one row of metrics per set to a CSV file.

    Parameters
    ----------
    parameter_sets : sequence of mapping
        Parameter name to value, one mapping per launch (see :mod:`slingctl.sweep.design`).
        A set's position in the sequence is its ``index`` in the file.
    output : path-like
        The CSV file; rows are appended as chunks finish.
    base : str or mapping
        A preset name, or a mapping of values over the FMU defaults (e.g. from
        ``Simulator.resolve``), that every set starts from.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Where the chunks run (it is not shut down). Default: a new local process pool. Dask
        workers must see the FMU at the same absolute path as this process.
    workers : int, optional
        Processes of the default pool (default: every core, and a sweep of at most
        ``executors.INLINE_LAUNCHES`` sets runs in this process, without a pool).
    chunk_size : int, optional
        Launches per task (default :func:`chunk_size_for`).
    resume : bool
        Continue the sweep already in `output`: keep its rows, launch only the missing sets.
    overwrite : bool
        Replace an existing `output` (without `resume` or `overwrite`, an existing file is an
        error, so no finished work is lost by mistake).
    progress : bool
        Show a progress bar of launches on stderr (tqdm; in notebooks too).
    stop_time, output_interval : float
        Horizon and output grid in s (see :mod:`slingctl.sweep.evaluate` for the grid).
    rise_samples : int
        Rerun a launch on a finer grid when its rise time spans fewer intervals; 0 never does.
    fmu, fmi_version, interface
        The FMU to run, as for :class:`slingctl.Simulator`.
    record : mapping, optional
        More items for the sidecar ``<output>.json`` (the CLI adds its preset, ``--set`` list
        and design options); the sidecar always holds the slingctl version, the FMU's
        identity, the base values, a digest of the parameter sets, the horizon, grid and metric
        convention. A resume whose sidecar would differ is refused.

    Returns
    -------
    SweepResult
        The file and counts; ``.to_dataframe()`` reads the rows.

    Raises
    ------
    SlingctlError
        For a mistake of the whole sweep (no sets, an unknown parameter name, a bad base,
        stop time or grid, an existing output file, a resume of a file made otherwise). A new
        file that fails before its first row is removed, with its sidecar. A set whose values are out of range or
        whose launch fails is not an error: its row has status "failed" and the message.
    KeyboardInterrupt
        On Ctrl-C, after the rows of every finished chunk are in the file.
    """
    sets = [dict(parameters) for parameters in parameter_sets]
    if not sets:
        raise SlingctlError("the sweep has no parameter sets")
    if chunk_size is not None and chunk_size < 1:
        raise SlingctlError(f"the chunk size must be at least 1, not {chunk_size}")
    if executor is None:
        worker_count(workers)  # a bad count fails before the output file is touched
    fmu = (Path(fmu) if fmu is not None else fmu_path(fmi_version)).resolve()
    names = _input_names(sets)
    _check_names(fmu, names)
    settings = _settings(fmu, base, stop_time, output_interval, rise_samples)
    if interface not in INTERFACES:
        raise SlingctlError(f"interface must be 'cs' or 'me', not {interface!r}")
    store = ResultFile.open(output, columns(names), resume=resume, overwrite=overwrite,
                            record=_record(fmu, interface, base, settings, sets, names, record))
    try:
        _check_resumed(store, sets, names)
        pending = [i for i in range(len(sets)) if i not in store.done]
        size = chunk_size or chunk_size_for(len(pending))
        chunks = [Chunk(str(fmu), interface, settings, tuple(names),
                        tuple((i, sets[i]) for i in pending[k:k + size]))
                  for k in range(0, len(pending), size)]
        if chunks:
            with _executor(executor, workers, len(pending)) as runner, \
                    _progress_bar(len(sets), len(store.done), progress) as bar:
                _run_chunks(runner, chunks, store, bar)
        rows = store.finish()
    except Exception:
        if store.created and store.appended == 0:
            store.discard()
        else:
            store.close()
        raise
    except BaseException:
        store.close()
        raise
    status = columns(names).index("status")
    return SweepResult(path=store.path, launches=len(sets),
                       failed=sum(row[status] == "failed" for row in rows),
                       reused=len(store.done))
