"""Requirements on a launch's step metrics, read from text: one parser for every command.

A requirement is ``METRIC OP LIMIT[UNIT]`` (``"overshoot<10%"``, ``"settling_abs<40ms"``,
``"rise<=10ms"``); `slingctl design`, `slingctl report --require` and the fractions of other
options (`design --margin`, `closedloop --target`) are read here. A fraction (overshoot,
undershoot, a margin) is written with ``%`` or as a plain fraction; a plain number above 1 is
refused, since ``overshoot<10`` would mean 1000 % where 10 % was almost surely meant.
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass

from .errors import SlingctlError

#: Requirement names: (metric column, kind of quantity).
METRICS = {"overshoot": ("overshoot", "fraction"), "undershoot": ("undershoot", "fraction"),
           "rise": ("rise_time", "time"), "peak_time": ("peak_time", "time"),
           "settling_abs": ("settling_time_absolute", "time"),
           "settling_rel": ("settling_time_relative", "time"),
           "settling_paper": ("settling_time_paper", "time"), "peak": ("peak", "length")}
UNITS = {"fraction": {"": 1.0, "%": 0.01}, "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6},
         "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6}}

#: By default a design meets a requirement when it holds with this slack relative to its limit,
#: so that it still holds when the launch is read on another output grid (the read-off error
#: is below 4e-5, :mod:`slingctl.sweep.evaluate`): a 10 % overshoot limit is met at 9.98 %.
DEFAULT_MARGIN = 2e-3

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
_REQUIREMENT = re.compile(rf"^\s*([a-z_]+)\s*(<=|>=|<|>)\s*{_NUMBER}\s*([a-z%]*)\s*$")
_FRACTION = re.compile(rf"^\s*{_NUMBER}\s*(%?)\s*$")


@dataclass(frozen=True)
class Requirement:
    """One requirement on a launch metric.

    Attributes
    ----------
    text : str
        As given, e.g. ``"overshoot<10%"``.
    name : str
        Its metric name (a key of :data:`METRICS`).
    column : str
        The step-metrics column it reads.
    op : str
        ``<``, ``<=``, ``>`` or ``>=``.
    limit : float
        In SI units (a fraction for overshoot).
    """

    text: str
    name: str
    column: str
    op: str
    limit: float

    def margin(self, value: float) -> float:
        """Slack over the limit relative to it (> 0 met); -1 for a metric that does not exist."""
        if value is None or not math.isfinite(value):
            return -1.0
        scale = abs(self.limit) or 1.0
        return (self.limit - value) / scale if self.op[0] == "<" else (value - self.limit) / scale

    def met(self, value: float) -> bool:
        """Whether `value` (SI) meets the requirement exactly (no margin)."""
        if value is None or not math.isfinite(value):
            return False
        return {"<": value < self.limit, "<=": value <= self.limit, ">": value > self.limit,
                ">=": value >= self.limit}[self.op]


def _ambiguous(subject: str, number: str, as_percent: str, as_fraction: str) -> SlingctlError:
    """The refusal of a unitless fraction above 1, asking for ``%``."""
    return SlingctlError(f"{subject} is ambiguous: {number} without a unit is a fraction, i.e. "
                         f"{float(number) * 100:g} %: write {as_percent} for percent (or the "
                         f"fraction, {as_fraction})")


def parse_requirement(text: str) -> Requirement:
    """``METRIC OP NUMBER[UNIT]`` as a :class:`Requirement`.

    Metrics: overshoot, undershoot (``%`` or a fraction of at most 1), rise, peak_time,
    settling_abs (the +-1 body length band), settling_rel (2 %), settling_paper (s, ms, us),
    peak (m, mm).

    Parameters
    ----------
    text : str
        E.g. ``"overshoot<10%"``, ``"settling_abs<40ms"``.

    Returns
    -------
    Requirement
        With its limit in SI units (a fraction for overshoot).

    Raises
    ------
    SlingctlError
        For text that does not parse, an unknown metric, a unit the metric does not take, or
        a unitless fraction limit above 1 (``overshoot<10``: 10 % written without its ``%``).

    Examples
    --------
    >>> r = parse_requirement("settling_abs<40ms")
    >>> r.column, r.op, round(r.limit, 6)
    ('settling_time_absolute', '<', 0.04)
    >>> parse_requirement("overshoot<0.1").limit == parse_requirement("overshoot<10%").limit
    True
    """
    match = _REQUIREMENT.match(text.lower())
    if not match:
        raise SlingctlError(f"cannot read the requirement '{text}': write METRIC<LIMIT, e.g. "
                            "overshoot<10% or settling_abs<40ms")
    name, op, number, unit = match.groups()
    if name not in METRICS:
        raise SlingctlError(f"unknown metric '{name}' in the requirement '{text}' (metrics: "
                            f"{', '.join(METRICS)})")
    column, kind = METRICS[name]
    if unit not in UNITS[kind]:
        raise SlingctlError(f"'{unit or 'no unit'}' is not a unit of {name} in '{text}' "
                            f"(use {', '.join(u or 'none' for u in UNITS[kind])})")
    if kind == "fraction" and not unit and abs(float(number)) > 1.0:
        raise _ambiguous(f"the requirement '{text.strip()}'", number, f"{name}{op}{number}%",
                         f"{name}{op}{float(number) / 100:g}")
    return Requirement(text.strip(), name, column, op, float(number) * UNITS[kind][unit])


def parse_fraction(text: str, what: str) -> float:
    """A fraction written with ``%`` (``"10%"``) or plainly (``"0.1"``), as a fraction.

    Parameters
    ----------
    text : str
        The value as given.
    what : str
        What it is, for the messages (e.g. ``"--margin"``).

    Returns
    -------
    float

    Raises
    ------
    SlingctlError
        For text that is not a number with an optional ``%``, and for a plain number above 1
        (ambiguous: ``10`` would be 1000 %).

    Examples
    --------
    >>> parse_fraction("0.5%", "--margin"), parse_fraction("0.005", "--margin")
    (0.005, 0.005)
    """
    match = _FRACTION.match(str(text))
    if not match:
        raise SlingctlError(f"{what}: '{text}' is not a fraction (write e.g. 10% or 0.1)")
    number, percent = match.groups()
    if not percent and abs(float(number)) > 1.0:
        raise _ambiguous(f"{what} {text.strip()}", number, f"{number}%",
                         f"{float(number) / 100:g}")
    return float(number) * (0.01 if percent else 1.0)


def fraction_type(option: str, positive: bool = False):
    """An argparse ``type=`` for an option holding a fraction from 0 (excluded if `positive`)
    to below 1, written with ``%`` or plainly (:func:`parse_fraction`).

    A bad value is an argparse usage error: one line, exit status 2.
    """
    def convert(text: str) -> float:
        try:
            value = parse_fraction(text, option)
        except SlingctlError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        if not (0.0 < value if positive else 0.0 <= value) or not value < 1.0:
            raise argparse.ArgumentTypeError(
                f"{option} must be {'above' if positive else 'from'} 0 % and below 100 %, "
                f"not {text.strip()}")
        return value
    convert.__name__ = "fraction"
    convert.unit = "1"  # a quantity option (see slingctl.units.quantity_type)
    return convert


def value_text(r: Requirement | str, value: float) -> str:
    """A metric's value as text in its natural unit (%, ms, mm).

    Parameters
    ----------
    r : Requirement or str
        The requirement whose metric `value` is, or the metric's name (a key of
        :data:`METRICS`, e.g. ``"settling_rel"``).
    value : float
        In SI units (a fraction for overshoot).

    Returns
    -------
    str

    Examples
    --------
    >>> value_text("settling_rel", 0.07467), value_text(parse_requirement("overshoot<10%"), 0.0997)
    ('74.67 ms', '9.97 %')
    """
    if not math.isfinite(value):
        return "none: the launch never settles or the metric does not exist"
    kind = METRICS[r if isinstance(r, str) else r.name][1]
    return {"fraction": f"{value * 100:.4g} %", "time": f"{value * 1e3:.4g} ms",
            "length": f"{value * 1e3:.4g} mm"}[kind]
