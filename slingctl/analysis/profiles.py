"""Profile likelihoods of a candidate's parameters, beside their Gaussian approximation.

A parameter's profile holds it at a grid of values and refits the others by least squares
(from the optimum and then from the neighbouring grid point).  Its deviance is that of the
least-squares objective, N log(chi²(v) / chi²(best)) (the likelihood with independent errors,
scale refitted), divided by (sigma_c / sigma_c,indep)²: the factor by which the autocorrelated
errors widen the standard error (`jointfit.CandidateFit.covariance` against the fit's own).  So
scaled, the Gaussian approximation is D = ((c - c_best) / sigma_c)² in the fitted coordinate c
(log for the scales) with the standard error sigma_c the analysis reports, and the profile's
departures from that parabola are the objective's own shape.  The grid is `OFFSETS` standard
errors either side, or, for a parameter on the edge of its range or without a finite standard
error, `RANGE_FRACTIONS` of its range, inside the range.

Read from it:

``interval``
    where D crosses 1 on each side (the profile's 68 % interval; None where it does not cross
    inside the scanned range);
``flat``
    D stays below 1 over the whole scanned range: the recording does not pin the parameter;
``gaussian``
    D agrees with the quadratic within `GAUSSIAN_TOLERANCE` (relative) wherever the quadratic
    is at least 1 (False for a flat profile or a value on an edge);
``better``
    the full start vector of a held fit whose objective is below the optimum's (the optimum
    was not the best; None if there is none).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SlingctlError
from .fitting import FIT_PARAMETERS
from .jointfit import CandidateFit, FieldFitter

#: Grid of a profile in standard errors, full and quick.
OFFSETS = {False: (-3.0, -2.0, -1.0, -0.5, 0.5, 1.0, 2.0, 3.0), True: (-2.0, -1.0, 1.0, 2.0)}
#: Grid as fractions of the fitted coordinate's range, for a value on an edge or without sigma.
RANGE_FRACTIONS = {False: (-0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2),
                   True: (-0.1, -0.03, 0.03, 0.1)}
#: Largest relative difference of the profile from the quadratic for a Gaussian parameter.
GAUSSIAN_TOLERANCE = 0.5


def profile(fitter: FieldFitter, best: CandidateFit, name: str, quick: bool = False) -> dict:
    """The profile of one free parameter of a fitted candidate (see the module docstring).

    Returns
    -------
    dict
        ``name``, ``unit`` (the parameter's), ``values`` (physical, in it), ``deviance``,
        ``gaussian_deviance`` (lists, in grid order with the optimum included), ``interval``
        (pair, None for an open side), ``flat``, ``gaussian`` and ``grid`` (``"sigma"`` or
        ``"range"``).
    """
    candidate, result = best.candidate, best.result
    index = result.names.index(name)
    parameter = FIT_PARAMETERS[name]
    centre = parameter.coordinate(result.values[index])
    sigma = float(math.sqrt(best.covariance[index, index]))
    scaling = result.covariance[index, index] / best.covariance[index, index]
    low, high = parameter.bounds()
    by_sigma = math.isfinite(sigma) and sigma > 0 and not result.at_bound[index]
    if not math.isfinite(scaling):
        scaling = 1.0
    steps = (np.array(OFFSETS[quick]) * sigma if by_sigma
             else np.array(RANGE_FRACTIONS[quick]) * (high - low))
    coordinates = np.unique(np.clip(np.append(centre + steps, centre), low, high))
    start = [float(v) for v in result.values]
    deviance, n = {}, best.independent.n
    better, lowest = None, best.result.chi2
    for side in (coordinates[coordinates < centre][::-1], coordinates[coordinates > centre]):
        previous = start
        for c in side:
            value = parameter.value(float(c))
            try:
                held = fitter.fit(candidate, extra_starts=[start, previous], search=False,
                                  hold={name: value})
            except SlingctlError:
                deviance[float(c)] = math.nan
                continue
            deviance[float(c)] = n * math.log(held.result.chi2 / best.result.chi2) * scaling
            previous = _full_start(candidate.free, held, name, value)
            if held.result.chi2 < lowest:
                better, lowest = previous, held.result.chi2
    deviance[float(centre)] = 0.0
    grid = sorted(deviance)
    d = np.array([deviance[c] for c in grid])
    quadratic = ((np.array(grid) - centre) / sigma) ** 2 if by_sigma else np.full(d.shape, np.nan)
    finite = np.isfinite(d)
    flat = bool(finite.sum() > 1 and np.nanmax(d) < 1.0)
    judged = np.isfinite(quadratic) & (quadratic >= 1.0) & finite
    gaussian = bool(by_sigma and not flat and judged.any() and np.all(
        np.abs(d[judged] - quadratic[judged]) <= GAUSSIAN_TOLERANCE * quadratic[judged]))
    return {"name": name, "unit": parameter.unit, "grid": "sigma" if by_sigma else "range",
            "values": [parameter.value(c) for c in grid], "deviance": d.tolist(),
            "gaussian_deviance": quadratic.tolist(), "flat": flat, "gaussian": gaussian,
            "interval": _interval(np.array(grid), d, centre, parameter), "better": better}


def _full_start(free, held: CandidateFit, name: str, value: float) -> list[float]:
    """A start vector over all of `free` from a fit with `name` held at `value`."""
    values = held.values
    return [value if n == name else values[n] for n in free]


def _interval(grid, d, centre, parameter) -> list:
    """Where the deviance crosses 1 below and above the optimum (physical values)."""
    ends = []
    for side in (grid < centre, grid > centre):
        points = [(c, v) for c, v in zip(grid[side], d[side]) if math.isfinite(v)]
        points.sort(key=lambda p: abs(p[0] - centre))
        end, last = None, (centre, 0.0)
        for c, v in points:
            if v >= 1.0:
                c0, v0 = last
                end = parameter.value(c0 + (c - c0) * (1.0 - v0) / (v - v0))
                break
            last = (c, v)
        ends.append(end)
    return ends
