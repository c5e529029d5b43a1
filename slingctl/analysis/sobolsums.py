"""Sobol first-order and total indices from running sums over blocks of a Saltelli sample.

Per base point of the sample the model gives ``A``, ``AB_i`` (one per factor i) and ``B``
(:func:`slingctl.analysis.sobol.sample_blocks`). SALib's `sobol.analyze` centres the outputs on
their mean ``m`` and estimates, over the N base points,

    S1_i = mean((B - m) (AB_i - A)) / V,     ST_i = mean((A - AB_i)^2) / (2 V),

with ``V`` the variance of the 2N values of ``A`` and ``B`` (Saltelli et al. 2010 for S1,
Jansen for ST). Each mean is a sum over base points, and ``m`` enters only through
``sum(B (AB_i - A)) - m sum(AB_i - A)``, so a fixed set of sums per output gives the indices
exactly, whatever the number of launches: they are kept about a shift ``c`` (the first launch's
value, so the sums of squares lose no digits) and grow by one block of base points at a time.

The intervals come from a Poisson bootstrap (streamed): resample r weights base point j by a
Poisson(1) count, drawn from the seed and j alone, and keeps the same sums weighted; each index
is read off every resample, and its half-width is z(97.5 %) times their standard deviation, as
SALib reports its own (multinomial) bootstrap. Neither the sample size nor the blocks' sizes
enter the weights, so the sums after any prefix of the sample are those of a study of that
size.
"""

from __future__ import annotations

import math
import warnings
from statistics import NormalDist

import numpy as np

from ..errors import SlingctlError
from ..seeds import check_seed

#: Confidence level of the bootstrap intervals.
CONFIDENCE = 0.95
#: Bootstrap resamples per index.
RESAMPLES = 200
#: Base points whose bootstrap weights one generator draws (the weights' own blocks).
WEIGHT_BLOCK = 512
#: The distribution function of Poisson(1) at 0, 1, ..., 19 (the rest, 1e-19, is left out).
_POISSON_CDF = np.cumsum([np.exp(-1.0) / math.factorial(k) for k in range(20)])
#: The sums kept per output before the three of each factor (see :class:`SobolSums`).
_COMMON = ("count", "a", "b", "a2", "b2")


class SobolSums:
    """Running sums of a Saltelli sample's outputs, from which :meth:`indices` reads S1 and ST
    with their intervals.

    Parameters
    ----------
    factors : int
        D, the number of factors (D + 2 model runs per base point).
    outputs : int
        K, the number of outputs (columns of the values given to :meth:`add`).
    seed : int
        Seed of the bootstrap weights.
    resamples : int
        Bootstrap resamples R.

    Attributes
    ----------
    sums : ndarray
        ``(K, 5 + 3 D, R + 1)``: per output, the sums ``count, a, b, a^2, b^2`` and per factor
        ``d_i, b d_i, d_i^2`` (``a = A - c``, ``b = B - c``, ``d_i = AB_i - A``), unweighted in
        column 0 and weighted by each resample's counts in the others.
    shift : ndarray or None
        ``c`` per output (None until the first block).
    points : int
        Base points summed so far.
    """

    def __init__(self, factors: int, outputs: int, seed: int = 0,
                 resamples: int = RESAMPLES) -> None:
        if resamples < 2:
            raise SlingctlError(f"the bootstrap needs at least 2 resamples, not {resamples}")
        self.factors, self.outputs = factors, outputs
        self.seed, self.resamples = check_seed(seed), resamples
        self.sums = np.zeros((outputs, len(_COMMON) + 3 * factors, resamples + 1))
        self.shift: np.ndarray | None = None
        self.points = 0
        self.low = np.full(outputs, np.inf)
        self.high = np.full(outputs, -np.inf)

    @property
    def stored_values(self) -> int:
        """How many numbers the sums hold (the same for any number of launches)."""
        return self.sums.size + self.low.size + self.high.size + (
            0 if self.shift is None else self.shift.size)

    def weights(self, first: int, count: int) -> np.ndarray:
        """The bootstrap weights of base points ``first .. first + count - 1``: ``(count,
        R + 1)``, column 0 all ones (the estimate itself).

        The Poisson(1) counts are uniform draws through the inverse of its distribution
        function (a few times faster than numpy's Poisson sampler, the client's largest cost
        per block), from one generator per :data:`WEIGHT_BLOCK` base points.
        """
        blocks = range(first // WEIGHT_BLOCK, (first + count - 1) // WEIGHT_BLOCK + 1)
        drawn = np.vstack([np.searchsorted(
            _POISSON_CDF, np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(b,)))
            .random((WEIGHT_BLOCK, self.resamples))).astype(float) for b in blocks])
        offset = first - blocks[0] * WEIGHT_BLOCK
        return np.column_stack([np.ones(count), drawn[offset:offset + count]])

    def add(self, values: np.ndarray) -> None:
        """Sum the next base points' outputs.

        Parameters
        ----------
        values : ndarray
            ``P (D + 2)`` rows (the launches of the next P base points, in sample order), K
            columns, all finite.
        """
        values = np.asarray(values, dtype=float)
        per_point = self.factors + 2
        if values.ndim != 2 or values.shape[1] != self.outputs or len(values) % per_point:
            raise SlingctlError(f"a block of outputs must have whole base points of "
                                f"{per_point} rows and {self.outputs} columns, not "
                                f"{values.shape}")
        if not np.all(np.isfinite(values)):
            raise SlingctlError("the outputs have undefined values: cap or drop them first")
        if self.shift is None:
            self.shift = values[0].copy()
        runs = values.reshape(-1, per_point, self.outputs) - self.shift
        a, ab, b = runs[:, 0], runs[:, 1:-1], runs[:, -1]  # (P, K), (P, D, K), (P, K)
        d = ab - a[:, None]
        terms = np.concatenate([np.stack([np.ones_like(a), a, b, a * a, b * b], axis=1),
                                d, b[:, None] * d, d * d], axis=1)  # (P, 5 + 3 D, K)
        weights = self.weights(self.points, len(runs))
        summed = weights.T @ terms.reshape(len(runs), -1)  # (R + 1, (5 + 3 D) K)
        self.sums += summed.reshape(-1, terms.shape[1], self.outputs).transpose(2, 1, 0)
        self.low = np.minimum(self.low, values.min(axis=0))
        self.high = np.maximum(self.high, values.max(axis=0))
        self.points += len(runs)

    def estimates(self) -> tuple[np.ndarray, np.ndarray]:
        """(S1, ST), each ``(K, D, R + 1)``: the estimate in column 0, each resample's after."""
        d = self.factors
        n, a, b, a2, b2 = (self.sums[:, k] for k in range(len(_COMMON)))
        s_d, s_bd, s_dd = (self.sums[:, len(_COMMON) + k * d:len(_COMMON) + (k + 1) * d]
                           for k in range(3))
        with np.errstate(divide="ignore", invalid="ignore"):
            variance = (a2 + b2) / (2 * n) - ((a + b) / (2 * n)) ** 2
            # m - c, the mean of every run about the shift (the estimate's, as SALib centres once)
            centre = ((d + 1) * a[:, :1] + b[:, :1] + s_d[:, :, 0].sum(axis=1, keepdims=True)) \
                / ((d + 2) * n[:, :1])
            first = (s_bd - centre[:, None] * s_d) / n[:, None] / variance[:, None]
            total = s_dd / (2 * n[:, None]) / variance[:, None]
        return first, total

    def indices(self) -> dict[str, np.ndarray]:
        """``S1, S1_conf, ST, ST_conf``, each ``(K, D)``; ``*_conf`` is the half-width of the
        :data:`CONFIDENCE` interval (from the resamples whose index exists: a resample that
        leaves too few base points has none). An output that does not vary has NaN."""
        if self.points == 0:
            raise SlingctlError("no outputs summed yet: no indices")
        z = NormalDist().inv_cdf(0.5 + CONFIDENCE / 2)
        result = {}
        constant = (self.high == self.low)[:, None]
        for name, values in zip(("S1", "ST"), self.estimates()):
            resampled = np.where(np.isfinite(values[..., 1:]), values[..., 1:], np.nan)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # fewer than 2: no interval
                spread = z * np.nanstd(resampled, axis=-1, ddof=1)
            result[name] = np.where(constant, np.nan, values[..., 0])
            result[f"{name}_conf"] = np.where(constant, np.nan, spread)
        return result

    def record(self) -> dict:
        """The sums as plain JSON (exact: floats as their shortest repr), for a resumed study."""
        return {"factors": self.factors, "outputs": self.outputs, "seed": self.seed,
                "resamples": self.resamples, "points": self.points,
                "shift": None if self.shift is None else self.shift.tolist(),
                "low": self.low.tolist(), "high": self.high.tolist(),
                "sums": self.sums.tolist()}

    @classmethod
    def from_record(cls, record: dict) -> "SobolSums":
        """The sums :meth:`record` wrote."""
        sums = cls(record["factors"], record["outputs"], record["seed"], record["resamples"])
        sums.points = int(record["points"])
        sums.shift = None if record["shift"] is None else np.array(record["shift"], dtype=float)
        sums.low = np.array(record["low"], dtype=float)
        sums.high = np.array(record["high"], dtype=float)
        loaded = np.array(record["sums"], dtype=float)
        if loaded.shape != sums.sums.shape:
            raise SlingctlError(f"the saved sums have the shape {loaded.shape}, not "
                                f"{sums.sums.shape}")
        sums.sums = loaded
        return sums
