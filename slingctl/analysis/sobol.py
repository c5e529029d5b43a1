"""Sobol sensitivity indices through SALib, for any model, with a convergence check.

The pipeline: factors with ranges (uniform, or uniform in log10 for a log factor) -> a Saltelli
sample (`SALib.sample.sobol`, first-order and total indices only) -> the model's outputs ->
`SALib.analyze.sobol` with bootstrap confidence intervals.  A scrambled Sobol sample of N base
points with a given seed is a prefix of the one with 2N points, so one sample of the largest size
gives the indices at N, 2N, 4N, ... by analysing its prefixes: the convergence check costs no
extra model runs.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pandas as pd
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample

from ..errors import SlingctlError
from ..seeds import check_seed, salib_seed

#: Confidence level of the bootstrap intervals.
CONFIDENCE = 0.95
#: Bootstrap resamples per index.
RESAMPLES = 200
#: Units of the columns of an index table (:func:`indices`): Sobol indices are fractions of the
#: variance (``S1_conf``, ``ST_conf`` in the same unit).
INDEX_UNITS = {"output": "", "factor": "", "S1": "1", "ST": "1"}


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


def _problem(factors: Sequence[Factor]) -> dict:
    return {"num_vars": len(factors), "names": [f.name for f in factors],
            "bounds": [f.bounds() for f in factors]}


def rows_per_base_point(factors: Sequence[Factor]) -> int:
    """Model runs per base point of a first- and total-order Saltelli sample: D + 2."""
    return len(factors) + 2


def sample(factors: Sequence[Factor], n: int, seed: int = 0) -> np.ndarray:
    """The Saltelli sample of `n` base points (a power of 2), in physical values.

    Returns
    -------
    ndarray
        ``n * (D + 2)`` rows, one column per factor.
    """
    if n < 2 or n & (n - 1):
        raise SlingctlError(f"the Sobol sample size must be a power of 2 of at least 2, not {n}")
    for f in factors:
        if not f.low < f.high or (f.log and f.low <= 0):
            raise SlingctlError(f"factor {f.name}: bad range [{f.low:g}, {f.high:g}]")
    coordinates = sobol_sample.sample(_problem(factors), n, calc_second_order=False,
                                      seed=check_seed(seed))
    return np.column_stack([f.value(coordinates[:, i]) for i, f in enumerate(factors)])


def parameter_sets(factors: Sequence[Factor], points: np.ndarray) -> list[dict]:
    """The sample's rows as ``{parameter: value}`` mappings."""
    return [{f.parameter: float(v) for f, v in zip(factors, row)} for row in points]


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
        Bootstrap resamples (SALib holds about five arrays of N x resamples values at once).

    Returns
    -------
    DataFrame
        Columns ``output, factor, S1, S1_conf, ST, ST_conf`` (``*_conf``: half-width of the
        `CONFIDENCE` interval).  An output that does not vary has indices NaN.
    """
    problem, rows = _problem(factors), []
    for output, values in outputs.items():
        values = np.asarray(values, dtype=float)
        if not np.all(np.isfinite(values)):
            raise SlingctlError(f"output {output} has undefined values: cap or drop them first")
        if np.ptp(values) == 0:
            result = {k: np.full(len(factors), np.nan) for k in ("S1", "S1_conf", "ST", "ST_conf")}
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                result = sobol_analyze.analyze(problem, values, calc_second_order=False,
                                               num_resamples=resamples, conf_level=CONFIDENCE,
                                               seed=salib_seed(seed))
        for i, f in enumerate(factors):
            rows.append({"output": output, "factor": f.name,
                         **{k: float(result[k][i]) for k in ("S1", "S1_conf", "ST", "ST_conf")}})
    return pd.DataFrame(rows)


def convergence(factors: Sequence[Factor], outputs: Mapping[str, np.ndarray], sizes: Sequence[int],
                seed: int = 0) -> pd.DataFrame:
    """The indices from the prefixes of one sample: at each base size in `sizes`.

    `outputs` hold the model's values on the rows of ``sample(factors, max(sizes), seed)``.

    Returns
    -------
    DataFrame
        The columns of `indices` plus ``n`` (base points) and ``runs`` (model runs used).
    """
    per_point = rows_per_base_point(factors)
    frames = []
    for n in sorted(sizes):
        prefix = {k: np.asarray(v)[:n * per_point] for k, v in outputs.items()}
        if any(len(v) < n * per_point for v in prefix.values()):
            raise SlingctlError(f"the outputs hold fewer than the {n * per_point} runs of size {n}")
        frame = indices(factors, prefix, seed)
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
