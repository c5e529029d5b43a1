"""Teaching mode, the numbers: the design challenge's targets, what each implies for an
equivalent second-order system, hints computed from the model, and the lesson presets.

The challenge: tune the web (radial and tension-line stiffness, drag) so that the launch stays
fast but halts quickly; the spider stays the same (a rule, not a target). It starts from the
physically consistent formulation (MODEL.md section 4) with Simulation 1's web: there drag only
ever brakes, so "more drag, more damping" holds, while the reference formulation's projected
drag anti-damps x and, from about three times the reference drag, creates energy
(:mod:`slingctl.validity`). The page's widgets live in :mod:`.teachview`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy.optimize import brentq

from ..equivalent import does_not_apply, second_order_step_response
from ..metrics import zeta_from_overshoot
from . import tables
from .run import Run

#: Relative change of the spider's mass still counted as "unchanged".
MASS_TOLERANCE = 1e-9
#: Decimals of the targets table (a 9.97 % overshoot is met: it must not read 10.0 %).
SHOWN_DIGITS = 2
#: A met target within this fraction of its limit is drawn as "close".
CLOSE_FRACTION = 0.1
#: The web's knobs: what a hint may change (:mod:`.hints`) and the root locus follows.
HINT_CONTROLS = (("radial.stiffnessScale", "radial stiffness"),
                 ("tension.stiffnessScale", "tension-line stiffness"),
                 ("web.dragScale", "web drag"))


@dataclass(frozen=True)
class Target:
    """One design target on a step metric: ``metric < limit``.

    Attributes
    ----------
    key : str
        Identifier (and the page's row key).
    text : str
        The target as the page states it.
    metric : str
        The :class:`~slingctl.metrics.StepMetrics` attribute it reads.
    limit : float
        The metric must stay below this (SI, or a fraction for the overshoot).
    unit : str
        Display unit of the metric.
    factor : float
        Factor from the metric to the display unit.
    """

    key: str
    text: str
    metric: str
    limit: float
    unit: str
    factor: float

    @property
    def difference_unit(self) -> str:
        """The unit of a difference of two values: percentage points for a percentage."""
        return "pp" if self.unit == "%" else self.unit

    def shown(self, value: float, digits: int = 1) -> str:
        """A value of the metric in the display unit ("—" when it does not exist)."""
        return f"{value * self.factor:.{digits}f} {self.unit}" if math.isfinite(value) else "—"


TARGETS = (
    Target("overshoot", "overshoot", "overshoot", 0.10, "%", 100.0),
    Target("settling", "settled within ±1 body length (classical)", "settling_time_absolute",
           0.040, "ms", 1e3),
    Target("rise", "rise time 10–90 % (still an ultrafast launch)", "rise_time", 0.010, "ms",
           1e3),
)
#: :data:`TARGETS` by key.
TARGETS_BY_KEY = {t.key: t for t in TARGETS}
MASS_RULE = "Rule: the same spider — its mass stays as in the challenge"

#: The preset the challenge's web is built on: Simulation 1's web in the consistent
#: formulation (the "challenge web"; every lesson preset changes its multiples only).
CHALLENGE_PRESET = "consistent"
#: Lesson presets: key, label, what it shows, multiples of Simulation 1's web in the
#: consistent formulation.
LESSONS = (
    ("start", "Challenge start", "Simulation 1's web, consistent formulation: overshoot "
     "25 %, rings for 90 ms", {}),
    ("under", "Under-damped", "half the web drag: ζ ≈ 0.26, overshoot about 44 %",
     {"web.dragScale": 0.5}),
    ("critical", "Critically damped", "twice the web drag: no overshoot, ζ ≈ 1",
     {"web.dragScale": 2.0}),
    ("over", "Over-damped", "four times the web drag: the spider creeps to the rest point",
     {"web.dragScale": 4.0}),
    ("solution", "A solution", "radial ×1.54, tension line ×1.17, drag ×1.95: the nearest "
     "design that meets every target (slingctl design; Lesson 3's answer)",
     {"radial.stiffnessScale": 1.54, "tension.stiffnessScale": 1.17, "web.dragScale": 1.95}),
)
#: Controls a lesson sets (the others stay at the consistent preset's values).
LESSON_CONTROLS = ("radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale")


@dataclass(frozen=True)
class Verdict:
    """One target against one run.

    Attributes
    ----------
    target : Target
    value : float
        The run's metric (NaN when it does not exist).
    met : bool
    why : str
        Why the metric does not exist (empty otherwise).
    """

    target: Target
    value: float
    met: bool
    why: str = ""

    @property
    def margin(self) -> str:
        """Limit minus value in the display unit, signed ("—" when undefined)."""
        if not math.isfinite(self.value):
            return "—"
        return (f"{(self.target.limit - self.value) * self.target.factor:+.{SHOWN_DIGITS}f} "
                f"{self.target.difference_unit}")

    @property
    def kind(self) -> str:
        """"ok", "close" (met within :data:`CLOSE_FRACTION` of the limit) or "fail"."""
        if not self.met:
            return "fail"
        return "close" if self.value > (1 - CLOSE_FRACTION) * self.target.limit else "ok"


def assess(run: Run) -> list[Verdict]:
    """Each of :data:`TARGETS` against a run. A NaN metric does not meet its target, and no
    target is met by a run outside what its formulation represents (:mod:`slingctl.validity`):
    its numbers describe no web."""
    out = []
    for target in TARGETS:
        value = float(getattr(run.metrics, target.metric))
        met = run.validity.valid and meets(target, value)
        why = ("" if run.validity.valid else NOT_PHYSICAL)
        out.append(Verdict(target, value, met, why or run.metrics.reasons.get(target.metric, "")))
    return out


#: A verdict's reason when the run is not valid.
NOT_PHYSICAL = "not a physical run (see the message above)"


def mass_kept(run: Run, reference_mass: float) -> bool:
    """Whether the run's spider is the challenge's (the mass rule)."""
    mass = float(run.parameters["spider.mass"])
    return abs(mass - reference_mass) <= MASS_TOLERANCE * reference_mass


def targets_table(verdicts: list[Verdict], hidden: bool = False) -> tables.Table:
    """The verdicts as a table: target, limit, this run, margin, status (coloured)."""
    rows = []
    for v in verdicts:
        failed = "✘ not physical" if v.why == NOT_PHYSICAL else "✘ not met"
        status = "?" if hidden else ("✔ met" if v.met else failed)
        value = "?" if hidden else (v.target.shown(v.value, SHOWN_DIGITS)
                                    if math.isfinite(v.value)
                                    else v.why or "—")
        rows.append((v.target.key, (
            tables.Cell(v.target.text),
            tables.Cell(f"< {v.target.shown(v.target.limit, SHOWN_DIGITS)}"),
            tables.Cell(value), tables.Cell("?" if hidden else v.margin),
            tables.Cell(status, kind="" if hidden else v.kind))))
    met = "?" if hidden else sum(v.met for v in verdicts)
    return tables.Table("targets", f"Design targets: {met} of {len(verdicts)} met",
                        (("target", "target"), ("limit", "limit"), ("value", "this run"),
                         ("margin", "margin"), ("status", "status")), tuple(rows))


# -- the second-order reading ----------------------------------------------------------------

#: Damping ratios of the rise-time table (:func:`rise_factor`), and the ωn·t grid each row's
#: crossings are bracketed on before root finding.
RISE_TABLE_ZETAS = np.round(np.arange(0.0, 2.0001, 0.01), 2)
_RISE_GRID = np.linspace(0.0, 60.0, 6001)


def _rise_time(zeta: float) -> float:
    """ωn·tr, the exact 10–90 % rise of the unit second-order step at damping ratio `zeta`:
    the first crossings of 0.1 and 0.9, bracketed on a grid and refined by Brent's method."""
    def crossing(level):
        y = second_order_step_response(_RISE_GRID, zeta, 1.0) - level
        k = int(np.argmax(y >= 0.0))
        return brentq(lambda a: second_order_step_response([a], zeta, 1.0)[0] - level,
                       _RISE_GRID[k - 1], _RISE_GRID[k], xtol=1e-12)
    return crossing(0.9) - crossing(0.1)


@functools.cache
def _rise_table() -> np.ndarray:
    return np.array([_rise_time(float(z)) for z in RISE_TABLE_ZETAS])


def rise_factor(zeta: float) -> float:
    """ωn·tr of a second-order step's 10–90 % rise at damping ratio `zeta` (0 to 2), exact:
    interpolated in a table computed once from the step response (:func:`_rise_time`;
    between its 0.01 steps the interpolation is good to 1e-4 relative). The usual fit
    ``1 - 0.4167 ζ + 2.917 ζ²`` is 11 % low at ζ = 0.4 and 4 % high at ζ = 1."""
    return float(np.interp(zeta, RISE_TABLE_ZETAS, _rise_table()))


@dataclass(frozen=True)
class Requirements:
    """What the targets ask of an equivalent second-order system.

    Attributes
    ----------
    zeta_min : float
        ζ that gives the overshoot limit, ``-ln OS / sqrt(pi² + ln² OS)``.
    sigma_min : float
        ζωn (1/s) whose envelope ``exp(-ζωn t)`` falls inside the ±1 BL band by the settling
        limit: ``ln(step / BL) / ts``.
    rise_time : float
        The rise limit, s: ωn ≥ :func:`rise_factor` (ζ) / tr (exact, not the usual fit).
    """

    zeta_min: float
    sigma_min: float
    rise_time: float

    def wn_min(self, zeta: float) -> float:
        """Smallest ωn for the rise limit at damping ratio `zeta`, rad/s."""
        return rise_factor(zeta) / self.rise_time

    def allows(self, zeta: float, wn: float) -> bool:
        """Whether an equivalent (ζ, ωn) lies in the allowed region."""
        return (zeta >= self.zeta_min and zeta * wn >= self.sigma_min
                and wn >= self.wn_min(zeta))


def requirements(run: Run) -> Requirements:
    """The :class:`Requirements` of :data:`TARGETS` for a run's step and body length."""
    by_key = TARGETS_BY_KEY
    band = run.body_length / abs(run.metrics.step)
    return Requirements(float(zeta_from_overshoot(by_key["overshoot"].limit)),
                        math.log(1.0 / band) / by_key["settling"].limit,
                        by_key["rise"].limit)


def equivalent(run: Run) -> tuple[float, float, str] | None:
    """The run's equivalent (ζ, ωn, method): the first estimate that applies, in the order
    overshoot, least-squares (:func:`slingctl.equivalent.does_not_apply`); None if none."""
    by_method = {e.method: e for e in run.equivalents}
    for method in ("overshoot", "least-squares"):
        e = by_method.get(method)
        if e is not None and not does_not_apply(e, run.validity.valid):
            return e.zeta, e.wn, method
    return None


@dataclass(frozen=True)
class ArrestReading:
    """Why the arrest mode's ζ does not give the launch's overshoot by the step formula.

    The step formula ``OS = exp(-ζπ/√(1-ζ²))`` is for a system released from rest at a
    distance. The arrest starts at the rest point already moving at the launch's crossing
    speed v: a linear mode (ωn, ζ) entered there at v overshoots the rest point by
    ``v/ωn · exp(-ζ·arccos ζ/√(1-ζ²))``, its first peak.

    Attributes
    ----------
    zeta, wn : float
        The arrest y-mode's damping ratio and natural frequency (the ``above rest`` point).
    speed : float
        The crossing speed the arrest is entered at, m/s.
    step_formula : float
        ``exp(-ζπ/√(1-ζ²))``: the overshoot the arrest's ζ gives by the step formula.
    entered : float
        The linear arrest entered at `speed`: its peak over the step.
    launch : float
        The launch's overshoot.
    """

    zeta: float
    wn: float
    speed: float
    step_formula: float
    entered: float
    launch: float

    def text(self) -> str:
        """The link in one paragraph, every number computed."""
        return (f"The arrest mode (every line taut, just above the rest point) has ζ = "
                f"{self.zeta:.3f}, ωn = {self.wn:.0f} rad/s. By the step formula exp(−ζπ/√(1−ζ²)) "
                f"that ζ would overshoot {self.step_formula * 100:.1f} %; the launch overshoots "
                f"{self.launch * 100:.1f} %. The formula is for a system released from rest; "
                "the arrest "
                f"starts at the rest point already moving at the crossing speed, "
                f"{self.speed:.3f} m/s. A linear arrest entered there peaks at "
                f"v/ωn·exp(−ζ·arccos ζ/√(1−ζ²)) = {self.entered * 100:.1f} % of the step: the "
                "web's "
                "overshoot is the arrest of the launch's speed, not a released step.")


def arrest_reading(run: Run) -> ArrestReading | None:
    """The :class:`ArrestReading` of a run (None without an underdamped arrest mode or a
    crossing of the rest point)."""
    point = next((p for p in run.operating_points if p.name == "above rest"), None)
    if point is None or not run.validity.valid:
        return None
    mode = point.mode("y")
    speed = float(point.state[3])
    if mode is None or not 0.0 < mode.zeta < 1.0 or not speed > 0.0:
        return None
    zeta, wn = float(mode.zeta), float(mode.wn)
    root = math.sqrt(1.0 - zeta**2)
    peak = speed / wn * math.exp(-zeta * math.acos(zeta) / root)
    return ArrestReading(zeta, wn, speed, math.exp(-zeta * math.pi / root),
                         peak / abs(run.metrics.step), float(run.metrics.overshoot))


def requirements_table(run: Run, verdicts: list[Verdict], hidden: bool = False) -> tables.Table:
    """Each target's second-order requirement beside the run's equivalent ζ, ωn, ζωn."""
    need = requirements(run)
    eq = None if hidden else equivalent(run)
    zeta, wn = (eq[0], eq[1]) if eq else (math.nan, math.nan)
    zeta_for_rise = zeta if math.isfinite(zeta) else need.zeta_min
    lines = (
        ("overshoot", f"ζ ≥ {need.zeta_min:.2f}", f"ζ = {zeta:.2f}", zeta >= need.zeta_min),
        ("settling", f"ζωn ≥ {need.sigma_min:.0f} 1/s (ts ≈ ln(step/BL)/(ζωn))",
         f"ζωn = {zeta * wn:.0f} 1/s", zeta * wn >= need.sigma_min),
        ("rise", f"ωn ≥ {need.wn_min(zeta_for_rise):.0f} rad/s (at ζ = {zeta_for_rise:.2f})",
         f"ωn = {wn:.0f} rad/s", wn >= need.wn_min(zeta_for_rise)),
    )
    launched = {v.target.key: v.met for v in verdicts}
    rows = []
    for key, required, current, predicted in lines:
        if eq is None:
            reading, kind = "no equivalent system applies" if not hidden else "?", ""
        elif predicted == launched[key]:
            reading, kind = ("met" if predicted else "not met") + ", as the launch", \
                "ok" if predicted else "fail"
        else:
            reading, kind = (f"second order says {'met' if predicted else 'not met'}, the "
                             f"launch {'meets' if launched[key] else 'does not'}: the web is "
                             "not second order here", "close")
        rows.append((key, (tables.Cell(key), tables.Cell(required),
                           tables.Cell("?" if hidden or eq is None else current),
                           tables.Cell(reading, kind=kind))))
    method = f" (equivalent by the {eq[2]} method)" if eq else ""
    return tables.Table("requirements", "What the targets ask of a second-order system",
                        (("target", "target"), ("requirement", "requirement"),
                         ("current", f"this run{method}"), ("reading", "reading")),
                        tuple(rows), "The s-plane below shades where these requirements "
                        "hold; the web is piecewise, so the reading can disagree with "
                        "the launch.")


def meets(target: Target, value: float) -> bool:
    """Whether a metric's value meets its target (a NaN never does)."""
    return math.isfinite(value) and value < target.limit


def lesson_design(key: str, consistent: Mapping) -> dict:
    """The design of lesson `key`: the consistent preset's values with its multiples."""
    multiples = next(m for k, _, _, m in LESSONS if k == key)
    return {**consistent, **{name: multiples.get(name, 1.0) for name in LESSON_CONTROLS}}
