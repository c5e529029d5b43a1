"""What a fitted model changes in the control conclusions: damping, frequency, the design answer.

For a parameter set (Simulation 2, or the model the field selects) this launches the web from
its release point, reads the launch as a step response about the rest point (`runs`), takes its
equivalent second-order systems (`slingctl.equivalent`: zeta and wn from the overshoot, from a
least-squares fit of the whole launch, and the bilinear oscillator of the linearised launch and
arrest), the linearised modes at release (`slingctl.linearise`), and asks the design question of
the README: the smallest change of the radial and tension stiffnesses and the web drag (log
multiples of the set's own values) that meets `REQUIREMENTS` (`slingctl.design`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from ..design import design_to_spec, parse_axes
from ..errors import SlingctlError
from ..equivalent import equivalent_second_order
from ..linearise import linearise
from ..modeldesc import variables
from ..provenance import unit_of
from ..requirements import parse_requirement
from ..simulator import Simulator
from .runs import HORIZON, metrics_as_field, response_row

#: The README's design question.
REQUIREMENTS = ("overshoot<10%", "settling_abs<40ms", "rise<10ms")
#: The parameters the design varies.
DESIGN_AXES = ("radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale")
#: Values per axis of the design's grid (as `slingctl design`).
DESIGN_GRID = 9
#: Output spacing of the launch, s.
OUTPUT_INTERVAL = 1e-4
#: Step metrics reported.
METRICS = ("rise_time", "peak", "peak_time", "overshoot", "settling_time_absolute",
           "settling_time_paper")


def consequences(values: Mapping, fmu: Path) -> dict:
    """The control reading of one parameter set (see the module docstring).

    Returns
    -------
    dict
        ``metrics`` (step metrics, SI), ``equivalent`` (method -> zeta, wn), ``release``
        (zeta and wn of the y- and x-modes at release), ``design`` (the design answer's
        `DesignResult.to_dict`, and its ``multiples`` of the set's own values).
    """
    values = dict(values)
    with Simulator(fmu) as simulator:
        trajectory = simulator.launch(values, stop_time=HORIZON, output_interval=OUTPUT_INTERVAL)
    row = response_row(trajectory, float(values.get("radial.restLength",
                                                    simulator.variables["radial.restLength"].start)))
    points = linearise(values, trajectory, fmu=fmu)
    estimates = equivalent_second_order(trajectory, final_value=0.0, operating_points=points)
    release = next(p for p in points if p.name == "release")
    requirements = [parse_requirement(text) for text in REQUIREMENTS]
    axes = parse_axes(list(DESIGN_AXES), fmu, values)
    design = design_to_spec(requirements, axes, values, fmu=fmu, grid=DESIGN_GRID, workers=1)
    answer = design.answer
    return {"metrics": {name: row[name] for name in METRICS},
            "equivalent": {e.method: {"zeta": e.zeta, "wn": e.wn} for e in estimates},
            "release": {axis: _mode(release, axis) for axis in ("y", "x")},
            "design": {**design_with_units(design.to_dict(), fmu),
                       "sentence": design.sentence(),
                       "multiples": dict(answer.multiples) if answer else None}}


def design_with_units(document: dict, fmu: Path) -> dict:
    """A design answer's data (`DesignResult.to_dict`) with the ``"unit"`` of each varied axis
    (its parameter's), each requirement's limit (its metric's) and each worst case's value (its
    metric's), so that every number of it has a unit (`slingctl.provenance.with_units`)."""
    declared = variables(Path(fmu))

    def own(entry: dict, name: str) -> dict:
        return {**entry, "unit": unit_of(name, declared)}

    def worst_cases(point: dict | None) -> dict | None:
        case = (point or {}).get("worst_case")
        if not case:
            return point
        return {**point, "worst_case": {**case, "worst": {
            text: own(entry, entry["metric"]) for text, entry in case["worst"].items()}}}

    return {**document, "axes": [own(a, a["name"]) for a in document["axes"]],
            "requirements": [own(r, r["column"]) for r in document["requirements"]],
            **{k: worst_cases(document[k]) for k in ("reference", "answer", "optimum",
                                                      "closest_miss")}}


def field_reading(trajectory) -> dict:
    """The recording read the same way as far as it can be: its step metrics (final value the
    last frame, as the paper reads it) and its equivalent second-order systems."""
    estimates = equivalent_second_order(trajectory, final_value=None)
    metrics = metrics_as_field(trajectory.t, trajectory.y)
    return {"metrics": {name: metrics[name] for name in METRICS},
            "equivalent": {e.method: {"zeta": e.zeta, "wn": e.wn} for e in estimates}}


def _mode(point, axis: str) -> dict:
    """zeta, wn and whether it grows, of the point's mode along `axis` (NaN if it has none)."""
    try:
        mode = point.mode(axis)
    except SlingctlError:
        return {"zeta": float("nan"), "wn": float("nan"), "anti_damped": False}
    return {"zeta": mode.zeta, "wn": mode.wn, "anti_damped": mode.anti_damped}
