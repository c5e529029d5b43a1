"""Parameter root locus: the poles of each regime as one design parameter varies.

Not the classical gain root locus: the web has no loop gain, but each regime's poles move with
the design (stiffness, drag, mass, ...). At each parameter value the launch is run and
:func:`slingctl.linearise.linearise` picks its operating points, so a regime's poles here are
exactly those ``linearise()`` gives for that design. Operating points that a launch does not
visit at some value (the regime points, e.g. ``"arrest, radial 2 slack"``) have NaN poles there.

The damping ratio of each point's x- and y-mode (its dominant pole's, as ``control.damp``:
1 once the pair is real) is followed along the locus, and the parameter values where it crosses
chosen levels are found by root finding on ``linearise()`` itself (Brent's method between the
bracketing grid values). The search follows the pair's polynomial ratio
``-(p1 + p2) / (2 sqrt(p1 p2))``, which equals the damping ratio while the pair is complex and
goes on rising past 1 once it is real, so the level 1 (where the pair meets the real axis) is a
crossing like any other.

:func:`poles_vs_parameter` is the plain API for other front ends (the dashboard): parameter
name and values in, poles per operating point out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from scipy.optimize import brentq

from . import parameters as params
from .errors import SlingctlError
from .linearise import _fmu_path, linearise
from .progress import SILENT, Progress, advance

#: Damping-ratio levels whose crossings are reported by default.
ZETA_LEVELS = (0.2, 0.5, 0.7, 1.0)
#: Relative precision of a refined crossing (of the parameter value).
CROSSING_RTOL = 1e-6
#: A refined crossing whose zeta misses the level by more than this is a jump.
JUMP_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Crossing:
    """A parameter value where an operating point's mode reaches a damping ratio.

    Attributes
    ----------
    point : str
    axis : str
        ``"x"`` or ``"y"``.
    level : float
        The damping ratio reached.
    value : float
        The parameter value, in its unit.
    multiple : float
        ``value`` over the reference design's value (NaN if that is 0).
    direction : str
        ``"rising"`` or ``"falling"``: zeta as the parameter grows.
    kind : str
        ``"exact"`` (root finding on linearise() reached the level), ``"interpolated"``
        (between grid values, without refinement) or ``"jump"`` (zeta jumps across the level
        between two values: the operating point itself moves with the parameter).
    bracket : tuple of float
        The grid values on either side.
    poles : tuple of complex
        The mode's two poles at ``value`` (exact crossings; empty otherwise).
    """

    point: str
    axis: str
    level: float
    value: float
    multiple: float
    direction: str
    kind: str
    bracket: tuple
    poles: tuple = ()

    def sentence(self, parameter: str) -> str:
        """E.g. ``"above rest y-mode reaches zeta = 0.5 at web.dragScale x 2.29 (2.29; zeta
        rising with web.dragScale)"``."""
        if self.kind == "jump":
            return (f"{self.point} {self.axis}-mode zeta jumps across {self.level:g} between "
                    f"{parameter} = {self.bracket[0]:.4g} and {self.bracket[1]:.4g} (the "
                    "operating point moves with the parameter)")
        where = (f"{parameter} x {self.multiple:.3g}" if math.isfinite(self.multiple)
                 else f"{parameter} = {self.value:.4g}")
        return (f"{self.point} {self.axis}-mode reaches zeta = {self.level:g} at {where} "
                f"({self.value:.4g}; zeta {self.direction} with {parameter})")

    def to_dict(self) -> dict:
        return {**self.__dict__, "bracket": list(self.bracket),
                "poles": [{"re": p.real, "im": p.imag} for p in self.poles]}


@dataclass(frozen=True)
class RootLocus:
    """Poles of each operating point over a parameter's values.

    Attributes
    ----------
    parameter : str
    values : numpy.ndarray
        The parameter values, increasing.
    log : bool
        Whether the values are log-spaced (for plotting and crossing search).
    poles : dict of str to numpy.ndarray
        Per operating point, ``(len(values), 4)`` complex: the x-mode's two poles, then the
        y-mode's; NaN where the launch does not visit the point.
    zeta, wn : dict of str to numpy.ndarray
        Per operating point, ``(len(values), 2)``: the x- and y-mode's damping ratio and
        natural frequency (rad/s).
    reference_value : float
        The parameter's value in the reference design.
    reference_poles : dict of str to numpy.ndarray
        The poles of each point of the reference design (linearised at the reference value
        itself, which need not be one of `values`).
    crossings : list of Crossing
    reference_zeta, reference_wn : dict of str to numpy.ndarray
        Per operating point of the reference design, its x- and y-mode's damping ratio and
        natural frequency (rad/s), shape ``(2,)``.
    """

    parameter: str
    values: np.ndarray
    log: bool
    poles: dict
    zeta: dict
    wn: dict
    reference_value: float
    reference_poles: dict
    crossings: list = field(default_factory=list)
    reference_zeta: dict = field(default_factory=dict)
    reference_wn: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        def complex_rows(a):
            return [[None if not np.isfinite(p) else {"re": p.real, "im": p.imag} for p in row]
                    for row in a]

        def by_axis(pair):  # None: the reference launch does not visit the point
            return None if pair is None else {"x": float(pair[0]), "y": float(pair[1])}
        return {"parameter": self.parameter, "values": self.values.tolist(), "log": self.log,
                "reference_value": self.reference_value,
                "points": {name: {"poles": complex_rows(self.poles[name]),
                                  "zeta": {"x": self.zeta[name][:, 0].tolist(),
                                           "y": self.zeta[name][:, 1].tolist()},
                                  "wn": {"x": self.wn[name][:, 0].tolist(),
                                         "y": self.wn[name][:, 1].tolist()},
                                  "reference_poles": [
                                      {"re": p.real, "im": p.imag}
                                      for p in self.reference_poles.get(name, [])],
                                  "reference_zeta": by_axis(self.reference_zeta.get(name)),
                                  "reference_wn": by_axis(self.reference_wn.get(name))}
                           for name in self.poles},
                "crossings": [c.to_dict() | {"sentence": c.sentence(self.parameter)}
                              for c in self.crossings]}


def _base_values(base, fmu) -> dict:
    return params.resolve(fmu, base) if isinstance(base, str) else dict(base)


def _points_at(parameter: str, value: float, base_values: Mapping, fmu) -> dict:
    values = {**base_values, parameter: value}
    return {p.name: p for p in linearise(values, fmu=fmu)}


def poles_vs_parameter(parameter: str, values: Sequence[float], *, base="sim1",
                       fmu=None) -> dict[str, np.ndarray]:
    """The poles of each operating point at each value of one parameter.

    Parameters
    ----------
    parameter : str
        A Real parameter of the FMU, e.g. ``"tension.stiffnessScale"``.
    values : sequence of float
        Its values (each checked against the FMU's range).
    base : str or mapping
        A preset name or parameter values the other parameters keep (default ``"sim1"``).
    fmu : path, optional

    Returns
    -------
    dict of str to numpy.ndarray
        Operating point name (as ``linearise()`` names them) to a ``(len(values), 4)`` complex
        array: x-mode poles, then y-mode poles; NaN where the launch does not visit the point.
    """
    poles, *_ = _sample(parameter, values, _base_values(base, _fmu_path(fmu)), _fmu_path(fmu))
    return poles


def _sample(parameter, values, base_values, fmu, progress: Progress = SILENT):
    known = params.settable(fmu)
    if parameter not in known:
        raise SlingctlError(f"unknown parameter '{parameter}' (`slingctl params` lists them)")
    for v in values:
        params.check_value(known[parameter], v)
    per_value = []
    with progress.bar(len(values), "launch and linearise", unit="value") as bar:
        for v in values:
            per_value.append(_points_at(parameter, float(v), base_values, fmu))
            advance(bar)
    names = list(dict.fromkeys(name for points in per_value for name in points))
    n = len(per_value)
    poles = {name: np.full((n, 4), np.nan + 0j) for name in names}
    zeta = {name: np.full((n, 2), np.nan) for name in names}
    wn = {name: np.full((n, 2), np.nan) for name in names}
    ratio = {name: np.full((n, 2), np.nan) for name in names}
    for k, points in enumerate(per_value):
        for name, point in points.items():
            poles[name][k] = point.poles
            for j, axis in enumerate("xy"):
                mode = point.mode(axis)
                zeta[name][k, j], wn[name][k, j] = mode.zeta, mode.wn
                ratio[name][k, j] = _pair_ratio(mode)
    return poles, zeta, wn, ratio


def _pair_ratio(mode) -> float:
    """``-(p1 + p2) / (2 sqrt(p1 p2))`` of the mode's pair: its damping ratio while complex, on
    past 1 once real (NaN for a pole at 0 or poles of opposite signs)."""
    p1, p2 = mode.poles
    product = (p1 * p2).real
    return -(p1 + p2).real / (2.0 * math.sqrt(product)) if product > 0.0 else math.nan


def _crossings(parameter, values, log, ratio, levels, base_values, fmu, reference,
               refine: bool) -> list[Crossing]:
    found = []
    to_axis = np.log if log else (lambda v: v)
    from_axis = np.exp if log else (lambda u: u)
    for name, z in ratio.items():
        for j, axis in enumerate("xy"):
            for level in levels:
                d = z[:, j] - level
                for k in range(len(values) - 1):
                    if not (np.isfinite(d[k]) and np.isfinite(d[k + 1])) or \
                            (d[k] < 0.0) == (d[k + 1] < 0.0):
                        continue
                    lo, hi = to_axis(values[k]), to_axis(values[k + 1])
                    u = lo - d[k] * (hi - lo) / (d[k + 1] - d[k])  # linear first guess
                    kind, poles = "interpolated", ()
                    if refine:
                        u, kind, poles = _refine(parameter, name, j, level, lo, hi, from_axis,
                                                 base_values, fmu, u)
                    value = float(from_axis(u))
                    found.append(Crossing(name, axis, level, value,
                                          value / reference if reference else math.nan,
                                          "rising" if d[k + 1] > d[k] else "falling", kind,
                                          (float(values[k]), float(values[k + 1])), poles))
    return found


def _refine(parameter, name, j, level, lo, hi, from_axis, base_values, fmu, guess):
    """(axis value, kind, poles) of a crossing: ``"exact"`` where linearise() gives the level
    there (with the mode's poles), ``"jump"`` where zeta jumps across it (the point's state
    moves discontinuously with the parameter, as the regime points' middle-of-first-visit
    states do)."""
    def mode(u):
        points = _points_at(parameter, float(from_axis(u)), base_values, fmu)
        if name not in points:
            raise _Absent
        return points[name].mode("xy"[j])
    try:
        u = brentq(lambda u: _pair_ratio(mode(u)) - level, lo, hi,
                   xtol=CROSSING_RTOL * max(abs(lo), abs(hi), 1e-12))
        found = mode(u)
        if abs(_pair_ratio(found) - level) < JUMP_TOLERANCE:
            return u, "exact", tuple(found.poles)
        return u, "jump", ()
    except (_Absent, ValueError):  # the point vanishes in between
        return guess, "jump", ()


class _Absent(Exception):
    """The operating point is not visited at this parameter value."""


def root_locus(parameter: str, values: Sequence[float], *, base="sim1", fmu=None,
               log: bool = True, zeta_levels: Sequence[float] = ZETA_LEVELS,
               refine: bool = True, progress: Progress = SILENT) -> RootLocus:
    """The parameter root locus of every operating point, with its damping-ratio crossings.

    Parameters
    ----------
    parameter : str
        A Real parameter of the FMU.
    values : sequence of float
        Its values, increasing.
    base : str or mapping
        The reference design: a preset name or parameter values (default ``"sim1"``).
    fmu : path, optional
    log : bool
        Whether the values are log-spaced (crossings are searched in log of the value).
    zeta_levels : sequence of float
        Damping ratios whose crossings are reported.
    refine : bool
        Refine each crossing with Brent's method on ``linearise()`` (else interpolate).
    progress : Progress
        Where the launches are shown (default: nowhere).

    Returns
    -------
    RootLocus
    """
    path = _fmu_path(fmu)
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size < 2 or np.any(np.diff(values) <= 0):
        raise SlingctlError("a root locus needs at least two increasing parameter values")
    base_values = _base_values(base, path)
    poles, zeta, wn, ratio = _sample(parameter, values, base_values, path, progress)
    known = params.settable(path)[parameter]
    reference = float(base_values.get(parameter, known.start))
    progress("linearising the reference design")
    at_reference = _points_at(parameter, reference, base_values, path)
    modes = {name: [p.mode(axis) for axis in "xy"] for name, p in at_reference.items()}
    if refine:
        progress("locating the damping-ratio crossings (root finding)")
    crossings = _crossings(parameter, values, log, ratio, zeta_levels, base_values, path,
                           reference, refine)
    return RootLocus(parameter, values, log, poles, zeta, wn, reference,
                     {name: p.poles for name, p in at_reference.items()}, crossings,
                     {name: np.array([m.zeta for m in pair]) for name, pair in modes.items()},
                     {name: np.array([m.wn for m in pair]) for name, pair in modes.items()})
