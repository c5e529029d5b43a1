"""Design to a specification: the nearest design that meets every requirement, feasibility maps,
and the launch/halt Pareto front.

Requirements (:mod:`slingctl.requirements`, ``"overshoot<10%"``, ``"settling_abs<40ms"``) are
on the step metrics of the nonlinear FMU launch as a sweep reads them
(:mod:`slingctl.sweep.evaluate`: final value the rest point, interpolated convention) and only
on launches that :mod:`slingctl.validity` accepts.

The search is in log multiples of the reference design: a design is ``z_i = log10(p_i /
p_i,ref)`` and its distance from the reference ``|z|`` (in decades). Each requirement's margin
is its slack over the limit, relative to the limit (``(limit - value) / |limit|`` for ``<``),
and a design is feasible when every requirement holds with a margin of at least the one asked
for (default :data:`DEFAULT_MARGIN`; launches read on a 0.1 ms grid). The steps:

1. a factorial grid of log multiples over the ranges, each value rounded to
   :data:`GRID_DIGITS` significant digits (so that a grid design prints as it was launched),
   run as one sweep (:func:`slingctl.sweep.run_sweep`);
2. from each of the nearest feasible grid designs, bisection along the ray from the reference
   to it (the first feasible point on the ray), then COBYLA (``scipy.optimize.minimize``) on
   ``|z|^2`` with the worst margin >= 0 as constraint and the ranges as bounds;
3. the nearest design whose launch was evaluated and met every requirement (the optimum) is
   rounded to the fewest significant digits of :data:`PRINTED_DIGITS` at which a rounding of
   it (each value down or up) was launched and is feasible: the answer, printed exactly as it
   was launched, so that typing it back reproduces the claim. With no feasible grid design,
   the closest miss (the largest worst margin, refined by Nelder-Mead) is reported instead,
   with what it misses.

Robustness: the answer (or the closest miss) and the reference are launched again under a
parameter tolerance (:class:`Robustness`, default +-5 % on the varied parameters, the ``2**n``
corners of the box; or Monte Carlo sets with a seed) through a sweep
(:mod:`slingctl.tolerance`), and each requirement's worst value is reported. With
``Robustness(required=True)`` (``--robust``) every design the search launches, the grid's too, is
launched with its tolerance sets and counts as feasible only when its worst case meets every
requirement with the margin: the search then finds the nearest robust design.

The Pareto front is the non-dominated set of the grid's designs (and the reference) in rise
time (launch) against settling time (halt), both minimised; designs whose two times agree
within the metrics' accuracy (:data:`DOMINANCE_RTOL`) are one point of it, listed once.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from decimal import ROUND_CEILING, ROUND_FLOOR, ROUND_HALF_EVEN, Decimal
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from scipy.optimize import minimize

from .errors import SlingctlError
from .fielddata import default_field_data_path
from .parameters import parse_assignment
from .progress import SILENT, Progress, advance
from .requirements import DEFAULT_MARGIN, METRICS, Requirement, value_text
from .simulator import Simulator
from .sweep import factorial
from .sweep.evaluate import LaunchSettings, evaluate
from .tolerance import DEFAULT_TOLERANCE, describe, sweep_evaluator, worst_cases

#: Default range of a varied parameter, as multiples of its reference value.
DEFAULT_MULTIPLES = (0.1, 10.0)
#: The two Pareto objectives (launch, halt): metric columns, both minimised.
PARETO_OBJECTIVES = ("rise_time", "settling_time_absolute")
#: The metrics a printed design leads with (requirement names, with the band each reads): the
#: settling time into 2 % of the step beside the one into +-1 body length (1.75 mm of the 12 mm
#: step, a band 7 times wider), whichever the requirements name.
LEADING_METRICS = (("settling_rel", "the 2 % band"), ("settling_abs", "+-1 body length"))
#: Output grid of the design launches, s: the metrics' read-off error is then below 4e-5 (times
#: relative, overshoot as a fraction of the step; :mod:`slingctl.sweep.evaluate`).
DESIGN_OUTPUT_INTERVAL = 1e-4
#: Significant digits of the grid's values.
GRID_DIGITS = 3
#: Significant digits tried for the answer, fewest first; beyond them the optimum's own values.
PRINTED_DIGITS = (3, 4, 5, 6)
#: Roundings of the optimum launched per number of digits, nearest the reference first.
MAX_ROUNDINGS = 16
#: Iteration limits of the refinement.
BISECTION_STEPS = 14
COBYLA_ITERATIONS = 80
#: Initial trust radii of the successive COBYLA runs, as fractions of the distance.
COBYLA_STEPS = (0.25, 0.05)
NEAREST_STARTS = 3
#: Extra margin (relative to each limit) of the design rounded when no rounding of the optimum
#: is feasible: a margin moves by about 2 per relative change of a stiffness or drag scale, so
#: 5 significant digits (5e-5 relative) move it by 1e-4.
ROUNDING_HEADROOM = 2e-4

@dataclass(frozen=True)
class Axis:
    """A varied parameter: its range and its reference value (both > 0)."""

    name: str
    low: float
    high: float
    reference: float

    def z_bounds(self) -> tuple[float, float]:
        return (math.log10(self.low / self.reference), math.log10(self.high / self.reference))


def parse_axes(texts: Sequence[str], fmu: Path, base: Mapping) -> list[Axis]:
    """The varied parameters of ``--vary NAME[=LO:HI]`` options.

    ``NAME`` alone ranges over :data:`DEFAULT_MULTIPLES` of its reference value; ``LO:HI`` are
    values in the parameter's unit. Each end is checked against the FMU's range; the reference
    value must be positive (a log multiple of 0 does not exist); no parameter twice.

    Parameters
    ----------
    texts : sequence of str
        ``NAME`` or ``NAME=LO:HI`` (values with optional units).
    fmu : pathlib.Path
        The web FMU (names, units and ranges).
    base : mapping
        The reference design's parameter values (SI).

    Returns
    -------
    list of Axis
    """
    from .paramrange import parse_range
    from .parameters import settable
    known = settable(fmu)
    axes = []
    for text in texts:
        name = text.split("=", 1)[0].strip()
        if name not in known:
            parse_assignment(f"{name}=0", fmu)  # raises the message with "did you mean"
        reference = float(base.get(name, known[name].start or 0.0))
        if not reference > 0.0:
            raise SlingctlError(f"{name} is {reference:g} in the reference design: log "
                                "multiples of it do not exist (vary a parameter with a "
                                "positive value)")
        if "=" not in text:
            low, high = (reference * m for m in DEFAULT_MULTIPLES)
            text = f"{name}={low!r}:{high!r}"
        span = parse_range(text, fmu, default_n=2, scale="log")
        axes.append(Axis(name, span.low, span.high, reference))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise SlingctlError(f"a parameter is varied twice: {', '.join(names)}")
    return axes


@dataclass(frozen=True)
class Robustness:
    """How a design's worst case under a parameter tolerance is evaluated
    (:mod:`slingctl.tolerance`), and whether the search requires it.

    Attributes
    ----------
    tolerance : float
        Each toleranced parameter from ``1 - tolerance`` to ``1 + tolerance`` times its value.
    parameters : tuple of str
        The toleranced parameters (empty: the varied ones).
    samples : int
        0: the corners; else that many Monte Carlo sets.
    seed : int
        Seed of the Monte Carlo sets.
    required : bool
        Whether a feasible design must meet every requirement in its worst case (``--robust``);
        otherwise the worst case is only reported, for the answer and the reference.
    """

    tolerance: float = DEFAULT_TOLERANCE
    parameters: tuple = ()
    samples: int = 0
    seed: int = 0
    required: bool = False

    def names(self, axes: Sequence[Axis]) -> list[str]:
        return list(self.parameters) or [a.name for a in axes]

    def options(self, axes: Sequence[Axis]) -> dict:
        """The keyword arguments of :func:`slingctl.tolerance.worst_cases`."""
        return {"tolerance": self.tolerance, "parameters": self.names(axes),
                "samples": self.samples, "seed": self.seed}

    def description(self, axes: Sequence[Axis]) -> str:
        return describe(self.names(axes), self.tolerance, samples=self.samples, seed=self.seed)


@dataclass(frozen=True)
class DesignPoint:
    """One evaluated design.

    Attributes
    ----------
    values : dict
        The varied parameters' values.
    multiples : dict
        Each over its reference value.
    distance : float
        ``|log10 multiples|``, decades from the reference.
    metrics : dict
        Each requirement's metric value, and the Pareto objectives.
    margins : dict
        Each requirement's margin (> 0 met), by its text.
    feasible : bool
        Valid launch and every requirement met with the margin asked for.
    valid : bool
        The launch ran and :mod:`slingctl.validity` accepted it.
    note : str
        Why a launch is not valid, or empty.
    worst_case : dict or None
        Its worst case under the tolerance (:func:`slingctl.tolerance.worst_cases`), when
        evaluated; with a required robustness `margins` and `feasible` are the worst case's.
    """

    values: dict
    multiples: dict
    distance: float
    metrics: dict
    margins: dict
    feasible: bool
    valid: bool
    note: str = ""
    worst_case: dict | None = None

    @property
    def worst_margin(self) -> float:
        return min(self.margins.values())

    def to_dict(self) -> dict:
        return {**self.__dict__, "worst_margin": self.worst_margin}


def _columns(requirements: Sequence[Requirement]) -> list[str]:
    return list(dict.fromkeys([r.column for r in requirements] + list(PARETO_OBJECTIVES)
                              + [METRICS[name][0] for name, _ in LEADING_METRICS]))


def _point(axes: Sequence[Axis], values: Mapping, row: Mapping,
           requirements: Sequence[Requirement], margin: float,
           worst: Mapping | None = None, required: bool = False) -> DesignPoint:
    """A launched design; with its worst case `worst` and `required`, its margins are the worst
    case's (the smaller of the nominal launch's and the worst over the tolerance)."""
    multiples = {a.name: float(values[a.name]) / a.reference for a in axes}
    distance = math.sqrt(sum(math.log10(m) ** 2 for m in multiples.values()))
    valid = row.get("status") == "ok" and bool(row.get("valid"))
    metrics = {c: _float(row.get(c)) for c in _columns(requirements)}
    margins = {r.text: (r.margin(metrics[r.column]) if valid else -1.0) for r in requirements}
    if required and worst is not None:
        margins = {t: min(m, worst["worst"][t]["margin"]) for t, m in margins.items()}
    feasible = valid and all(r.met(metrics[r.column]) and margins[r.text] >= margin
                             for r in requirements)
    if required and worst is not None:
        feasible = feasible and worst["met"]
    note = "" if valid else str(row.get("invalid_reason") or row.get("error") or "not valid")
    return DesignPoint({a.name: float(values[a.name]) for a in axes}, multiples, distance,
                       metrics, margins, feasible, valid, note, None if worst is None else
                       dict(worst))


def _float(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


class _Evaluator:
    """Single launches of designs given as log multiples or values, cached; every one kept."""

    def __init__(self, fmu: Path, base: Mapping, axes: Sequence[Axis],
                 requirements: Sequence[Requirement], margin: float, bar=None,
                 robustness: Robustness | None = None) -> None:
        self.sim = Simulator(fmu)
        self.settings = LaunchSettings(preset="sim1", overrides=dict(base),
                                       output_interval=DESIGN_OUTPUT_INTERVAL)
        self.axes, self.requirements, self.margin = list(axes), list(requirements), margin
        self.bar = bar
        self.robustness = robustness if robustness is not None and robustness.required else None
        self.tolerance_sweep = sweep_evaluator(dict(base), fmu=fmu,
                                               output_interval=DESIGN_OUTPUT_INTERVAL)
        self.cache: dict[tuple, DesignPoint] = {}

    def values(self, z: Sequence[float]) -> dict:
        return {a.name: float(f"{a.reference * 10.0 ** zi:.12g}") for a, zi in zip(self.axes, z)}

    def __call__(self, z: Sequence[float]) -> DesignPoint:
        z = [min(max(float(zi), lo), hi) for zi, (lo, hi) in
             zip(z, (a.z_bounds() for a in self.axes))]
        return self.at(self.values(z))

    def at(self, values: Mapping) -> DesignPoint:
        """The design with these values of the varied parameters, launched once."""
        key = tuple(values[a.name] for a in self.axes)
        if key not in self.cache:
            row = evaluate(self.sim, self.settings, values)
            worst = (None if self.robustness is None else
                     self.worst_cases([values], self.robustness)[0])
            self.cache[key] = _point(self.axes, values, row, self.requirements, self.margin,
                                     worst, required=worst is not None)
            advance(self.bar)
        return self.cache[key]

    def worst_cases(self, designs: Sequence[Mapping], robustness: Robustness) -> list[dict]:
        """The designs' worst cases under the tolerance, launched as one sweep in this
        process."""
        return worst_cases(designs, self.requirements, margin=self.margin,
                           evaluate=self.tolerance_sweep, **robustness.options(self.axes))

    def close(self) -> None:
        self.sim.close()


def significant(value: float, digits: int, direction: str = "nearest") -> float:
    """`value` rounded to `digits` significant digits, ``"down"``, ``"up"`` or ``"nearest"``.

    The rounding is decimal (of the value's shortest repr), so the result prints as it is.

    Examples
    --------
    >>> significant(1.48724, 3, "up"), significant(1.48724, 3, "down"), significant(0.0125, 2)
    (1.49, 1.48, 0.012)
    """
    if value == 0.0 or not math.isfinite(value):
        return value
    quantum = Decimal(1).scaleb(math.floor(math.log10(abs(value))) - digits + 1)
    mode = {"down": ROUND_FLOOR, "up": ROUND_CEILING, "nearest": ROUND_HALF_EVEN}[direction]
    return float(Decimal(repr(value)).quantize(quantum, rounding=mode))


def shown(value: float) -> str:
    """A design value as printed: every digit of the value the design launched (12 at most)."""
    return f"{value:.12g}"


def _roundings(point: DesignPoint, axes: Sequence[Axis], digits: int) -> list[dict]:
    """The designs with each of `point`'s values rounded down or up to `digits` significant
    digits, inside the axes' ranges, nearest the reference first (at most MAX_ROUNDINGS)."""
    options = [sorted({significant(point.values[a.name], digits, way) for way in ("down", "up")})
               for a in axes]
    designs = []
    for combination in itertools.product(*options):
        if all(a.low <= v <= a.high for a, v in zip(axes, combination)):
            distance = math.hypot(*(math.log10(v / a.reference) for a, v in zip(axes,
                                                                                combination)))
            designs.append((distance, dict(zip((a.name for a in axes), combination))))
    return [values for _, values in sorted(designs, key=lambda d: d[0])][:MAX_ROUNDINGS]


def _rounded_answer(evaluator: _Evaluator, optimum: DesignPoint) -> tuple[DesignPoint, int | None]:
    """The optimum rounded toward feasibility: (the design, its significant digits), the
    fewest digits of :data:`PRINTED_DIGITS` at which a rounding was launched and is feasible.
    Where two requirements hold the optimum between them (a thin wedge no rounding of each value
    down or up stays in), the same from the nearest design with :data:`ROUNDING_HEADROOM` more
    margin; ``(optimum, None)`` when none is (it prints with every digit)."""
    if optimum.distance == 0.0:  # the reference itself: nothing to type
        return optimum, None
    for start in (optimum, None):
        if start is None:
            target = evaluator.margin + ROUNDING_HEADROOM
            _cobyla(evaluator, _z(optimum, evaluator.axes), target, COBYLA_STEPS[-1:])
            start = _nearest_with(evaluator, target)
            if start is None:
                break
        for digits in PRINTED_DIGITS:
            for values in _roundings(start, evaluator.axes, digits):
                point = evaluator.at(values)
                if point.feasible:
                    return point, digits
    return optimum, None


@dataclass(frozen=True)
class DesignResult:
    """The answer of :func:`design_to_spec`.

    Attributes
    ----------
    requirements : list of Requirement
    axes : list of Axis
    reference : DesignPoint
        The reference design, evaluated.
    answer : DesignPoint or None
        The design to use (None: none in the ranges): the optimum rounded toward feasibility to
        `digits` significant digits and launched, or a nearer feasible grid design.
    closest_miss : DesignPoint or None
        When there is no answer: the design with the largest worst margin.
    grid : list of DesignPoint
        The grid's designs.
    evaluations : int
        Launches of the refinement (beyond the grid).
    margin : float
        The margin every requirement of a feasible design holds with (relative to its limit).
    optimum : DesignPoint or None
        The nearest feasible design the search found, with all its digits.
    digits : int or None
        Significant digits of the answer's values (None: the values as the search found them).
    robustness : Robustness
        The tolerance of the worst cases, and whether the search required them.
    """

    requirements: list
    axes: list
    reference: DesignPoint
    answer: DesignPoint | None
    closest_miss: DesignPoint | None
    grid: list
    evaluations: int
    margin: float = DEFAULT_MARGIN
    optimum: DesignPoint | None = None
    digits: int | None = None
    robustness: Robustness = Robustness()

    @property
    def feasible(self) -> bool:
        return self.answer is not None

    def sentence(self) -> str:
        """The answer in words: ``"the smallest change that meets the target is ..."``, with
        the design's values exactly as they were launched."""
        spec = ", ".join(r.text for r in self.requirements)
        robust = (f" in its worst case under {self.robustness.description(self.axes)}"
                  if self.robustness.required else "")
        if self.reference.feasible:
            return (f"the reference design already meets {spec}{robust} with a margin of "
                    f"{self.margin * 100:g} %: no change is needed")
        if self.answer is not None:
            values = ("values rounded to {} significant digits toward the requirements"
                      .format(self.digits) if self.digits else "values as the search found them")
            return (f"the smallest change that meets {spec}{robust} is "
                    f"{design_text(self.answer, self.axes)} ({self.answer.distance:.3g} decades "
                    f"from the reference; {_metric_text(self.answer, self.requirements)}; "
                    f"{values}, launched: every requirement met with a margin of "
                    f"{self.margin * 100:g} % of its limit"
                    + (" in every set of the tolerance)" if robust else ")"))
        miss = self.closest_miss
        ranges = ", ".join(f"{a.name} {a.low:g}..{a.high:g}" for a in self.axes)
        failing = [f"{r.text} (reaches {_reached(miss, r, robust != '')})"
                   for r in self.requirements if not miss.margins[r.text] >= self.margin]
        return (f"no design in the ranges ({ranges}) meets {spec}{robust} with a margin of "
                f"{self.margin * 100:g} %; the closest miss is {design_text(miss, self.axes)}, "
                f"which fails {'; '.join(failing) or 'validity: ' + miss.note}")

    def worst_case_sentence(self) -> str:
        """The worst case of the answer (or the closest miss) under the tolerance, in words: each
        requirement's worst value, met or missed, and where; "" when it was not evaluated."""
        point = self.answer or self.closest_miss
        if point is None or point.worst_case is None:
            return ""
        worst = point.worst_case
        verdict = (f"every requirement met with a margin of {self.margin * 100:g} % in every set"
                   if worst["met"] else f"not robust to +-{worst['tolerance'] * 100:g} %"
                   + ("" if self.robustness.required else
                      " (--robust finds the nearest design that is)"))
        invalid = (f"; {worst['invalid']} of the {worst['sets']} launches not valid "
                   f"({worst['note']})" if worst["invalid"] else "")
        return (f"worst case under {worst['description']}, launched as one sweep: "
                f"{verdicts(point, self.requirements, self.margin, worst=True)}{invalid}: "
                f"{verdict}")

    def to_dict(self) -> dict:
        return {"requirements": [r.__dict__ for r in self.requirements],
                "axes": [a.__dict__ for a in self.axes], "feasible": self.feasible,
                "sentence": self.sentence(), "margin": self.margin,
                "worst_case_sentence": self.worst_case_sentence(),
                "robustness": {**dataclasses.asdict(self.robustness),
                               **self.robustness.options(self.axes),
                               "description": self.robustness.description(self.axes)},
                "reference": self.reference.to_dict(),
                "answer": self.answer.to_dict() if self.answer else None,
                "answer_digits": self.digits,
                "optimum": self.optimum.to_dict() if self.optimum else None,
                "closest_miss": self.closest_miss.to_dict() if self.closest_miss else None,
                "grid_designs": len(self.grid),
                "grid_feasible": sum(p.feasible for p in self.grid),
                "evaluations": self.evaluations}


def design_text(point: DesignPoint, axes: Sequence[Axis]) -> str:
    """A design's values as launched, ``"web.dragScale = 1.95"``, with the multiple of the
    reference where the reference is not 1 (``"radial.E = 6.7e9 (x 1.49)"``)."""
    return ", ".join(f"{a.name} = {shown(point.values[a.name])}"
                     + ("" if a.reference == 1.0 else f" (x {point.multiples[a.name]:.4g})")
                     for a in axes)


def _metric_text(point: DesignPoint, requirements: Sequence[Requirement]) -> str:
    """The design's metrics: the settling times of :data:`LEADING_METRICS` first, each with its
    band, then the other requirements' metrics."""
    lead = [f"{name} {value_text(name, point.metrics[METRICS[name][0]])} to {band}"
            for name, band in LEADING_METRICS]
    rest = [f"{r.name} {value_text(r, point.metrics[r.column])}"
            for r in dict((r.name, r) for r in requirements).values()
            if r.name not in dict(LEADING_METRICS)]
    return ", ".join(lead + rest)


def verdicts(point: DesignPoint, requirements: Sequence[Requirement], margin: float, *,
             worst: bool = False) -> str:
    """Each requirement's metric value, met or missed with the margin, of the design's own
    launch or (`worst`) of its worst case under the tolerance, with the set that missed:
    ``"overshoot 13.1 % (missed, at radial.stiffnessScale x 1.05, ...), rise 9.97 ms (met)"``.
    """
    parts = []
    for r in requirements:
        if worst:
            entry = point.worst_case["worst"][r.text]
            value, slack = entry["value"], entry["margin"]
        else:
            value = point.metrics[r.column]
            slack = r.margin(value) if point.valid else -1.0
        met = r.met(value) and slack >= margin
        where = ("" if met or not worst else ", at the design itself" if entry["set"] == 0
                 else ", at " + ", ".join(f"{n} x {m:.4g}"
                                          for n, m in entry["multipliers"].items()))
        parts.append(f"{r.name} {_reached(point, r, worst)} ({'met' if met else 'missed'}"
                     f"{where})")
    return ", ".join(parts)


def _reached(point: DesignPoint, r: Requirement, worst: bool) -> str:
    """The value of `r`'s metric the design reaches: nominal, or its worst case."""
    if not worst:
        return value_text(r, point.metrics[r.column])
    value = point.worst_case["worst"][r.text]["value"]
    return (value_text(r, value) if math.isfinite(value) or point.worst_case["invalid"] == 0
            else "a launch that is not valid")


def _sweep(sets: Sequence[Mapping], base: Mapping, fmu: Path, axes: Sequence[Axis],
           requirements: Sequence[Requirement], workers: int | None, margin: float,
           progress: Progress = SILENT, robustness: Robustness | None = None) -> list[DesignPoint]:
    """The designs `sets` launched as one sweep; with a required `robustness`, their worst
    cases as a second one."""
    run = sweep_evaluator(dict(base), fmu=fmu, workers=workers, progress=progress.shown,
                          output_interval=DESIGN_OUTPUT_INTERVAL)
    rows = run(sets)
    worst: list = [None] * len(sets)
    if robustness is not None and robustness.required:
        progress(f"worst cases of the {len(sets)} designs: {robustness.description(axes)}")
        worst = worst_cases(sets, requirements, margin=margin, evaluate=run,
                            **robustness.options(axes))
    return [_point(axes, s, row, requirements, margin, w, required=w is not None)
            for s, row, w in zip(sets, rows, worst)]


def axis_values(axis: Axis, n: int) -> list[float]:
    """`n` log-spaced values from the axis's low to its high end, each rounded to
    :data:`GRID_DIGITS` significant digits (the ends inward, so they stay in the range), or to
    more where that many would not keep them increasing.

    Examples
    --------
    >>> axis_values(Axis("web.dragScale", 0.1, 10.0, 1.0), 5)
    [0.1, 0.316, 1.0, 3.16, 10.0]
    """
    exact = np.geomspace(axis.low, axis.high, n)
    for digits in range(GRID_DIGITS, 13):
        values = ([significant(axis.low, digits, "up")]
                  + [significant(float(v), digits) for v in exact[1:-1]]
                  + [significant(axis.high, digits, "down")])
        if all(a < b for a, b in zip(values, values[1:])):
            return values
    return [float(f"{v:.12g}") for v in exact]


def grid_designs(axes: Sequence[Axis], n: int) -> list[dict]:
    """The factorial grid of `n` log-spaced values per axis (:func:`axis_values`).

    Parameters
    ----------
    axes : sequence of Axis
        The varied parameters, from :func:`parse_axes`.
    n : int
        Values per axis, from each axis's low to its high end.

    Returns
    -------
    list of dict
        ``n ** len(axes)`` parameter sets (name to value, SI).
    """
    if n < 2:
        raise SlingctlError(f"a design grid needs at least 2 values per parameter, not {n}")
    return factorial({a.name: axis_values(a, n) for a in axes})


def _nearest_feasible(evaluator: _Evaluator, starts: Sequence[DesignPoint]) -> None:
    """Bisection towards the reference from each start, then COBYLA; results in the cache."""
    for start in starts:
        z_far = _z(start, evaluator.axes)
        lo, hi = 0.0, 1.0  # fraction of the ray: lo infeasible (the reference), hi feasible
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            if evaluator(mid * z_far).feasible:
                hi = mid
            else:
                lo = mid
        _cobyla(evaluator, hi * z_far, evaluator.margin, COBYLA_STEPS)


def _z(point: DesignPoint, axes: Sequence[Axis]) -> np.ndarray:
    return np.array([math.log10(point.multiples[a.name]) for a in axes])


def _nearest_with(evaluator: _Evaluator, target: float) -> DesignPoint | None:
    """The nearest evaluated feasible design whose every margin reaches `target`."""
    return min((p for p in evaluator.cache.values() if p.feasible and p.worst_margin >= target),
               key=lambda p: p.distance, default=None)


def _cobyla(evaluator: _Evaluator, z: np.ndarray, target: float, steps: Sequence[float]) -> None:
    """COBYLA on ``|z|^2`` from `z` with every margin >= `target` and the ranges as
    constraints, once per initial trust radius of `steps` (a fraction of the distance), each
    from the nearest design found so far that meets them; results in the cache."""
    # one constraint per requirement: each margin is smooth where the worst one has kinks
    constraints = [{"type": "ineq",
                    "fun": lambda z, text=r.text: evaluator(z).margins[text] - target}
                   for r in evaluator.requirements]
    for k, (low, high) in enumerate(a.z_bounds() for a in evaluator.axes):
        constraints += [{"type": "ineq", "fun": lambda z, k=k, low=low: z[k] - low},
                        {"type": "ineq", "fun": lambda z, k=k, high=high: high - z[k]}]
    for rho in steps:
        minimize(lambda z: float(np.dot(z, z)), z, method="COBYLA", constraints=constraints,
                 options={"rhobeg": rho * max(float(np.linalg.norm(z)), 0.1),
                          "maxiter": COBYLA_ITERATIONS, "tol": 1e-5})
        best = _nearest_with(evaluator, target)
        if best is not None:
            z = _z(best, evaluator.axes)


def _closest_miss(evaluator: _Evaluator, start: DesignPoint) -> None:
    z0 = _z(start, evaluator.axes)
    minimize(lambda z: -evaluator(z).worst_margin, z0, method="Nelder-Mead",
             options={"maxfev": 60, "xatol": 1e-3, "fatol": 1e-4,
                      "initial_simplex": np.vstack([z0, z0 + 0.1 * np.eye(len(z0))])})


def design_to_spec(requirements: Sequence[Requirement], axes: Sequence[Axis], base: Mapping, *,
                   fmu, grid: int = 9, workers: int | None = None, refine: bool = True,
                   margin: float = DEFAULT_MARGIN, robustness: Robustness | None = None,
                   progress: Progress = SILENT) -> DesignResult:
    """The nearest design (in log multiples) meeting every requirement, or the closest miss,
    with the worst case of it and of the reference under a parameter tolerance.

    Parameters
    ----------
    requirements : sequence of Requirement
    axes : sequence of Axis
        The varied parameters with their ranges.
    base : mapping
        The reference design's parameter values.
    fmu : path
    grid : int
        Values per axis of the factorial grid.
    workers : int, optional
        Processes of the grid sweep.
    refine : bool
        Refine from the grid (bisection and COBYLA, or Nelder-Mead for a miss).
    margin : float
        Every requirement must hold with this slack, relative to its limit (0.01: a 10 %
        overshoot limit is met at 9.9 % or less).
    robustness : Robustness, optional
        The tolerance of the worst cases (default +-5 % corners of the varied parameters);
        with ``required``, a feasible design meets every requirement with the margin in its
        worst case, so the search finds the nearest robust design.
    progress : Progress
        Where the steps and the launches are shown (default: nowhere).

    Returns
    -------
    DesignResult
    """
    robustness = Robustness() if robustness is None else robustness
    if not requirements:
        raise SlingctlError("give at least one requirement")
    if not axes:
        raise SlingctlError("give at least one parameter to vary")
    if not 0.0 <= margin < 1.0:
        raise SlingctlError(f"the margin is a fraction of each limit from 0 to below 1, not "
                            f"{margin:g}")
    sets = grid_designs(axes, grid)
    progress(f"launching the {len(sets)} designs of the grid")
    points = _sweep(sets, base, fmu, axes, requirements, workers, margin, progress, robustness)
    progress("refining from the nearest feasible grid designs" if any(p.feasible for p in points)
             else "looking for the closest miss")
    with progress.bar(None, "refinement") as bar:
        evaluator = _Evaluator(fmu, base, axes, requirements, margin, bar, robustness)
        try:
            reference = evaluator([0.0] * len(axes))
            feasible = sorted((p for p in points if p.feasible), key=lambda p: p.distance)
            if refine and feasible and not reference.feasible:
                _nearest_feasible(evaluator, feasible[:NEAREST_STARTS])
            elif refine and not feasible:
                _closest_miss(evaluator, max(points, key=lambda p: p.worst_margin))
            evaluated = points + list(evaluator.cache.values())
            candidates = [p for p in evaluated if p.feasible]
            optimum = min(candidates, key=lambda p: p.distance) if candidates else None
            answer, digits = (_rounded_answer(evaluator, optimum) if optimum is not None
                              else (None, None))
            nearer = [p for p in points if p.feasible and answer is not None
                      and p.distance < answer.distance]
            if nearer:  # a grid design (as launched: few digits) nearer than the rounded optimum
                answer, digits = min(nearer, key=lambda p: p.distance), None
            miss = None if answer else max(evaluated, key=lambda p: (p.worst_margin, -p.distance))
            progress(f"worst case of the answer: {robustness.description(axes)}")
            reference, answer, miss = _with_worst_cases(evaluator, robustness,
                                                        (reference, answer, miss))
        finally:
            evaluator.close()
    return DesignResult(list(requirements), list(axes), reference, answer, miss, points,
                        len(evaluator.cache), margin, optimum, digits, robustness)


def _with_worst_cases(evaluator: _Evaluator, robustness: Robustness,
                      points: Sequence[DesignPoint | None]) -> list[DesignPoint | None]:
    """`points` (None stays None), each with its worst case under the tolerance (a required
    robustness has evaluated it already), launched as one sweep."""
    todo = {tuple(p.values.values()): p.values for p in points
            if p is not None and p.worst_case is None}
    worst = dict(zip(todo, evaluator.worst_cases(list(todo.values()), robustness)))
    return [p if p is None or p.worst_case is not None else
            dataclasses.replace(p, worst_case=worst[tuple(p.values.values())]) for p in points]


# ---- feasibility maps -------------------------------------------------------------------------


@dataclass(frozen=True)
class FeasibilityMap:
    """The worst requirement margin over a grid of two varied parameters, the others fixed.

    Attributes
    ----------
    x_name, y_name : str
    x_values, y_values : numpy.ndarray
    worst_margin : numpy.ndarray
        ``(len(x_values), len(y_values))``; > 0 where every requirement is met.
    feasible : numpy.ndarray of bool
    valid : numpy.ndarray of bool
        Whether each launch ran and :mod:`slingctl.validity` accepted it.
    fixed : dict
        The other varied parameters' values.
    """

    x_name: str
    y_name: str
    x_values: np.ndarray
    y_values: np.ndarray
    worst_margin: np.ndarray
    feasible: np.ndarray
    valid: np.ndarray
    fixed: dict

    def to_dict(self) -> dict:
        return {"x": self.x_name, "y": self.y_name, "x_values": self.x_values.tolist(),
                "y_values": self.y_values.tolist(), "worst_margin": self.worst_margin.tolist(),
                "feasible": self.feasible.tolist(), "valid": self.valid.tolist(),
                "fixed": self.fixed}


def feasibility_maps(requirements: Sequence[Requirement], axes: Sequence[Axis], base: Mapping,
                     at: Mapping, *, fmu, n: int = 13, workers: int | None = None,
                     margin: float = DEFAULT_MARGIN, robustness: Robustness | None = None,
                     progress: Progress = SILENT) -> list[FeasibilityMap]:
    """A map for each pair of `axes`, the other varied parameters at their values in `at`.

    Parameters
    ----------
    requirements : sequence of Requirement
        From :func:`slingctl.requirements.parse_requirement`.
    axes : sequence of Axis
        The varied parameters (at least two).
    base : mapping
        The reference design's parameter values (SI).
    at : mapping
        Values of the varied parameters not on a map's axes (e.g. the answer's).
    fmu : pathlib.Path
        The web FMU.
    n : int
        Log-spaced values per axis of a map.
    workers : int, optional
        Processes of the sweep.
    margin, robustness
        As for :func:`design_to_spec` (a required robustness maps the worst cases' margins).
    progress : Progress
        Where the launches are shown (default: nowhere).

    Returns
    -------
    list of FeasibilityMap
        One per pair of axes.
    """
    maps = []
    for a, b in itertools.combinations(axes, 2):
        progress(f"feasibility map {a.name} x {b.name}: {n * n} launches")
        xs, ys = np.geomspace(a.low, a.high, n), np.geomspace(b.low, b.high, n)
        fixed = {c.name: float(at[c.name]) for c in axes if c.name not in (a.name, b.name)}
        sets = [{a.name: float(x), b.name: float(y), **fixed} for x in xs for y in ys]
        points = _sweep(sets, base, fmu, axes, requirements, workers, margin, progress,
                        robustness)
        worst = np.array([p.worst_margin for p in points]).reshape(n, n)
        ok = np.array([p.feasible for p in points]).reshape(n, n)
        valid = np.array([p.valid for p in points]).reshape(n, n)
        maps.append(FeasibilityMap(a.name, b.name, xs, ys, worst, ok, valid, fixed))
    return maps


# ---- the Pareto front -------------------------------------------------------------------------


#: Relative tolerance of the front: objectives that agree to this are equal. It is the metrics'
#: accuracy: the grid's launches are read as events on the solver's output, which agree with a
#: 1e-12-tolerance reference integration to 3.9e-7 relative at worst (target 1e-6;
#: bench/bench_metric_accuracy.py, the README's speed table); designs the objectives cannot tell
#: apart (the rise time of webs that differ only in the tension line, slack during the rise,
#: agrees to ~2e-11 s) are ties.
DOMINANCE_RTOL = 1e-6


def _slack(a: np.ndarray, b: np.ndarray, rtol: float) -> np.ndarray:
    return rtol * np.maximum(np.abs(a), np.abs(b))


def dominates(a, b, rtol: float = DOMINANCE_RTOL) -> bool:
    """Whether objectives `a` dominate `b` (all minimised): no worse in every objective and
    better in one, beyond the relative tolerance `rtol`.

    Parameters
    ----------
    a, b : array_like
        Objective values of two designs, in the same units.
    rtol : float
        Relative differences below this are ties.

    Returns
    -------
    bool

    Examples
    --------
    >>> dominates([9.0, 30.0], [9.5, 30.0]), dominates([9.0, 40.0], [9.5, 30.0])
    (True, False)
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    slack = _slack(a, b, rtol)
    return bool(np.all(a <= b + slack) and np.any(a < b - slack))


def ties(a, b, rtol: float = DOMINANCE_RTOL) -> bool:
    """Whether objectives `a` and `b` are equal within the relative tolerance `rtol`.

    Examples
    --------
    >>> ties([4.247e-3, 4.693e-3], [4.247e-3 + 2e-11, 4.693e-3]), ties([1.0], [1.001])
    (True, False)
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return bool(np.all(np.abs(a - b) <= _slack(a, b, rtol)))


def non_dominated(objectives, rtol: float = DOMINANCE_RTOL) -> np.ndarray:
    """Boolean mask of the rows of `objectives` (all minimised) that no other row dominates
    (:func:`dominates`). Rows with a NaN are never on the front.

    Parameters
    ----------
    objectives : array_like
        ``(designs, objectives)``.
    rtol : float
        Relative tolerance of dominance.

    Returns
    -------
    numpy.ndarray of bool
        One entry per row.

    Examples
    --------
    >>> non_dominated([[9.0, 40.0], [10.0, 30.0], [10.5, 35.0]])
    array([ True,  True, False])
    """
    f = np.asarray(objectives, dtype=float)
    finite = np.all(np.isfinite(f), axis=1)
    rows = np.flatnonzero(finite)
    return np.array([bool(finite[i]) and not any(dominates(f[j], f[i], rtol) for j in rows
                                                 if j != i) for i in range(len(f))], dtype=bool)


def tie_groups(objectives, rows, rtol: float = DOMINANCE_RTOL) -> list[list[int]]:
    """`rows` of `objectives` in groups of ties: each row joins the first group whose first
    row it ties with (:func:`ties`), in the order given, else starts one.

    Parameters
    ----------
    objectives : array_like
        ``(designs, objectives)``.
    rows : sequence of int
        The rows to group (e.g. the non-dominated ones), first of each group first.
    rtol : float
        Relative tolerance of a tie.

    Returns
    -------
    list of list of int
        The groups, in the order of their first rows; every row of a group ties with its first.

    Examples
    --------
    >>> tie_groups([[1.0, 5.0], [2.0, 3.0], [1.0, 5.0 + 1e-9]], [0, 1, 2])
    [[0, 2], [1]]
    """
    f = np.asarray(objectives, dtype=float)
    groups: list[list[int]] = []
    for row in rows:
        group = next((g for g in groups if ties(f[g[0]], f[row], rtol)), None)
        if group is None:
            groups.append([int(row)])
        else:
            group.append(int(row))
    return groups


@dataclass(frozen=True)
class ParetoFront:
    """The launch/halt trade-off over the design grid.

    Attributes
    ----------
    designs : list of DesignPoint
        Every valid design of the grid with both objectives, then the reference unless it is
        one of the grid's.
    objectives : numpy.ndarray
        ``(len(designs), 2)``: rise time and settling time, s.
    front : numpy.ndarray of int
        Indices of the front's distinct designs: one per group of non-dominated designs whose
        objectives tie within :data:`DOMINANCE_RTOL` (the one nearest the reference).
    placed : dict of str to numpy.ndarray
        Named designs (reference, Simulation 2, the field fit) and their two objectives.
    dominated_by : dict of str to int
        For each placed design, how many of the front's distinct designs dominate it (0: on
        the front).
    tied : dict of int to list of int
        For each index of `front`, every non-dominated design that ties with it (itself first).
    """

    designs: list
    objectives: np.ndarray
    front: np.ndarray
    placed: dict
    dominated_by: dict
    tied: dict

    @property
    def non_dominated(self) -> int:
        """How many designs are non-dominated, ties counted one by one."""
        return sum(len(group) for group in self.tied.values())

    def order(self) -> np.ndarray:
        """`front` by rise time."""
        return self.front[np.argsort(self.objectives[self.front, 0], kind="stable")]

    def to_dict(self) -> dict:
        return {"objectives": list(PARETO_OBJECTIVES), "tie_rtol": DOMINANCE_RTOL,
                "front": [{**self.designs[i].values, "rise_time": self.objectives[i, 0],
                           "settling_time_absolute": self.objectives[i, 1],
                           "ties": [self.designs[j].values for j in self.tied[i][1:]]}
                          for i in self.order()],
                "non_dominated": self.non_dominated,
                "placed": {name: {"rise_time": float(v[0]), "settling_time_absolute":
                                  float(v[1]), "dominated_by": self.dominated_by[name]}
                           for name, v in self.placed.items()},
                "designs": len(self.designs)}


def tie_text(front: ParetoFront, index: int, axes: Sequence[Axis]) -> str:
    """What the designs tied with front design `index` share and where they differ:
    ``"9 designs, tension.stiffnessScale 0.1 to 10"``, or "" for a design alone."""
    group = [front.designs[j] for j in front.tied[index]]
    if len(group) == 1:
        return ""
    spread = [f"{a.name} {shown(min(v))} to {shown(max(v))}" for a in axes
              if len(set(v := [p.values[a.name] for p in group])) > 1]
    return f"{len(group)} designs tied within {DOMINANCE_RTOL:g}, " + ", ".join(spread)


def _objectives(point: DesignPoint) -> np.ndarray:
    return np.array([point.metrics[c] for c in PARETO_OBJECTIVES], dtype=float)


def pareto_front(grid: Sequence[DesignPoint], reference: DesignPoint,
                 placed: Mapping[str, DesignPoint]) -> ParetoFront:
    """The non-dominated designs of `grid` and the reference, with `placed` designs on it.

    Parameters
    ----------
    grid : sequence of DesignPoint
        The evaluated designs.
    reference : DesignPoint
        The reference design.
    placed : mapping of str to DesignPoint
        Named designs to place on the picture (e.g. Simulation 2, the answer).

    Returns
    -------
    ParetoFront
    """
    in_grid = any(p.values == reference.values for p in grid)
    designs = [p for p in list(grid) + ([] if in_grid else [reference])
               if p.valid and np.all(np.isfinite(_objectives(p)))]
    if not designs:
        raise SlingctlError("no valid design of the grid both rises and settles: no front")
    objectives = np.array([_objectives(p) for p in designs])
    nearest_first = sorted(np.flatnonzero(non_dominated(objectives)),
                           key=lambda i: designs[i].distance)
    groups = tie_groups(objectives, nearest_first)
    front = np.array([g[0] for g in groups], dtype=int)
    best = objectives[front]
    where = {name: _objectives(p) for name, p in placed.items()}
    dominated_by = {name: sum(dominates(b, v) for b in best) for name, v in where.items()}
    return ParetoFront(designs, objectives, front, where, dominated_by,
                       {g[0]: g for g in groups})


def _field_fit(fmu: Path, field) -> dict:
    """Parameter values of the least-squares fit of Kr, Kt, Cw and x0 to a field recording."""
    from .analysis.field import load_field
    from .analysis.fit import DEFAULT_PARAMETERS, PAPER_PRESET, paper_values
    from .analysis.fitting import DisplacementModel, fit, fit_parameters
    from .analysis.runs import Launcher
    measured = load_field(field)
    with Launcher(PAPER_PRESET, fmu=fmu, output_interval=5e-4) as launcher:
        model = DisplacementModel(launcher, fit_parameters(DEFAULT_PARAMETERS), measured.t)
        result = fit(model, measured.y, paper_values(launcher, DEFAULT_PARAMETERS))
        return launcher.values(model.overrides(result.values))


def placed_designs(fmu: Path, base: Mapping, axes: Sequence[Axis],
                   requirements: Sequence[Requirement], *, field=None,
                   margin: float = DEFAULT_MARGIN) -> dict:
    """The reference's companions on the front: Simulation 2 and the design fitted to the field
    recording (:mod:`slingctl.analysis.fit`: Kr, Kt, Cw and x0 by least squares). `field` is a
    recording's path; default the shared one, and without it (an installed package outside
    the checkout) no field fit.

    Parameters
    ----------
    fmu : pathlib.Path
        The web FMU.
    base : mapping
        The reference design's parameter values (SI).
    axes : sequence of Axis
        The varied parameters, from :func:`parse_axes`.
    requirements : sequence of Requirement
        From :func:`slingctl.requirements.parse_requirement`.
    field : path, optional
        The field recording.
    margin : float
        As for :func:`design_to_spec`.

    Returns
    -------
    dict of str to DesignPoint
    """
    from .parameters import resolve
    designs = {"Simulation 2": resolve(fmu, "sim2")}
    if field is not None or default_field_data_path().is_file():
        designs["field fit"] = _field_fit(fmu, field)
    placed = {}
    with Simulator(fmu) as sim:
        for name, values in designs.items():
            settings = LaunchSettings(preset="sim1", overrides=dict(values),
                                      output_interval=DESIGN_OUTPUT_INTERVAL)
            row = evaluate(sim, settings, {})
            full = {a.name: float(values.get(a.name, a.reference)) for a in axes}
            placed[name] = _point(axes, full, row, requirements, margin)
    return placed


def design_and_front(requirements: Sequence[Requirement], axes: Sequence[Axis], base: Mapping,
                     *, fmu, grid: int = 9, workers: int | None = None, refine: bool = True,
                     pareto: bool = True, field=None, margin: float = DEFAULT_MARGIN,
                     robustness: Robustness | None = None, progress: Progress = SILENT
                     ) -> tuple[DesignResult, ParetoFront | None]:
    """:func:`design_to_spec`, then the Pareto front of its grid with the reference, the answer,
    Simulation 2 and the field-fitted design placed on it (None without `pareto`).

    Parameters
    ----------
    requirements : sequence of Requirement
        From :func:`slingctl.requirements.parse_requirement`.
    axes : sequence of Axis
        The varied parameters, from :func:`parse_axes`.
    base : mapping
        The reference design's parameter values (SI).
    fmu : pathlib.Path
        The web FMU.
    grid, workers, refine, margin, robustness, progress
        As for :func:`design_to_spec`.
    pareto : bool
        Whether to compute the front.
    field : path, optional
        The field recording for the fitted design.

    Returns
    -------
    tuple of (DesignResult, ParetoFront or None)
    """
    result = design_to_spec(requirements, axes, base, fmu=fmu, grid=grid, workers=workers,
                            refine=refine, margin=margin, robustness=robustness,
                            progress=progress)
    if not pareto:
        return result, None
    placed = {"reference": result.reference}
    if result.answer is not None and not result.reference.feasible:
        placed["nearest feasible design"] = result.answer
    progress("placing Simulation 2 and the field fit on the Pareto front")
    placed.update(placed_designs(fmu, base, axes, requirements, field=field, margin=margin))
    return result, pareto_front(result.grid, result.reference, placed)


def front_summary(front: ParetoFront) -> str:
    """The front's size in words: ``"7 distinct designs (15 of 432 non-dominated; ...)"``."""
    return (f"{len(front.front)} distinct designs ({front.non_dominated} of {len(front.designs)} "
            f"designs non-dominated; times that agree within {DOMINANCE_RTOL:g} relative, the "
            "metrics' accuracy, are one design)")


def front_sentences(front: ParetoFront) -> list[str]:
    """Where each placed design sits on the front, in words.

    Parameters
    ----------
    front : ParetoFront
        From :func:`pareto_front`.

    Returns
    -------
    list of str
        One sentence per placed design.
    """
    lines = []
    for name, (rise, settling) in front.placed.items():
        where = ("on the front" if front.dominated_by[name] == 0 else
                 f"dominated by {front.dominated_by[name]} of the {len(front.front)} distinct "
                 "front designs")
        lines.append(f"{name}: rise {rise * 1e3:.3g} ms, settling {settling * 1e3:.3g} ms, "
                     f"{where}")
    return lines
