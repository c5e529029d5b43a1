"""A Sobol study of any number of launches, in a client whose memory does not grow with it.

The Saltelli sample is drawn a block of base points at a time
(:func:`slingctl.analysis.sobol.sample_blocks`); a block is one call of the batch library in a
worker (:func:`slingctl.sweep.worker.run_block`) and comes back as an array of metrics. The
client keeps at most :data:`IN_FLIGHT` blocks per worker out, takes their results in sample
order (a block that finishes early waits for the ones before it), caps the metrics that do not
exist and adds the block to the running sums of the indices
(:class:`slingctl.analysis.sobolsums.SobolSums`). So it holds a few blocks and the sums,
whatever the number of launches. The executor is a local process pool or a Dask cluster (a
``LocalCluster`` or a remote ``dask scheduler``, see the README): the same code runs on both,
and a block whose worker is lost is run again elsewhere, to the same numbers.

A study's folder holds only what a resumed study needs: ``study.json`` (what made it, with the
units of its numbers), ``state.json`` (the sums and how far they got: written every
:data:`CHECKPOINT_SECONDS` and when the study stops), at the end ``indices.csv`` (its units in
the sidecar ``indices.csv.json``), and the per-launch metrics ``outputs.npy`` only when asked
for. Taken in sample order, the sums of a resumed study are those of an
uninterrupted one, to the last bit.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np

from .. import __version__, provenance
from ..analysis.sobolsums import RESAMPLES, SobolSums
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
               "block_base_points": "1", "bootstrap_resamples": "1", "keep_outputs": "",
               "capped": "1", "capped_fraction": "1"}
#: Base points per block (3,584 launches for 5 factors: about a second of work on one core).
BLOCK = 512
#: Blocks in flight per worker.
IN_FLIGHT = 3
#: Seconds between two saves of the running sums (and when the study stops).
CHECKPOINT_SECONDS = 10.0
#: The files of a study's folder.
STUDY_FILES = frozenset({"outputs.npy", "indices.csv", "indices.csv.json", "study.json",
                         "state.json"})


@dataclass(frozen=True)
class StudyResult:
    """A finished study.

    Attributes
    ----------
    folder : Path
        Where ``indices.csv``, ``study.json`` and ``state.json`` are.
    launches : int
        Launches of the study.
    resumed : int
        Of them, launches an earlier, interrupted run had done.
    seconds : float
        Wall-clock seconds of this run's launches (sampling and summing included).
    peak_rss : float
        Peak resident memory of this (the client's) process, bytes.
    indices : pandas.DataFrame
        ``output, factor, S1, S1_conf, ST, ST_conf, capped_fraction``.
    capped : dict
        Per capped output, the fraction of launches whose metric does not exist (never
        reaches 90 %, never settles) and entered the indices capped at the horizon.
    """

    folder: Path
    launches: int
    resumed: int
    seconds: float
    peak_rss: float
    indices: object
    capped: dict = field(default_factory=dict)

    @property
    def rate(self) -> float:
        """Launches per second of this run."""
        return (self.launches - self.resumed) / self.seconds if self.seconds else float("nan")


def peak_rss() -> float:
    """Peak resident memory of this process so far, bytes (NaN where the OS does not say)."""
    try:
        import resource
    except ImportError:  # Windows
        return float("nan")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return float(peak) if sys.platform == "darwin" else peak * 1024.0  # macOS: bytes


def _lost_workers(exc: BaseException, first: int) -> BaseException:
    """A clear error for Dask's KilledWorker (the block's workers kept dying), else `exc`."""
    if type(exc).__name__ != "KilledWorker":
        return exc
    return SlingctlError(f"the block of launches from {first} lost its Dask worker each time it "
                         "ran (the scheduler gives up after distributed.scheduler."
                         f"allowed-failures): {' '.join(str(exc).split())}; the finished "
                         "blocks are kept: start workers and run the same command with "
                         "--resume")


def run_blocks(executor: cf.Executor, task: Callable, blocks: Iterable[tuple[int, np.ndarray]],
               take: Callable[[int, np.ndarray], None], workers: int = 2) -> None:
    """Run ``task(rows)`` for every ``(first, rows)`` of `blocks` on `executor` and hand each
    result to ``take(first, values)`` in the order of `blocks`.

    At most ``IN_FLIGHT * workers`` blocks are out (submitted and not yet taken) at any time,
    so the results held here are as many, however many blocks there are.
    """
    window = IN_FLIGHT * max(1, workers)
    blocks = iter(blocks)
    running: dict[cf.Future, int] = {}
    finished: dict[int, np.ndarray] = {}
    out: deque[int] = deque()

    def submit() -> bool:
        item = next(blocks, None)
        if item is None:
            return False
        running[executor.submit(task, item[1])] = item[0]
        out.append(item[0])
        return True

    while len(out) < window and submit():
        pass
    try:
        while out:
            done, _ = cf.wait(list(running), return_when=cf.FIRST_COMPLETED)
            for future in done:
                first = running.pop(future)
                try:
                    finished[first] = future.result()
                except Exception as exc:
                    raise _lost_workers(exc, first) from None
            while out and out[0] in finished:
                first = out.popleft()
                take(first, finished.pop(first))
                submit()
    finally:
        for future in running:
            future.cancel()


class LaunchOutputs:
    """``outputs.npy``, written a block at a time through the file (no memory map, whose
    written pages would count in the client's memory).

    Parameters
    ----------
    path : Path
    shape : (int, int)
        Launches x outputs.
    resume : bool
        Go on writing the file an earlier run left (else it is made anew, all zeros).
    """

    def __init__(self, path: Path, shape: tuple[int, int], resume: bool) -> None:
        header = {"descr": "<f8", "fortran_order": False, "shape": tuple(shape)}
        if resume and path.exists():
            self.file = open(path, "r+b")
            np.lib.format.read_magic(self.file)
            found = np.lib.format.read_array_header_1_0(self.file)
            if found != (tuple(shape), False, np.dtype("<f8")):
                self.file.close()
                raise SlingctlError(f"cannot resume {path}: it holds an array of {found[0]}, "
                                    f"not {tuple(shape)}")
        else:
            self.file = self._reserved(path, header)
        self.offset, self.columns = self.file.tell(), shape[1]

    @staticmethod
    def _reserved(path: Path, header: dict):
        """The new file `path` with its header, its disk space reserved up front where the
        system can (a full disk is then a one-line error here, not one in the middle)."""
        try:
            handle = open(path, "w+b")
            np.lib.format.write_array_header_1_0(handle, header)
            size = handle.tell() + 8 * header["shape"][0] * header["shape"][1]
            handle.truncate(size)
            if hasattr(os, "posix_fallocate"):
                os.posix_fallocate(handle.fileno(), 0, size)
        except OSError as exc:
            path.unlink(missing_ok=True)
            raise write_error(exc, path) from None
        return handle

    def write(self, first: int, values: np.ndarray) -> None:
        """Write the rows of launches ``first ..``."""
        self.file.seek(self.offset + 8 * self.columns * first)
        self.file.write(np.ascontiguousarray(values, dtype="<f8").tobytes())

    def sync(self) -> None:
        """Flush what is written to the disk."""
        self.file.flush()
        os.fsync(self.file.fileno())

    def close(self) -> None:
        self.file.close()


class Study:
    """The state of one study in its folder: the running sums, the capped counts, how far it
    got; what ``take`` adds to it and ``save`` writes.

    Parameters
    ----------
    folder : Path
        The study's folder (exists).
    factors : sequence of slingctl.analysis.sobol.Factor
    n : int
        Base points of the sample (a power of 2).
    seed : int
        Seed of the sample and of the bootstrap.
    record : dict
        What made the study (``study.json``; a resumed study must have been made the same).
    outputs : sequence of str
        The names of the columns a task returns.
    caps : mapping of str to float
        For each output that may not exist, the value it takes then (other outputs missing:
        the launch failed, an error).
    block : int
        Base points per block.
    keep_outputs : bool
        Also write every launch's outputs to ``outputs.npy``.
    resume : bool
        Go on from the ``state.json`` of an earlier run (if there is one).
    with_units : callable, optional
        ``document -> document``: what ``study.json`` is written as (default: the document as
        it is; :func:`sobol_study` adds the units of its keys, `slingctl.provenance.with_units`).
    """

    def __init__(self, folder: Path, *, factors: Sequence, n: int, seed: int, record: dict,
                 outputs: Sequence[str], caps: Mapping[str, float], block: int = BLOCK,
                 keep_outputs: bool = False, resume: bool = False,
                 with_units: Callable[[dict], dict] = dict) -> None:
        from ..analysis import sobol
        sobol.check_sample(factors, n)
        if block < 1:
            raise SlingctlError(f"a block needs at least 1 base point, not {block}")
        self.folder, self.factors, self.n = Path(folder), tuple(factors), n
        self.seed, self.block, self.outputs = check_seed(seed), block, tuple(outputs)
        self.caps, self.with_units = dict(caps), with_units
        self.record = {**record, "n": n, "launches": self.launches, "seed": self.seed,
                       "factors": [f.parameter for f in self.factors],
                       "block_base_points": block, "bootstrap_resamples": RESAMPLES,
                       "keep_outputs": keep_outputs}
        self.sums = SobolSums(len(self.factors), len(self.outputs), self.seed, RESAMPLES)
        self.capped = {name: 0 for name in self.caps}
        state = self.folder / "state.json"
        if resume and state.exists():
            self._check_record()
            self._load(state)
        else:
            write_json(self.folder / "study.json", self.with_units(self.record))
        self.resumed = self.done
        self.launch_outputs = LaunchOutputs(
            self.folder / "outputs.npy", (self.launches, len(self.outputs)),
            resume and self.done > 0) if keep_outputs else None
        self.saved = time.monotonic()

    @property
    def per_point(self) -> int:
        """Launches per base point: D + 2."""
        return len(self.factors) + 2

    @property
    def launches(self) -> int:
        """Launches of the whole study."""
        return self.n * self.per_point

    @property
    def done(self) -> int:
        """Launches summed so far."""
        return self.sums.points * self.per_point

    def _check_record(self) -> None:
        try:
            found = json.loads((self.folder / "study.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise SlingctlError(f"cannot resume the study in {self.folder}: its study.json "
                                f"cannot be read ({exc}): start again with --overwrite") from None
        changed = [f"{key} {found.get(key)!r} (now {value!r})"
                   for key, value in self.record.items() if found.get(key) != value]
        if changed:
            raise SlingctlError(f"cannot resume the study in {self.folder}: it was made with "
                                + "; ".join(changed) + ": run it with the same options, or "
                                "start again with --overwrite")

    def _load(self, path: Path) -> None:
        try:
            state = json.loads(path.read_text(encoding="utf-8"))
            self.sums = SobolSums.from_record(state["sums"])
            self.capped = {name: int(state["capped_launches"][name]) for name in self.caps}
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise SlingctlError(f"cannot resume the study in {self.folder}: its state.json "
                                f"cannot be read ({exc!r}): start again with --overwrite") from None

    def blocks(self) -> Iterator[tuple[int, np.ndarray]]:
        """``(first launch, rows)`` of every block still to launch."""
        from ..analysis.sobol import sample_blocks
        first = self.done
        for rows in sample_blocks(self.factors, self.n, self.seed, self.block,
                                  start=self.sums.points):
            yield first, rows
            first += len(rows)

    def take(self, first: int, values: np.ndarray) -> None:
        """Add the outputs of the block of launches from `first` (the next one in order)."""
        values = np.array(values, dtype=float)
        if first != self.done or values.shape != (min(self.block * self.per_point,
                                                      self.launches - first), len(self.outputs)):
            raise SlingctlError(f"the block of launches from {first} is not the next one "
                                f"({self.done}) or has the wrong shape {values.shape}")
        if self.launch_outputs is not None:
            self.launch_outputs.write(first, values)
        capped = {}
        for k, name in enumerate(self.outputs):
            if name in self.caps:
                missing = ~np.isfinite(values[:, k])
                capped[name] = int(missing.sum())
                values[missing, k] = self.caps[name]
        failed = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
        if len(failed):
            raise SlingctlError(f"{len(failed)} of the launches {first} to "
                                f"{first + len(values) - 1} failed, the first at "
                                f"{self._values(first + failed[0])}: narrow the factors' ranges")
        self.sums.add(values)
        for name, count in capped.items():
            self.capped[name] += count
        if time.monotonic() - self.saved >= CHECKPOINT_SECONDS:
            self.save()

    def _values(self, launch: int) -> str:
        """The factors' values of one launch of the sample, as text."""
        from ..analysis.sobol import sample_blocks
        rows = next(sample_blocks(self.factors, self.n, self.seed, 1,
                                  start=launch // self.per_point))
        return ", ".join(f"{f.parameter} = {value:.6g}"
                         for f, value in zip(self.factors, rows[launch % self.per_point]))

    def save(self) -> None:
        """Write ``state.json`` (after the outputs it counts are on the disk)."""
        if self.sums.points == 0:
            return
        if self.launch_outputs is not None:
            self.launch_outputs.sync()
        write_text(self.folder / "state.json", json.dumps(
            {"made_by": "slingctl sobol", "launches_done": self.done,
             "capped_launches": self.capped, "sums": self.sums.record()},
            separators=(",", ":")) + "\n")
        self.saved = time.monotonic()

    def close(self) -> None:
        """Save the state and close ``outputs.npy``."""
        try:
            self.save()
        finally:
            if self.launch_outputs is not None:
                self.launch_outputs.close()

    def finish(self):
        """The indices of the whole study, written to ``indices.csv``; ``study.json`` gets
        the capped fractions. Returns ``(table, capped fractions)``."""
        from ..analysis import sobol
        capped = {name: count / self.launches for name, count in self.capped.items()}
        table = sobol.indices_table(self.factors, self.outputs, self.sums)
        table["capped_fraction"] = table.output.map(capped).fillna(0.0)
        write_text(self.folder / "indices.csv", table.to_csv(index=False))
        write_json(self.folder / "study.json", self.with_units({**self.record, "capped": capped}))
        return table, capped


def block_task(fmu, settings: LaunchSettings, names: Sequence[str]) -> Callable:
    """The task of a study's blocks: ``rows -> metrics``, each row the values of `names` on
    top of `settings` launched by :func:`slingctl.sweep.worker.run_block`, one column per
    metric of :data:`OUTPUTS`."""
    return partial(run_block, str(Path(fmu).resolve()), settings, tuple(names),
                   outputs=OUTPUTS)


def run_study(study: Study, task: Callable, executor, workers: int = 2,
              progress: Progress = SILENT) -> float:
    """Launch the rest of `study` with ``task(rows) -> values`` on `executor` (a
    concurrent.futures executor or a ``distributed.Client``), saving its state however it
    ends. Returns the seconds it took."""
    from .executors import as_executor
    started = time.perf_counter()
    try:
        with progress.bar(study.launches, "sobol") as bar:
            advance(bar, study.done)

            def take(first: int, values: np.ndarray) -> None:
                study.take(first, values)
                advance(bar, len(values))
            run_blocks(as_executor(executor), task, study.blocks(), take, workers)
    finally:
        study.close()
    return time.perf_counter() - started


def sobol_study(folder, *, n: int, executor, fmu, workers: int = 2, factors=None,
                preset: str = "sim1", stop_time: float = 0.2, seed: int = 0,
                block: int = BLOCK, resume: bool = False, keep_outputs: bool = False,
                progress: Progress = SILENT) -> StudyResult:
    """Sobol first-order and total indices of the launch metrics from a Saltelli sample.

    Parameters
    ----------
    folder : path-like
        The study's folder (created): ``study.json`` (:func:`study_record`), ``state.json``
        (the running sums), ``indices.csv`` and its sidecar and, with `keep_outputs`,
        ``outputs.npy`` (launches x :data:`OUTPUTS`, NaN where a metric does not exist). The
        same arguments give the same bytes in each, interrupted and resumed or not.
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
    block : int
        Base points per block.
    resume : bool
        Go on from the state an interrupted study left in `folder` (refused if it was made
        with other arguments); without one, start.
    keep_outputs : bool
        Write ``outputs.npy`` too.
    progress : Progress
        Where the launches are shown (default: nowhere).
    """
    from ..analysis import sobol
    from ..analysis.sensitivity import FACTORS
    factors = tuple(FACTORS if factors is None else factors)
    folder = Path(folder)
    with new_folder(folder):  # removed again if not even study.json can be written
        study = Study(folder, factors=factors, n=n, seed=seed, outputs=OUTPUTS,
                      caps={name: stop_time for name in CAPPED},
                      record=study_record(fmu, preset, stop_time), block=block,
                      keep_outputs=keep_outputs, resume=resume,
                      with_units=partial(provenance.with_units, fmu=fmu, own=STUDY_UNITS))
    task = block_task(fmu, LaunchSettings(preset=preset, stop_time=stop_time),
                      [f.parameter for f in factors])
    seconds = run_study(study, task, executor, workers, progress)
    progress("Sobol indices (bootstrap intervals)")
    table, capped = study.finish()
    provenance.write(folder / "indices.csv", provenance.record(
        "slingctl sobol", fmu, "cs", table.columns,
        own_units={**sobol.INDEX_UNITS, **STUDY_UNITS}, preset=preset, stop_time_s=stop_time,
        n=n, seed=study.seed, factors=[f.parameter for f in factors]))
    return StudyResult(folder, study.launches, study.resumed, seconds, peak_rss(), table,
                       capped)


def study_record(fmu, preset: str, stop_time: float) -> dict:
    """What ``study.json`` holds beside the sample (:class:`Study` adds it): everything that
    made the study, so the same command makes the same bytes, and at the end the capped
    fractions. How long it took is no part of it (it is printed)."""
    return {"made_by": "slingctl sobol", "slingctl_version": __version__,
            **provenance.fmu_identity(fmu, "cs"), "preset": preset, "stop_time_s": stop_time}
