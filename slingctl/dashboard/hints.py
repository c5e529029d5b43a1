"""Teaching mode's hint: the nearest design that meets every target, found by `slingctl design`.

A hint is one answer of :func:`slingctl.design.design_to_spec` for the challenge's targets
(:data:`.teaching.TARGETS` as requirements) over the three web knobs (radial and tension-line
stiffness, drag), from the page's design: the search converges (its answer meets every target
with a margin, so applying it leaves nothing to hint) and it may change every knob, the tension
line included. The hint says what the change buys and what it costs, target by target, and a
closest miss marks the targets it still misses. The search is bounded: a factorial grid of
:data:`SEARCH_GRID` values per knob and a refinement of bounded iterations (a few hundred
launches, a few seconds); the page runs it on request and the server remembers the last
:data:`CACHE_SIZE` answers.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from ..design import DesignResult, design_to_spec, parse_axes
from ..errors import SlingctlError
from ..requirements import METRICS, Requirement, parse_requirement
from . import teaching

#: Values per knob of the search's factorial grid (5**3 launches), then its refinement.
SEARCH_GRID = 5
#: Searches the server remembers (a pure function of the design).
CACHE_SIZE = 16
#: The knobs a hint may change, with what the page calls them.
KNOBS = teaching.HINT_CONTROLS


def requirements() -> list[Requirement]:
    """The challenge's targets as `slingctl design` requirements (``"overshoot<10%"``...)."""
    names = {column: name for name, (column, _) in METRICS.items()}
    out = []
    for target in teaching.TARGETS:
        out.append(parse_requirement(f"{names[target.metric]}<{target.limit * target.factor:g}"
                                     f"{target.unit}"))
    return out


@dataclass(frozen=True)
class Hint:
    """A search's answer for one design.

    Attributes
    ----------
    design : dict
        The design searched from (FMU parameters, SI).
    result : DesignResult
        The search's answer (or closest miss).
    seconds : float
        Server time of the search, s.
    error : str
        Why no search ran (a knob at 0 has no log multiples), else empty.
    """

    design: dict
    result: DesignResult | None
    seconds: float
    error: str = ""

    @property
    def point(self):
        """The suggested design (the answer, else the closest miss), or None."""
        if self.result is None:
            return None
        return self.result.answer or self.result.closest_miss

    @property
    def values(self) -> dict:
        """The knobs' suggested values ({} when nothing is suggested)."""
        return dict(self.point.values) if self.point is not None else {}

    @property
    def launches(self) -> int:
        """Launches the search ran (its grid and its refinement)."""
        return len(self.result.grid) + self.result.evaluations if self.result else 0

    def changes(self) -> list[tuple[str, float, float]]:
        """(label, old multiple, new multiple) of each knob the hint changes."""
        return [(label, float(self.design[name]), self.point.values[name])
                for name, label in KNOBS
                if self.point is not None and self.point.values[name] != self.design[name]]

    def effects(self, current) -> list[tuple[teaching.Target, float, float]]:
        """(target, this run's value, the suggestion's value) of every target, SI."""
        return [(t, float(getattr(current, t.metric)), self.point.metrics[t.metric])
                for t in teaching.TARGETS]

    def text(self, current) -> str:
        """What to change, what it buys, what it costs; ✘ on a target it still misses.

        Parameters
        ----------
        current : StepMetrics
            The page's run's metrics (the "before" of each target).
        """
        if self.error:
            return self.error
        if self.point is None:
            return "The search found no launch to suggest."
        feasible = self.result.answer is not None
        if feasible and not self.changes():
            return "This design already meets every target."
        change = ", ".join(f"{label} ×{old:g} → ×{new:g}" for label, old, new in self.changes())
        bought, cost = [], []
        for target, before, after in self.effects(current):
            mark = "" if teaching.meets(target, after) else " ✘"
            part = (f"{target.key} {target.shown(before, 2)} → {target.shown(after, 2)}"
                    f"{mark}")
            worse = math.isfinite(before) and (not math.isfinite(after) or after > before)
            (cost if worse else bought).append(part)
        head = ("Nearest design that meets every target" if feasible else
                "No design within ×0.1 to ×10 of each knob meets every target; the closest "
                "miss")
        trade = f"it buys {', '.join(bought) or 'nothing'}"
        if cost:
            trade += f" at the cost of {', '.join(cost)}"
        return (f"{head} ({self.point.distance:.2f} decades from this one): {change}; {trade}. "
                f"Search (slingctl design): {self.launches} launches, {self.seconds:.1f} s.")


def search(fmu: Path, design: Mapping) -> Hint:
    """The nearest design meeting every target from `design` (its knobs from ×0.1 to ×10).

    Parameters
    ----------
    fmu : pathlib.Path
        The web FMU (the search launches it with its own simulator).
    design : mapping
        The page's design: FMU parameters, SI (the stop time removed).

    Returns
    -------
    Hint
    """
    start = time.perf_counter()
    try:
        axes = parse_axes([name for name, _ in KNOBS], fmu, design)
    except SlingctlError as exc:
        return Hint(dict(design), None, 0.0, f"No hint: {exc}.")
    result = design_to_spec(requirements(), axes, dict(design), fmu=fmu, grid=SEARCH_GRID)
    return Hint(dict(design), result, time.perf_counter() - start)


class HintCache:
    """The last :data:`CACHE_SIZE` hints, by design."""

    def __init__(self) -> None:
        self._hints: OrderedDict = OrderedDict()

    @staticmethod
    def key(design: Mapping) -> tuple:
        return tuple(sorted(design.items()))

    def get(self, design: Mapping) -> Hint | None:
        """The remembered hint of `design`, or None."""
        return self._hints.get(self.key(design))

    def put(self, hint: Hint) -> Hint:
        self._hints[self.key(hint.design)] = hint
        self._hints.move_to_end(self.key(hint.design))
        while len(self._hints) > CACHE_SIZE:
            self._hints.popitem(last=False)
        return hint
