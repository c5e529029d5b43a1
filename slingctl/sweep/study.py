"""A Sobol study of up to millions of launches, streamed through any executor to disk.

The Saltelli sample (:mod:`slingctl.analysis.sobol`) is cut into blocks of plain arrays; a
block is one call of the batch library in a worker (:func:`slingctl.sweep.worker.run_block`)
and comes back as an array of metrics, written at its offset into ``outputs.npy`` (a memory
map) as soon as it arrives. At most a few blocks per worker are in flight, so the client holds
the sample, the map and those blocks whatever the number of launches: some 80 MB for 10^6.
The executor is a local process pool, or a Dask cluster (a ``LocalCluster`` or a remote
``dask-scheduler``, see the README): the same code runs on both.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from .. import __version__, provenance
from ..errors import SlingctlError, write_error
from ..fileio import new_folder, write_text
from ..progress import SILENT, Progress, advance
from ..seeds import check_seed
from ..serialization import write_json
from .evaluate import LaunchSettings
from .worker import run_block

#: The metrics a study records, in the columns of ``outputs.npy``.
OUTPUTS = ("rise_time", "peak", "peak_time", "overshoot", "settling_time_absolute",
           "settling_time_paper")
#: Metrics that do not exist for some launches (never reaches 90 %, never settles): capped at
#: the horizon for the variance decomposition, and their capped fraction reported.
CAPPED = ("rise_time", "settling_time_absolute", "settling_time_paper")
#: Units of the keys of ``study.json`` (see `slingctl.provenance.with_units`).
STUDY_UNITS = {"n": "1", "launches": "1", "factors": "", "preset": "", "stop_time_s": "s",
               "bootstrap_resamples": "1", "capped": "1", "capped_fraction": "1"}
#: Launches per block (about a second of work on one core).
BLOCK = 4096
#: Blocks in flight per worker.
IN_FLIGHT = 3
#: The files of a study's folder (the sidecar of the indices included).
STUDY_FILES = frozenset({"outputs.npy", "indices.csv", "indices.csv.json", "study.json"})
#: Bootstrap resamples of the confidence intervals: SALib holds about five arrays of
#: N x resamples values, so this bounds the analysis' memory (some 250 MB at N = 2^17).
RESAMPLES = 40


@dataclass(frozen=True)
class StudyResult:
    """A finished study.

    Attributes
    ----------
    folder : Path
        Where ``outputs.npy``, ``indices.csv`` and ``study.json`` are.
    launches, failed : int
        Launches run, and how many of them failed (their outputs are NaN).
    seconds : float
        Wall-clock seconds of the launches (sampling and analysis excluded).
    peak_rss : float
        Peak resident memory of this (the client's) process, bytes.
    indices : pandas.DataFrame
        ``output, factor, S1, S1_conf, ST, ST_conf, capped_fraction``.
    capped : dict
        Per output of :data:`CAPPED`, the fraction of launches whose metric does not exist
        (never reaches 90 %, never settles) and entered the indices capped at the horizon.
    """

    folder: Path
    launches: int
    failed: int
    seconds: float
    peak_rss: float
    indices: object
    capped: dict = field(default_factory=dict)

    @property
    def rate(self) -> float:
        """Launches per second."""
        return self.launches / self.seconds


def peak_rss() -> float:
    """Peak resident memory of this process so far, bytes (NaN where the OS does not say)."""
    try:
        import resource
    except ImportError:  # Windows
        return float("nan")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return float(peak) if sys.platform == "darwin" else peak * 1024.0  # macOS: bytes


def run_blocks(executor, fmu: str, settings: LaunchSettings, names: Sequence[str],
               points: np.ndarray, outputs: np.ndarray, block: int = BLOCK,
               workers: int = 2, bar=None) -> None:
    """Launch every row of `points` in blocks on `executor` (with `workers` workers), writing
    each block's metrics into `outputs` (an array or memory map of ``len(points)`` rows) as it
    arrives, and advancing `bar` (:meth:`slingctl.progress.Progress.bar`) by its launches."""
    window = IN_FLIGHT * max(1, workers)
    starts = iter(range(0, len(points), block))
    running: dict = {}

    def submit() -> bool:
        start = next(starts, None)
        if start is None:
            return False
        future = executor.submit(run_block, fmu, settings, tuple(names),
                                 points[start:start + block], OUTPUTS)
        running[future] = start
        return True

    while len(running) < window and submit():
        pass
    try:
        while running:
            done, _ = cf.wait(list(running), return_when=cf.FIRST_COMPLETED)
            for future in done:
                start = running.pop(future)
                values = future.result()
                outputs[start:start + len(values)] = values
                advance(bar, len(values))
                submit()
    finally:
        for future in running:
            future.cancel()


def _outputs_file(path: Path, shape: tuple[int, int]) -> np.ndarray:
    """A float array mapped onto the new file `path`, its disk space reserved up front where
    the system can (a full disk is then a one-line error here, not a crash while writing)."""
    try:
        array = np.lib.format.open_memmap(path, mode="w+", dtype=float, shape=shape)
        if hasattr(os, "posix_fallocate"):
            with open(path, "r+b") as handle:
                os.posix_fallocate(handle.fileno(), 0, os.path.getsize(path))
    except OSError as exc:
        path.unlink(missing_ok=True)
        raise write_error(exc, path) from None
    return array


def sobol_study(folder, *, n: int, executor, fmu, workers: int = 2, factors=None,
                preset: str = "sim1", stop_time: float = 0.2, seed: int = 0,
                block: int = BLOCK, progress: Progress = SILENT) -> StudyResult:
    """Sobol first-order and total indices of the launch metrics from a Saltelli sample.

    Parameters
    ----------
    folder : path-like
        Output folder (created): ``outputs.npy`` (launches x :data:`OUTPUTS`, NaN where a
        metric does not exist), ``indices.csv`` and ``study.json`` (:func:`study_record`).
        The same arguments give the same bytes in all three.
    n : int
        Base points of the sample (a power of 2): ``n * (len(factors) + 2)`` launches.
    executor : concurrent.futures.Executor or distributed.Client
        Where the blocks run.
    workers : int
        How many workers it has (IN_FLIGHT blocks each are kept in flight).
    fmu : path
        The FMU (its batch library must be built); workers must see it at this path.
    factors : sequence of slingctl.analysis.sobol.Factor, optional
        Default: those of ``slingctl analysis sensitivity`` (radial and tension moduli, web
        drag, release point).
    preset, stop_time, seed
        Base parameters, horizon, seed of the sample and of the bootstrap (0 to 2**32 - 1).
    progress : Progress
        Where the launches are shown (default: nowhere).
    """
    from ..analysis import sobol
    from ..analysis.sensitivity import FACTORS
    from .executors import as_executor

    factors = tuple(FACTORS if factors is None else factors)
    seed = check_seed(seed)
    folder = Path(folder)
    points = sobol.sample(factors, n, seed=seed)
    with new_folder(folder):  # removed again if not even the outputs' file can be made
        outputs = _outputs_file(folder / "outputs.npy", (len(points), len(OUTPUTS)))
    settings = LaunchSettings(preset=preset, stop_time=stop_time)
    started = time.perf_counter()
    with progress.bar(len(points), "sobol") as bar:
        run_blocks(as_executor(executor), str(Path(fmu).resolve()), settings,
                   [f.parameter for f in factors], points, outputs, block, workers, bar)
    seconds = time.perf_counter() - started
    outputs.flush()
    failed = int(np.sum(np.isnan(outputs[:, OUTPUTS.index("peak")])))
    if failed:
        raise SlingctlError(f"{failed} of {len(points)} launches failed: narrow the factors' "
                            "ranges (their values are in the sample)")
    columns, capped = {}, {}
    for k, name in enumerate(OUTPUTS):
        values = np.asarray(outputs[:, k])
        if name in CAPPED:
            missing = ~np.isfinite(values)
            capped[name] = float(missing.mean())
            values = np.where(missing, stop_time, values)
        columns[name] = values
    progress("Sobol indices (bootstrap intervals)")
    table = sobol.indices(factors, columns, seed, resamples=RESAMPLES)
    table["capped_fraction"] = table.output.map(capped).fillna(0.0)
    write_text(folder / "indices.csv", table.to_csv(index=False))
    provenance.write(folder / "indices.csv", provenance.record(
        "slingctl sobol", fmu, "cs", table.columns,
        own_units={**sobol.INDEX_UNITS, **STUDY_UNITS}, preset=preset, stop_time_s=stop_time,
        n=n, seed=seed, factors=[f.parameter for f in factors]))
    write_json(folder / "study.json", provenance.with_units(
        study_record(n, len(points), factors, preset, stop_time, seed, fmu, capped), fmu,
        STUDY_UNITS))
    return StudyResult(folder, len(points), failed, seconds, peak_rss(), table, capped)


def study_record(n: int, launches: int, factors, preset: str, stop_time: float, seed: int,
                 fmu, capped: dict) -> dict:
    """What ``study.json`` holds: everything that made the study, so the same command makes
    the same bytes (the seed of the sample and of the bootstrap included), and the capped
    fractions. How long it took is no part of it (it is printed)."""
    return {"made_by": "slingctl sobol", "slingctl_version": __version__,
            **provenance.fmu_identity(fmu, "cs"), "n": n, "launches": launches,
            "factors": [f.parameter for f in factors], "preset": preset,
            "stop_time_s": stop_time, "seed": seed, "bootstrap_resamples": RESAMPLES,
            "capped": capped}

