"""The launch report: one launch, the field recording, the poles and Table 2 in one place.

:func:`build_report` gathers every number (the ``report.json`` content) and the figures (as PNG)
and lays the document out once as a list of blocks; :func:`render_html` (self-contained: figures
embedded as base64 PNG, no external reference) and :func:`render_markdown` (figures as PNG files
beside it) both render those blocks, and :func:`write_report` writes the folder atomically.

Final values (MODEL.md section 5): the model's metrics use the rest point, y_eq = 0 (the web's
only equilibrium, 12 mm above the release for the defaults); the field recording's the last frame.
Table 2 follows the paper's own readings (see :mod:`slingctl.table2`).
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from . import __version__
from .errors import write_error
from .fielddata import FieldTrajectory
from .linearise import linearise
from .metrics import StepMetrics, both_conventions
from .outputs import Outputs
from .parameters import settable
from .provenance import with_units
from .readout import REST_POINT, readout
from .serialization import jsonable
from .simulator import Simulator
from .stability import AXIS_TOLERANCE
from .table2 import compute_table2, grid as table2_grid, method_lines
from .tables import markdown_table
from .trajectory import Trajectory
from .units import COLUMN_UNITS
from .validity import check_launch

#: The model's final value: the rest point, the origin (MODEL.md section 5).
MODEL_FINAL_VALUE = REST_POINT
#: Convention of the model-versus-field comparison (the best estimate of each).
COMPARISON_CONVENTION = "interpolated"
#: The FMU's derived coefficients (calculated parameters) shown with the parameters.
DERIVED = ("radial.stiffness", "tension.stiffness", "web.dragCoefficient",
           "spider.quadraticDragCoefficient")
#: Metric rows of the report's tables: (StepMetrics attribute, label, display unit, scale).
METRIC_ROWS = (
    ("rise_time", "Rise time 10-90 %", "ms", 1e3),
    ("peak", "Peak y_max - y(0)", "mm", 1e3),
    ("peak_time", "Peak time", "ms", 1e3),
    ("overshoot", "Overshoot", "%", 1e2),
    ("undershoot", "Undershoot", "%", 1e2),
    ("settling_time_relative", "Settling time, 2 % band", "ms", 1e3),
    ("settling_time_absolute", "Settling time, +-1 BL", "ms", 1e3),
    ("settling_time_paper", "Settling time, paper's rule", "ms", 1e3),
    ("step", "Final value y_eq - y(0)", "mm", 1e3),
)
#: File stems of the figures and their captions, in document order.
FIGURES = {
    "response": "y(t) from release, model and field recording, with the rise (10 % and 90 %), "
                "the peak, the +-1 BL settling band about the final value and both settling "
                "times.",
    "poles": "Poles of the linearised web at each operating point on a constant-zeta and "
             "constant-wn grid; colour = regime (which lines are taut), marker = mode.",
    "x": "x(t) from release: the sideways motion, model and field recording.",
    "path": "The path in the x-y plane from the release point.",
    "forces": "Forces on the spider from each radial line, the tension line, the web drag and "
              "the spider's own drag.",
    "energy": "Kinetic, elastic and dissipated energy and their sum. The reference formulation "
              "is not conservative (the x-factor kx = 0.08 on the radial x-forces and the "
              "tension direction (Lte - y)/lt, MODEL.md section 4), so the sum wanders; the "
              "consistent formulation keeps it at the released elastic energy.",
}
#: Units of the keys report.json names beyond the metrics' and the FMU's (`slingctl.provenance
#: .with_units`; a Table 2 or comparison row carries its own "unit"). A matrix's elements are in
#: the units its rows and columns imply (states x m, vx m/s, y m, vy m/s; inputs forces in N).
REPORT_UNITS = {
    "stop_time": "s", "settling_band": "m", "initial": "J", "min": "J", "max": "J",
    "max_relative_drift": "1", "x_max": "m", "energy_gain": "1", "lowest_dissipation": "1", "frames": "1",
    "duration": "s", "frame_rate": "1/s", "relative_difference": "1", "until": "s",
    "rms_y_error": "m", "max_abs_y_error": "m", "state": "m, m/s, m, m/s",
    "derivatives": "m/s, m/s2, m/s, m/s2",
    "A": "d(x, vx, y, vy)/dt per (x, vx, y, vy)", "B": "d(x, vx, y, vy)/dt per N",
    "re": "1/s", "im": "1/s", "wn": "1/s", "zeta": "1", "time_constant": "s",
    "fd_max_rel_error": "1", "rms": "1", "match_tolerance": "1",
    "alternative_final_value": "m", "relative_error": "1"}
#: Every file a report folder holds: an existing folder with anything else is not replaced.
REPORT_FILES = frozenset({"report.html", "report.md", "report.json"}
                         | {f"{name}.png" for name in FIGURES})

Progress = Callable[[str], None]


# -- the document model: blocks both renderers understand -------------------------------------

@dataclass(frozen=True)
class Heading:
    """A section heading (level 1 is the title)."""

    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text."""

    text: str


@dataclass(frozen=True)
class Items:
    """A bulleted list of plain-text items."""

    items: tuple[str, ...]


@dataclass(frozen=True)
class Table:
    """A table of strings; `align` has one letter per column, "l" (left) or "r" (right)."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    align: str = ""

    def alignment(self) -> str:
        """`align`, or by default the first column left and the others right."""
        return self.align or "l" + "r" * (len(self.header) - 1)


@dataclass(frozen=True)
class FigureBlock:
    """A figure, by file stem (a key of :data:`FIGURES`)."""

    name: str


@dataclass(frozen=True)
class Report:
    """A built report, ready to render and write.

    Attributes
    ----------
    data : dict
        Every number, as written to ``report.json`` (plain JSON types; NaN as None).
    figures : Mapping[str, bytes]
        PNG images by file stem (see :data:`FIGURES`).
    blocks : tuple
        The document: Heading, Paragraph, Items, Table and FigureBlock objects in order.
    """

    data: dict
    figures: Mapping[str, bytes]
    blocks: tuple


# -- numbers -----------------------------------------------------------------------------------

def derived_coefficients(simulator: Simulator, values: Mapping) -> dict[str, dict]:
    """Kr, Kt, Cw and Cs as the FMU computes them for `values` (its calculated parameters).

    Parameters
    ----------
    simulator : Simulator
        The loaded FMU.
    values : mapping
        Parameter values (SI).

    Returns
    -------
    dict
        ``{name: {"value", "unit", "description"}}`` for each of :data:`DERIVED` (SI units).
    """
    computed = simulator.calculated_parameters(values, list(DERIVED))
    declared = simulator.variables
    return {name: {"value": computed[name], "unit": declared[name].unit,
                   "description": declared[name].description} for name in DERIVED}


def effective_parameters(fmu: Path, values: Mapping) -> dict[str, float | int | bool]:
    """Every settable parameter's value in the launch: the FMU's default unless set.

    Parameters
    ----------
    fmu : pathlib.Path
        The FMU.
    values : mapping
        The values set (SI).

    Returns
    -------
    dict
        Name to value (SI) of every parameter and input.
    """
    out = {}
    for name, info in settable(fmu).items():
        value = values.get(name, info.start)
        out[name] = {"Boolean": bool, "Integer": int}.get(info.type, float)(value)
    return out


def compare(model: StepMetrics, field: StepMetrics) -> list[dict]:
    """Model against field, metric by metric: values, difference and relative difference.

    Parameters
    ----------
    model, field : StepMetrics
        The simulated and the measured launch's metrics (SI units).

    Returns
    -------
    list of dict
        One row per metric.
    """
    rows = []
    for attribute, label, *_ in METRIC_ROWS:
        a, b = getattr(model, attribute), getattr(field, attribute)
        rows.append({"metric": attribute, "label": label, "unit": COLUMN_UNITS[attribute],
                     "model": a, "field": b,
                     "difference": a - b, "relative_difference": (a - b) / b if b else math.nan})
    return rows


def trajectory_error(trajectory: Trajectory, field: FieldTrajectory) -> dict:
    """RMS and largest ``|model - field|`` of y - y(0) over the frames both cover, m.

    Parameters
    ----------
    trajectory : Trajectory
        The simulated launch.
    field : FieldTrajectory
        The measured launch.

    Returns
    -------
    dict
        The frames compared, the last frame's time (s), and the RMS and largest difference (m).
    """
    t = trajectory.time - trajectory.release_time
    inside = field.t <= t[-1]
    model = np.interp(field.t[inside], t, trajectory.y - trajectory.y[0])
    error = model - field.y[inside]
    return {"frames": int(inside.sum()), "until": float(field.t[inside][-1]),
            "rms_y_error": float(np.sqrt(np.mean(error**2))),
            "max_abs_y_error": float(np.abs(error).max())}


def energy_balance(trajectory: Trajectory) -> dict:
    """The sum kinetic + elastic + dissipated over the launch, J, and its drift.

    Parameters
    ----------
    trajectory : Trajectory
        A launch with the energy outputs.

    Returns
    -------
    dict
        The initial, smallest and largest total energy (J) and the largest drift relative to
        the initial total.
    """
    total = sum(trajectory[f"energy.{n}"] for n in ("kinetic", "elastic", "dissipated"))
    return {"initial": float(total[0]), "min": float(total.min()), "max": float(total.max()),
            "max_relative_drift": float(np.abs(total - total[0]).max() / total[0])}


# -- building ----------------------------------------------------------------------------------

def build_report(simulator: Simulator, trajectory: Trajectory, field: FieldTrajectory | None, *,
                 settings: Mapping, progress: Progress | None = None) -> Report:
    """Gather every number and figure of one launch's report.

    Parameters
    ----------
    simulator : Simulator
        The loaded FMU (used again for Table 2's two launches).
    trajectory : Trajectory
        The launch, with every output.
    field : FieldTrajectory or None
        The measured launch to compare with; None leaves out the comparison and Table 2.
    settings : mapping
        How the launch was asked for (preset, assignments, stop time...), recorded as is.
    progress : callable, optional
        Called with a short line before each slow step.

    Returns
    -------
    Report
    """
    say = progress or (lambda line: None)
    values = dict(trajectory.parameters)
    parameters = effective_parameters(simulator.fmu, values)
    how = readout(values, simulator.variables, MODEL_FINAL_VALUE)
    band = how.absolute_band
    model = how.conventions(trajectory.time, trajectory.y)
    measured = both_conventions(field.t, field.y, absolute_band=band) if field else None
    say("linearising at the operating points")
    from .equivalent import equivalent_second_order, judged  # scipy.optimize: once needed
    points = linearise(values, trajectory, fmu=simulator.fmu)
    validity = check_launch(trajectory, simulator.variables, settings.get("preset"))
    estimates = equivalent_second_order(trajectory, final_value=MODEL_FINAL_VALUE,
                                        operating_points=points)
    field_estimates = equivalent_second_order(field, final_value=None) if field else []
    table = None
    if field is not None:  # Table 2 sets the simulations against the recording
        say("Table 2: launching Simulations 1 and 2")
        table = compute_table2(simulator, field)
    data = jsonable({
        "slingctl_version": __version__,
        "launch": {**settings, "fmu": str(simulator.fmu), "fmi_version": simulator.fmi_version,
                   "interface": simulator.interface},
        "parameters": parameters,
        "parameters_set": values,
        "derived": derived_coefficients(simulator, values),
        "model": {"final_value": MODEL_FINAL_VALUE,
                  "final_value_basis": "the rest point y = 0, the web's only equilibrium "
                                       "(MODEL.md section 5)",
                  "settling_band": band,
                  "metrics": {c: m.to_dict() for c, m in model.items()},
                  "energy_balance": energy_balance(trajectory),
                  "validity": validity.to_dict()},
        "field": None if field is None else {
            "source": str(field.source), "frames": len(field.t),
            "duration": float(field.t[-1]), "frame_rate": float((len(field.t) - 1) / field.t[-1]),
            "final_value_basis": "the last frame (MODEL.md section 5)",
            "metrics": {c: m.to_dict() for c, m in measured.items()}},
        "comparison": None if field is None else {
            "convention": COMPARISON_CONVENTION,
            "metrics": compare(model[COMPARISON_CONVENTION], measured[COMPARISON_CONVENTION]),
            "trajectory": trajectory_error(trajectory, field)},
        "operating_points": [p.to_dict() for p in points],
        "equivalent_second_order": {"model": [judged(e, validity.valid) for e in estimates],
                                    "field": [judged(e) for e in field_estimates]},
        "table2": table.to_dict() if table is not None else None,
    })
    say(f"drawing {len(FIGURES)} figures")
    pngs = draw_figures(trajectory, model["interpolated"], field, points, band)
    units = {name: info.unit for name, info in settable(simulator.fmu).items()}
    data = with_units(data, simulator.fmu, REPORT_UNITS)
    return Report(data, pngs, _document(data, units, model, measured, points,
                                        (estimates, field_estimates, validity.valid), table))


def with_design(report: Report, result, front=None, check: str = "") -> Report:
    """`report` with a section "Design to a specification" appended.

    Parameters
    ----------
    report : Report
    result : slingctl.design.DesignResult
        The answer of ``slingctl design`` for the report's design as the reference.
    front : slingctl.design.ParetoFront, optional
        The launch/halt front with the named designs placed on it.
    check : str
        The command that launches the answer again (none if empty).
    """
    from .design import front_sentences, front_summary
    sentence = result.sentence()
    blocks = [Heading("Design to a specification"),
              Paragraph(sentence[0].upper() + sentence[1:] + ".")]
    worst = result.worst_case_sentence()
    if worst:
        blocks.append(Paragraph(worst[0].upper() + worst[1:] + "."))
    if check:
        blocks.append(Paragraph(f"To launch it again: {check} (its interpolated column)."))
    if front is not None:
        blocks += [Paragraph("Launch against halt (rise time and settling time, +-1 body "
                             f"length) over the search grid: {front_summary(front)}."),
                   Items(tuple(front_sentences(front)))]
    data = {**report.data, "design": jsonable({
        **result.to_dict(), "pareto": front.to_dict() if front is not None else None})}
    return Report(data, report.figures, report.blocks + tuple(blocks))


def draw_figures(trajectory: Trajectory, metrics: StepMetrics, field: FieldTrajectory,
                 points, band: float) -> dict[str, bytes]:
    """Every figure of :data:`FIGURES` as PNG bytes, by file stem.

    Parameters
    ----------
    trajectory : Trajectory
        The simulated launch.
    metrics : StepMetrics
        Its metrics (marked on the response).
    field : FieldTrajectory or None
        The measured launch to overlay.
    points : sequence of OperatingPoint
        For the s-plane figure.
    band : float
        Half-width of the settling band drawn, m.

    Returns
    -------
    dict of str to bytes
    """
    from . import figures  # matplotlib: imported once needed, after the inputs were checked
    drawn = {
        "response": figures.response_figure(trajectory, metrics, field, band=band),
        "poles": figures.poles_figure(points),
        "x": figures.x_figure(trajectory, field),
        "path": figures.path_figure(trajectory, field),
        "forces": figures.forces_figure(trajectory),
        "energy": figures.energy_figure(trajectory),
    }
    return {name: figures.to_png(drawn[name]) for name in FIGURES}


def _document(data, units, model, measured, points, estimates, table) -> tuple:
    launch = data["launch"]
    set_text = ", ".join(f"{k} = {v}" for k, v in data["parameters_set"].items()) or "none"
    interp = model["interpolated"]
    field = data["field"]
    recording = ("none given (pass --field PATH to compare with a measured launch)"
                 if field is None else f"{field['source']} ({field['frames']} frames at "
                 f"{field['frame_rate']:.0f} fps)")
    agreement = "" if field is None else (
        f"; the model's y(t) is within {data['comparison']['trajectory']['rms_y_error'] * 1e3:.2f}"
        f" mm RMS of the field recording over its "
        f"{data['comparison']['trajectory']['until'] * 1e3:.0f} ms")
    return (
        Heading(f"Slingshot-web launch report: preset {launch['preset']}", 1),
        Paragraph(f"FMU {launch['fmu']} (FMI {launch['fmi_version']}, "
                  f"{'co-simulation' if launch['interface'] == 'cs' else 'model exchange'}), "
                  f"{launch['stop_time'] * 1e3:g} ms at {launch['output_interval'] * 1e3:g} ms; "
                  f"parameters set away from the FMU defaults: {set_text}. Field recording: "
                  f"{recording}. slingctl {data['slingctl_version']}."),
        Paragraph(f"Peak {_number(interp.peak, 1e3)} mm at {_number(interp.peak_time, 1e3)} "
                  f"ms, rise time {_number(interp.rise_time, 1e3)} ms, overshoot "
                  f"{_number(interp.overshoot, 100, 1)} %{agreement}."),
        _validity_paragraph(data["model"]["validity"]),
        FigureBlock("response"),
        Heading("Step-response metrics"),
        Paragraph("Model: final value the rest point (y_eq = 0, the web's only equilibrium); "
                  "field: the last frame. On-sample reads every time at a sample (as MATLAB "
                  "stepinfo, python-control step_info and the paper); interpolated refines "
                  "crossings linearly and extrema by a parabola (MODEL.md section 5). The last "
                  "column compares the interpolated values."),
        _metrics_table(model, measured),
        Items(tuple(f"{who}, {c}: {name} is n/a: {reason}"
                    for who, metrics in (("model", model), ("field", measured or {}))
                    for c, m in metrics.items() for name, reason in m.reasons.items())),
        Heading("Table 2 of the paper, reproduced"),
        *_table2_blocks(table),
        Heading("Poles and damping by regime"),
        Paragraph("The FMU's analytic Jacobian at operating points of the launch (checked "
                  "against central differences of its derivatives, last column). The dynamics "
                  "switch as lines go slack, so each regime has its own poles (MODEL.md "
                  "section 7). The launch's points are snapshots of a moving web: their poles "
                  "say how nearby motions converge or diverge while the regime lasts, not how "
                  "the web rests; the rest point is a switching point, whose Jacobian is the "
                  "mean of its sides'. wn = |p| and zeta = -Re p/|p| per pole (as control.damp; "
                  f"a real pair lists both poles); a pole within {AXIS_TOLERANCE:g} of the "
                  "largest pole magnitude of the imaginary axis counts as on it (marginal)."),
        FigureBlock("poles"),
        _poles_table(points),
        Items(tuple(f"{p.name}: {note}" for p in points for note in p.notes)),
        Heading("Equivalent second-order system"),
        Paragraph("The launch read as one linear second-order system, four ways; each answers "
                  "a different question (MODEL.md section 7). The field recording is read the "
                  "same way (final value its last frame); the bilinear estimate needs the "
                  "model's operating points."),
        *_estimates_blocks(*estimates),
        Heading("Motion, forces and energy"),
        FigureBlock("x"),
        FigureBlock("path"),
        FigureBlock("forces"),
        FigureBlock("energy"),
        Heading("Parameters"),
        _parameters_table(data["parameters"], units, data["parameters_set"], data["derived"]),
    )


def _table2_blocks(table) -> tuple:
    """Table 2 with its methods and notes, or why it is missing (no field recording)."""
    if table is None:
        return (Paragraph("Table 2 sets Simulations 1 and 2 against the field recording; this "
                          "report was made without one (pass --field PATH)."),)
    header, rows, notes = table2_grid(table)
    return (Table(tuple(header), tuple(tuple(r) for r in rows)),
            Items(tuple(method_lines(table))),
            Items(tuple(f"[{i}] {n}" for i, n in enumerate(notes, start=1))))


def _validity_paragraph(validity: Mapping) -> Paragraph:
    """The launch's validity verdict (:func:`slingctl.validity.check_launch`) as a sentence."""
    if validity["valid"]:
        return Paragraph("Validity: the launch stays inside what its formulation represents "
                         "(on the web, no energy created, drag dissipates).")
    return Paragraph(f"NOT VALID — the numbers below describe no physical web: "
                     f"{validity['reason']}. To do: {validity['advice']}")


def _number(value, scale: float = 1.0, digits: int = 2, style: str = "f") -> str:
    if value is None or math.isnan(value):
        return "n/a"
    if math.isinf(value):
        return "inf"
    return f"{value * scale:.{digits}{style}}"


def _signed_percent(fraction) -> str:
    if fraction is None or math.isnan(fraction):
        return "n/a"
    return f"{fraction * 100:+.1f} %"


def _metrics_table(model: Mapping[str, StepMetrics], measured: Mapping[str, StepMetrics] | None):
    if measured is None:
        return Table(("Metric", "model, interpolated", "model, on-sample"), tuple(
            (f"{label} ({unit})", *(_number(getattr(model[c], attribute), scale)
                                    for c in ("interpolated", "on-sample")))
            for attribute, label, unit, scale in METRIC_ROWS))
    rows = []
    comparison = compare(model[COMPARISON_CONVENTION], measured[COMPARISON_CONVENTION])
    for (attribute, label, unit, scale), row in zip(METRIC_ROWS, comparison):
        rows.append((f"{label} ({unit})",
                     *(_number(getattr(m, attribute), scale) for m in
                       (model["interpolated"], model["on-sample"], measured["on-sample"],
                        measured["interpolated"])),
                     _signed_percent(row["relative_difference"])))
    return Table(("Metric", "model, interpolated", "model, on-sample", "field, on-sample",
                  "field, interpolated", "model vs field"), tuple(rows))


def _poles_text(mode) -> str:
    p1, p2 = mode.poles
    if p1.imag:
        return f"{p1.real:.3g} +- {abs(p1.imag):.4g}j"
    return f"{p1.real:.3g}, {p2.real:.3g}"


def _per_pole(mode, which: int, digits: int, style: str) -> str:
    """wn (which = 0) or zeta (1) per pole as control.damp: one value for a complex pair."""
    shown = mode.damp[:1] if mode.label != "real" else mode.damp
    return ", ".join(_number(d[which], 1, digits, style) for d in shown)


def _poles_table(points) -> Table:
    rows = tuple((p.name, p.kind, p.regime, _number(p.time, 1e3), m.label, _poles_text(m),
                  _per_pole(m, 0, 1, "f"), _per_pole(m, 1, 3, "f"),
                  _number(m.time_constant, 1, 3, "g"), m.stability, f"{p.fd_max_rel_error:.1e}")
                 for p in points for m in p.modes)
    return Table(("Point", "Kind", "Regime", "t (ms)", "Mode", "Poles (1/s)", "wn (rad/s)",
                  "zeta", "tau (s)", "Stability", "FD check"), rows, "lllrlrrrrlr")


def _estimates_blocks(model, field, valid: bool) -> tuple:
    """The equivalent second-order table (no number where an estimate does not apply:
    :func:`slingctl.equivalent.does_not_apply`), why the field's do not, and when each applies."""
    from .equivalent import does_not_apply  # scipy.optimize: imported after the work, as needed

    def cells(e, run_valid=True):
        if does_not_apply(e, run_valid):
            return ("n/a", "n/a")
        return (_number(e.zeta, 1, 3), _number(e.wn, 1, 1))

    def source(e):
        return does_not_apply(e, valid) or e.note

    applies = Items(tuple(f"{e.method}: applies to {e.applies}" for e in model))
    if not field:
        return (Table(("Method", "model zeta", "model wn (rad/s)", "model: computed from"),
                      tuple((m.method, *cells(m, valid), source(m)) for m in model), "lrrl"),
                applies)
    return (Table(("Method", "model zeta", "model wn (rad/s)", "field zeta", "field wn (rad/s)",
                   "model: computed from"),
                  tuple((m.method, *cells(m, valid), *cells(f), source(m))
                        for m, f in zip(model, field)), "lrrrrl"),
            Items(tuple(f"field, {f.method}: {does_not_apply(f)}" for f in field
                        if does_not_apply(f))),
            applies)


def _parameters_table(parameters: Mapping, units: Mapping[str, str], chosen: Mapping,
                      derived: Mapping) -> Table:
    rows = [(name, str(value).lower() if isinstance(value, bool) else f"{value:g}",
             units[name], "set" if name in chosen else "default")
            for name, value in parameters.items()]
    rows += [(name, f"{d['value']:.4g}", d["unit"], "derived from them by the FMU")
             for name, d in derived.items()]
    return Table(("Parameter", "Value", "Unit", "Source"), tuple(rows), "lrll")


# -- rendering ---------------------------------------------------------------------------------

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 1.5em auto;
       padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; margin-bottom: 0.3em; }
h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; margin-top: 1.8em; }
table { border-collapse: collapse; font-size: 0.82em; margin: 0.8em 0; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.5em; }
th { background: #f3f3f3; }
figure { margin: 1em 0; }
figure img { max-width: 100%; }
figcaption { font-size: 0.85em; color: #555; }
ul { font-size: 0.9em; }
"""


def render_html(report: Report) -> str:
    """The report as one self-contained HTML page (figures embedded as base64 PNG).

    Parameters
    ----------
    report : Report
        From :func:`build_report`.

    Returns
    -------
    str
        The HTML document.
    """
    title = report.blocks[0].text
    body = "\n".join(_html_block(b, report.figures) for b in report.blocks)
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style>\n</head>\n"
            f"<body>\n{body}\n</body>\n</html>\n")


def _html_block(block, pngs: Mapping[str, bytes]) -> str:
    esc = html.escape
    if isinstance(block, Heading):
        return f"<h{block.level}>{esc(block.text)}</h{block.level}>"
    if isinstance(block, Paragraph):
        return f"<p>{esc(block.text)}</p>"
    if isinstance(block, Items):
        items = "".join(f"<li>{esc(i)}</li>" for i in block.items)
        return f"<ul>{items}</ul>" if items else ""
    if isinstance(block, Table):
        styles = ["left" if a == "l" else "right; white-space: nowrap" for a in block.alignment()]
        head = "".join(f'<th style="text-align:{a}">{esc(h)}</th>'
                       for a, h in zip(styles, block.header))
        rows = "".join("<tr>" + "".join(f'<td style="text-align:{a}">{esc(c)}</td>'
                                        for a, c in zip(styles, r)) + "</tr>" for r in block.rows)
        return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"
    caption = FIGURES[block.name]
    data = base64.b64encode(pngs[block.name]).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{esc(caption)}">'
            f"<figcaption>{esc(caption)}</figcaption></figure>")


def render_markdown(report: Report) -> str:
    """The report as Markdown, referring to the figures as PNG files beside it.

    Parameters
    ----------
    report : Report
        From :func:`build_report`.

    Returns
    -------
    str
        The Markdown document.
    """
    return "\n".join(_markdown_block(b) for b in report.blocks)


def _markdown_block(block) -> str:
    if isinstance(block, Heading):
        return f"{'#' * block.level} {block.text}\n"
    if isinstance(block, Paragraph):
        return f"{block.text}\n"
    if isinstance(block, Items):
        return "".join(f"- {i}\n" for i in block.items)
    if isinstance(block, Table):
        return markdown_table(block.header, block.rows, block.alignment())
    return f"![{FIGURES[block.name]}]({block.name}.png)\n"


# -- writing -----------------------------------------------------------------------------------

def claim_folder(outputs: Outputs, folder: str | os.PathLike) -> Path:
    """Claim `folder` for a report among the command's `outputs`, before any work.

    The folder's parent must be a writable folder; the folder itself may be missing or a
    previous report (holding only :data:`REPORT_FILES`, its ``report.json`` written by
    slingctl), which is replaced when the command ends.

    Raises
    ------
    SlingctlError
        If it cannot be written, holds files that are not a report's, is not slingctl's
        (without overwrite) or another process writes it.
    """
    return outputs.claim_folder(folder, REPORT_FILES, "report.json", "report")


def write_report(report: Report, folder: str | os.PathLike,
                 outputs: Outputs | None = None) -> Path:
    """Write report.html, report.md, report.json and the PNGs into `folder`, all or nothing.

    Everything goes into a temporary folder beside `folder`, which takes its place at the end
    (a previous report there is replaced); on any failure nothing new is left behind.

    Parameters
    ----------
    report : Report
        From :func:`build_report`.
    folder : path-like
        The report's folder (see :func:`claim_folder`).
    outputs : slingctl.outputs.Outputs, optional
        The outputs of a command that claimed `folder` (:func:`claim_folder`): the report takes
        its place when the command ends. Default: now.

    Returns
    -------
    pathlib.Path
        The folder written.
    """
    if outputs is None:
        with Outputs("slingctl report") as own:
            return write_report(report, claim_folder(own, folder), own)
    with outputs.staged_folder(folder) as staging:
        try:
            (staging / "report.html").write_text(render_html(report), encoding="utf-8")
            (staging / "report.md").write_text(render_markdown(report), encoding="utf-8")
            (staging / "report.json").write_text(
                json.dumps(report.data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
            for name, png in report.figures.items():
                (staging / f"{name}.png").write_bytes(png)
        except OSError as exc:
            raise write_error(exc, folder) from None
    return Path(folder)
