"""Teaching mode: a design challenge with targets, and what each design choice does to ζ and ωn.

The challenge: tune the web (stiffness, tension line, drag) so that the launch stays fast but
halts quickly, without changing the spider. :func:`assess` says which targets a run meets; the
page shows the verdicts live beside short explanations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dash import html

from .run import Run
from .tables import Cell, Table, dash_table

#: Relative change of the spider's mass still counted as "unchanged".
MASS_TOLERANCE = 1e-9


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


TARGETS = (
    Target("overshoot", "overshoot below 10 %", "overshoot", 0.10, "%", 100.0),
    Target("settling", "settled within ±1 body length by 40 ms (classical definition)",
           "settling_time_absolute", 0.040, "ms", 1e3),
    Target("rise", "still an ultrafast launch: rise time (10–90 %) below 10 ms",
           "rise_time", 0.010, "ms", 1e3),
)
MASS_TARGET = "the same spider: mass unchanged"

#: What each design choice does to the damping ratio and natural frequency: two sentences each.
EXPLANATIONS = (
    ("Radial stiffness (Kr: E, d, L or the multiple)",
     "Stiffer radial lines pull harder for the same stretch, so the launch's natural frequency "
     "rises, ωn ≈ √(Kr/m), and the spider reaches the rest point sooner (shorter rise time). "
     "The drag stays the same, so the damping ratio falls, ζ ∝ Cw/√(Kr·m): the spider "
     "overshoots further and rings for longer."),
    ("Tension line (Kt)",
     "The tension line is slack during the launch and pulls only once the spider has passed "
     "the rest point, so it sets the natural frequency of the arrest, ωn ≈ √(Kt/m), and "
     "leaves the launch untouched. A stiffer line stops the spider in a shorter distance (less "
     "overshoot), but its own ζ falls, so the arrest swings faster rather than dies sooner."),
    ("Drag (Cw, or the air's viscosity µ)",
     "Web drag is the web's only damping: ζ grows in proportion to Cw (Cw = 4πµ times the "
     "silk's length) while ωn stays where the stiffness puts it. More drag removes the "
     "overshoot and shortens the settling, but it also slows the launch, and from about 2.5 "
     "times the reference drag on the web is overdamped: the spider creeps to the rest point."),
)


@dataclass(frozen=True)
class Verdict:
    """Whether a run meets one target, and the run's value."""

    key: str
    text: str
    met: bool
    value: str


def assess(run: Run, reference_mass: float) -> list[Verdict]:
    """Which targets a run meets.

    Parameters
    ----------
    run : Run
        The launch.
    reference_mass : float
        The spider's mass the challenge starts from, kg.

    Returns
    -------
    list of Verdict
        One per :data:`TARGETS` entry (a NaN metric, e.g. a run that never settles, does not
        meet its target), then the mass target.
    """
    verdicts = []
    for target in TARGETS:
        value = getattr(run.metrics, target.metric)
        met = math.isfinite(value) and value < target.limit
        shown = (f"{value * target.factor:.1f} {target.unit}" if math.isfinite(value) else
                 run.metrics.reasons.get(target.metric, "undefined"))
        verdicts.append(Verdict(target.key, target.text, met, shown))
    mass = float(run.parameters["spider.mass"])
    verdicts.append(Verdict("mass", MASS_TARGET,
                            abs(mass - reference_mass) <= MASS_TOLERANCE * reference_mass,
                            f"{mass * 1e6:g} mg (the challenge's spider: "
                            f"{reference_mass * 1e6:g} mg)"))
    return verdicts


def targets_table(verdicts: list[Verdict]) -> Table:
    """The verdicts as a table: target, met or not, the run's value."""
    rows = tuple((v.key, (Cell(v.text), Cell("✔ met" if v.met else "✘ not met"), Cell(v.value)))
                 for v in verdicts)
    met = sum(v.met for v in verdicts)
    return Table("targets", f"Design targets: {met} of {len(verdicts)} met",
                 (("target", "target"), ("status", "status"), ("value", "this run")), rows)


def panel() -> html.Div:
    """The teaching tab: the challenge, a placeholder for the live verdicts, the explanations."""
    return html.Div([
        html.H3("Design challenge: a fast launch that halts quickly"),
        html.P("The real web launches the spider in under 10 ms and halts it within tens of "
               "milliseconds. Starting from Simulation 1 (overshoot about 26 %), change the "
               "web — radial and tension-line stiffness, drag — with the controls on the left "
               "until every target below is met. The spider stays the same: do not change its "
               "mass."),
        html.Div(id="targets"),
        html.H3("What each choice does to ζ and ωn"),
        *[html.Div([html.H4(title), html.P(text)], className="explanation")
          for title, text in EXPLANATIONS],
        html.P("Watch the s-plane on the Explore tab as you go: poles move away from the origin "
               "as ωn rises, and towards the real axis as ζ rises.", className="note"),
    ], className="teaching")


def targets_view(verdicts: list[Verdict]) -> html.Div:
    """The live part of the teaching tab."""
    return dash_table(targets_table(verdicts))
