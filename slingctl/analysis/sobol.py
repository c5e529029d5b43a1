"""Sobol sensitivity indices for any model, with a convergence check.

The pipeline: factors with ranges (uniform, or uniform in log10 for a log factor) -> a Saltelli
sample (SALib's `sobol.sample` scheme, first-order and total indices only, drawn here in blocks
of base points so a sample of any size streams) -> the model's outputs -> the indices and their
bootstrap intervals from running sums (:mod:`slingctl.analysis.sobolsums`; the point estimates
are SALib's `sobol.analyze`). A scrambled Sobol sample of N base points with a given seed is a
prefix of the one with 2N points, so one sample of the largest size gives the indices at N, 2N,
4N, ... from its prefixes: the convergence check costs no extra model runs.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Iterator, Mapping, Sequence

import numpy as np
import pandas as pd

from ..errors import SlingctlError
from ..seeds import check_seed
from .sobolsums import CONFIDENCE, RESAMPLES, SobolSums

#: Units of the columns of an index table (:func:`indices`): Sobol indices are fractions of the
#: variance (``S1_conf``, ``ST_conf`` in the same unit).
INDEX_UNITS = {"output": "", "factor": "", "S1": "1", "ST": "1"}
#: Base points of the sample drawn and analysed at a time (:func:`sample_blocks`).
BLOCK = 512


@dataclass(frozen=True)
class Factor:
    """One uncertain input.

    Attributes
    ----------
    name : str
        Short label (``Er``).
    parameter : str
        What the model sets (an FMU parameter name, or any key the model reads).
    low, high : float
        The range (for a log factor both positive).
    log : bool
        Sample uniformly in log10 (a range spanning orders of magnitude).
    reason : str
        Why this range is physically plausible.
    """

    name: str
    parameter: str
    low: float
    high: float
    log: bool = False
    reason: str = ""

    def bounds(self) -> list[float]:
        """The sampled interval: [low, high], or their log10 for a log factor."""
        return [float(np.log10(self.low)), float(np.log10(self.high))] if self.log \
            else [float(self.low), float(self.high)]

    def value(self, coordinate: np.ndarray) -> np.ndarray:
        """Physical values of sampled coordinates."""
        return 10.0**coordinate if self.log else coordinate


def rows_per_base_point(factors: Sequence[Factor]) -> int:
    """Model runs per base point of a first- and total-order Saltelli sample: D + 2."""
    return len(factors) + 2


def check_sample(factors: Sequence[Factor], n: int) -> None:
    """Refuse a sample size that is not a power of 2, or a factor with a bad range."""
    if n < 2 or n & (n - 1):
        raise SlingctlError(f"the Sobol sample size must be a power of 2 of at least 2, not {n}")
    for f in factors:
        if not f.low < f.high or (f.log and f.low <= 0):
            raise SlingctlError(f"factor {f.name}: bad range [{f.low:g}, {f.high:g}]")


def sample_blocks(factors: Sequence[Factor], n: int, seed: int = 0, block: int = BLOCK,
                  start: int = 0) -> Iterator[np.ndarray]:
    """The Saltelli sample of `n` base points, `block` base points at a time.

    Each base point ``A`` (a row of a scrambled Sobol sequence in 2D dimensions: ``A`` its
    first D coordinates, ``B`` the others) gives D + 2 rows: ``A``, ``A`` with coordinate i
    from ``B`` for each factor i, and ``B`` -- SALib's `sobol.sample` without second order,
    the same numbers for the same seed.

    Parameters
    ----------
    factors : sequence of Factor
    n : int
        Base points (a power of 2).
    seed : int
        Seed of the scrambling.
    block : int
        Base points per block (the last may hold fewer).
    start : int
        The first base point (a multiple of `block`: where a resumed study goes on).

    Yields
    ------
    ndarray
        ``block * (D + 2)`` rows in physical values, one column per factor.
    """
    from scipy.stats import qmc  # not at start-up: scipy.stats takes a second to import

    check_sample(factors, n)
    d = len(factors)
    bounds = np.array([f.bounds() for f in factors])
    low, width = bounds[:, 0], bounds[:, 1] - bounds[:, 0]
    engine = qmc.Sobol(d=2 * d, scramble=True, seed=check_seed(seed))
    if start:
        engine.fast_forward(start)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a block need not be a power of 2
        for first in range(start, n, block):
            base = engine.random(min(block, n - first))
            rows = np.repeat(base[:, None, :d], d + 2, axis=1)
            rows[:, np.arange(1, d + 1), np.arange(d)] = base[:, d:]
            rows[:, d + 1] = base[:, d:]
            coordinates = rows.reshape(-1, d) * width + low
            yield np.column_stack([f.value(coordinates[:, i]) for i, f in enumerate(factors)])


def sample(factors: Sequence[Factor], n: int, seed: int = 0) -> np.ndarray:
    """The Saltelli sample of `n` base points (a power of 2), in physical values, whole.

    Returns
    -------
    ndarray
        ``n * (D + 2)`` rows, one column per factor (:func:`sample_blocks`).
    """
    return np.vstack(list(sample_blocks(factors, n, seed)))


def parameter_sets(factors: Sequence[Factor], points: np.ndarray) -> list[dict]:
    """The sample's rows as ``{parameter: value}`` mappings."""
    return [{f.parameter: float(v) for f, v in zip(factors, row)} for row in points]


def indices_table(factors: Sequence[Factor], outputs: Sequence[str],
                  sums: SobolSums) -> pd.DataFrame:
    """The indices of `sums` as a table: columns ``output, factor, S1, S1_conf, ST, ST_conf``
    (``*_conf``: half-width of the 95 % interval; NaN for an output that does not vary)."""
    result = sums.indices()
    return pd.DataFrame([{"output": output, "factor": f.name,
                          **{k: float(result[k][o, i]) for k in ("S1", "S1_conf", "ST", "ST_conf")}}
                         for o, output in enumerate(outputs) for i, f in enumerate(factors)])


def _stacked(outputs: Mapping[str, np.ndarray]) -> np.ndarray:
    values = np.column_stack([np.asarray(v, dtype=float) for v in outputs.values()])
    for k, output in enumerate(outputs):
        if not np.all(np.isfinite(values[:, k])):
            raise SlingctlError(f"output {output} has undefined values: cap or drop them first")
    return values


def indices(factors: Sequence[Factor], outputs: Mapping[str, np.ndarray],
            seed: int = 0, resamples: int = RESAMPLES) -> pd.DataFrame:
    """First-order and total indices with confidence intervals, per output and factor.

    Parameters
    ----------
    factors : sequence of Factor
    outputs : mapping of str to array
        Each output's values on the rows of `sample` (all finite).
    seed : int
        Seed of the bootstrap (0 included: the same seed gives the same intervals).
    resamples : int
        Bootstrap resamples (:class:`slingctl.analysis.sobolsums.SobolSums`).

    Returns
    -------
    DataFrame
        :func:`indices_table`.
    """
    n = len(next(iter(outputs.values()))) // rows_per_base_point(factors)
    return convergence(factors, outputs, [n], seed, resamples).drop(columns=["n", "runs"])


def convergence(factors: Sequence[Factor], outputs: Mapping[str, np.ndarray], sizes: Sequence[int],
                seed: int = 0, resamples: int = RESAMPLES) -> pd.DataFrame:
    """The indices from the prefixes of one sample: at each base size in `sizes`.

    `outputs` hold the model's values on the rows of ``sample(factors, max(sizes), seed)``;
    they are summed once, block by block, and the indices read at each size on the way.

    Returns
    -------
    DataFrame
        The columns of `indices` plus ``n`` (base points) and ``runs`` (model runs used).
    """
    per_point = rows_per_base_point(factors)
    values = _stacked(outputs)
    sums = SobolSums(len(factors), len(outputs), seed, resamples)
    frames = []
    for n in sorted(sizes):
        if len(values) < n * per_point:
            raise SlingctlError(f"the outputs hold fewer than the {n * per_point} runs of size {n}")
        for first in range(sums.points, n, BLOCK):
            sums.add(values[first * per_point:min(first + BLOCK, n) * per_point])
        frame = indices_table(factors, list(outputs), sums)
        frame.insert(0, "runs", n * per_point)
        frame.insert(0, "n", n)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def largest_change(history: pd.DataFrame) -> pd.DataFrame:
    """Per output, the largest change of S1 and ST between the two largest sizes."""
    sizes = sorted(history.n.unique())
    if len(sizes) < 2:
        raise SlingctlError("a convergence check needs at least two sample sizes")
    last = history[history.n == sizes[-1]].set_index(["output", "factor"])
    before = history[history.n == sizes[-2]].set_index(["output", "factor"])
    change = (last[["S1", "ST"]] - before[["S1", "ST"]]).abs()
    widest = last[["S1_conf", "ST_conf"]]
    return pd.concat([change.groupby("output").max().add_prefix("change_"),
                      widest.groupby("output").max().add_prefix("widest_")], axis=1)
