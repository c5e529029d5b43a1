"""Parameter sets for a sweep: grids, log-spaced multiples, Latin-hypercube and Sobol samples.

A *design* is a list of parameter sets; a parameter set is a plain dict of parameter name to
value (``{"radial.stiffnessScale": 0.1, "web.dragScale": 2.0}``). Designs combine with
:func:`product` (every set of one with every set of the other), so a full factorial grid is the
product of one-parameter axes.
"""

from __future__ import annotations

import itertools
import math
from typing import Collection, Mapping, Sequence

import numpy as np

from ..errors import SlingctlError
from ..seeds import check_seed

ParameterSet = dict[str, float]


def _clean(value: float) -> float:
    """`value` as a Python float rounded to 12 significant digits (so 10**-1 reads 0.1)."""
    return float(f"{float(value):.12g}")


def axis(name: str, values: Sequence) -> list[ParameterSet]:
    """One parameter taking each of `values` in turn.

    Parameters
    ----------
    name : str
        Parameter name, e.g. ``"radial.stiffnessScale"``.
    values : sequence
        Its values, in order (numbers or switches).

    Returns
    -------
    list of dict
        ``[{name: v} for v in values]``.
    """
    if len(values) == 0:
        raise SlingctlError(f"{name}: give at least one value")
    return [{name: v.item() if isinstance(v, np.generic) else v} for v in values]


def product(*designs: Sequence[Mapping]) -> list[ParameterSet]:
    """Every combination of one set from each design, the last design varying fastest.

    Parameters
    ----------
    *designs : sequence of mapping
        Designs (lists of parameter sets), each over its own parameters.

    Returns
    -------
    list of dict
        The merged parameter sets.

    Raises
    ------
    SlingctlError
        If two designs set the same parameter.

    Examples
    --------
    >>> product([{"a": 1}, {"a": 2}], [{"b": 3}])
    [{'a': 1, 'b': 3}, {'a': 2, 'b': 3}]
    """
    names = [set().union(*(set(s) for s in d)) for d in designs]
    for (i, a), (j, b) in itertools.combinations(enumerate(names), 2):
        if a & b:
            raise SlingctlError(f"{', '.join(sorted(a & b))} is set by two parts of the design "
                                f"(parts {i + 1} and {j + 1}): give each parameter once")
    return [dict(itertools.chain.from_iterable(s.items() for s in combination))
            for combination in itertools.product(*designs)]


def factorial(axes: Mapping[str, Sequence]) -> list[ParameterSet]:
    """Full factorial grid: every combination of the axes' values, the last axis fastest.

    Parameters
    ----------
    axes : mapping of str to sequence
        Parameter name to its values, e.g. ``{"radial.E": [3e9, 4.5e9], "web.dragScale": [1, 2]}``.

    Returns
    -------
    list of dict
        ``prod(len(values))`` parameter sets.
    """
    return product(*(axis(name, values) for name, values in axes.items()))


def log_multiples(name: str, low: float, high: float, n: int,
                  reference: float = 1.0) -> list[ParameterSet]:
    """`n` log-spaced multiples of a reference value, from ``low`` to ``high`` times it.

    Parameters
    ----------
    name : str
        Parameter name, e.g. ``"radial.stiffnessScale"``.
    low, high : float
        Smallest and largest multiple, ``0 < low <= high`` (e.g. 0.01 and 100).
    n : int
        Number of values (``log_multiples(name, 0.01, 100, 9)`` gives two per decade).
    reference : float
        The value the multiples are of (1 for the stiffness and drag scales).

    Returns
    -------
    list of dict
        One parameter set per multiple, rounded to 12 significant digits.
    """
    if not (0 < low <= high and math.isfinite(high)):
        raise SlingctlError(f"{name}: multiples need 0 < low <= high, not {low:g}:{high:g}")
    if n < 1 or (n == 1 and low != high):
        raise SlingctlError(f"{name}: give at least 2 multiples between {low:g} and {high:g}")
    return axis(name, [_clean(reference * m) for m in np.geomspace(low, high, n)])


def _scaled(unit_sample: np.ndarray, ranges: Mapping[str, tuple[float, float]],
            log: Collection[str]) -> list[ParameterSet]:
    """Map points of the unit hypercube onto the ranges (log-uniformly for names in `log`)."""
    unknown = set(log) - set(ranges)
    if unknown:
        raise SlingctlError(f"log scale asked for {', '.join(sorted(unknown))}, "
                            "which has no range")
    columns = []
    for k, (name, (low, high)) in enumerate(ranges.items()):
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise SlingctlError(f"{name}: a range needs low < high, not {low:g}:{high:g}")
        u = unit_sample[:, k]
        if name in log:
            if low <= 0:
                raise SlingctlError(f"{name}: a log-scale range needs low > 0, not {low:g}")
            columns.append(np.exp(np.log(low) + u * (np.log(high) - np.log(low))))
        else:
            columns.append(low + u * (high - low))
    names = list(ranges)
    return [{name: float(v) for name, v in zip(names, row)} for row in zip(*columns)]


def _qmc():
    """Return scipy.stats.qmc, imported on first use (for the scrambled Sobol sequence).

    scipy.stats takes over a second to import, and the worker processes, which import this
    package, never sample.
    """
    from scipy.stats import qmc
    return qmc


def _unit_latin_hypercube(d: int, n: int, generator: np.random.Generator) -> np.ndarray:
    """`n` points of a Latin hypercube in ``[0, 1)^d``: each axis cut into `n` strata, each hit
    once, at a uniform position inside its stratum.

    The same points as ``scipy.stats.qmc.LatinHypercube(d, rng=generator).random(n)`` (which
    draws from a generator spawned from `generator`, the jitter first, then one permutation per
    axis), without importing scipy.stats.
    """
    rng = generator.spawn(1)[0]
    jitter = rng.uniform(size=(n, d))
    strata = np.tile(np.arange(1, n + 1), (d, 1))
    for row in strata:
        rng.shuffle(row)
    return (strata.T - jitter) / n


def _check_sample(ranges: Mapping, n: int) -> None:
    if not ranges:
        raise SlingctlError("give at least one parameter range to sample")
    if n < 1:
        raise SlingctlError(f"the number of samples must be at least 1, not {n}")


def _generator(seed: int | None) -> np.random.Generator:
    """The random generator of a sample: from `seed` (0 to 2**32 - 1), or fresh for None."""
    return np.random.default_rng(None if seed is None else check_seed(seed))


def latin_hypercube(ranges: Mapping[str, tuple[float, float]], n: int, seed: int | None = None,
                    log: Collection[str] = ()) -> list[ParameterSet]:
    """Latin-hypercube sample of `n` parameter sets over the ranges.

    Parameters
    ----------
    ranges : mapping of str to (low, high)
        Parameter name to its range.
    n : int
        Number of parameter sets.
    seed : int, optional
        Seed of the random generator, 0 to 2**32 - 1 (the same seed gives the same sets;
        None a new sample each time).
    log : collection of str
        Names sampled uniformly in ``log(value)`` rather than in value (ranges over decades).

    Returns
    -------
    list of dict
        `n` parameter sets; each range is cut into `n` strata, each hit once.
    """
    _check_sample(ranges, n)
    unit = _unit_latin_hypercube(len(ranges), n, _generator(seed))
    return _scaled(unit, ranges, log)


def sobol(ranges: Mapping[str, tuple[float, float]], n: int, seed: int | None = None,
          log: Collection[str] = ()) -> list[ParameterSet]:
    """Scrambled Sobol sample of `n` parameter sets over the ranges.

    Parameters
    ----------
    ranges, seed, log
        As for :func:`latin_hypercube`.
    n : int
        Number of parameter sets: a power of 2 (the Sobol sequence is balanced only then).

    Returns
    -------
    list of dict
        The first `n` points of a scrambled Sobol sequence, scaled onto the ranges.
    """
    _check_sample(ranges, n)
    if n & (n - 1):
        raise SlingctlError(f"the number of Sobol points must be a power of 2 (e.g. "
                            f"{1 << n.bit_length() - 1} or {1 << n.bit_length()}), not {n}")
    engine = _qmc().Sobol(d=len(ranges), scramble=True, rng=_generator(seed))
    return _scaled(engine.random_base2(n.bit_length() - 1), ranges, log)
