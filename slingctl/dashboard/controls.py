"""The dashboard's design controls: which parameters, in which display units, and their checks.

Each number the page shows is a parameter of the FMU in a display unit (GPa, µm, mm, mg...).
:func:`read_inputs` turns what the page holds back into SI values and refuses, with a message,
every value outside the range the FMU declares, so a refused value never reaches the FMU.
The multiples of the reference stiffness and drag also have a log slider each.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from decimal import Decimal
from typing import Mapping, Sequence

from dash import dcc, html

from ..errors import SlingctlError
from ..modeldesc import VariableInfo
from ..parameters import PRESET_DESCRIPTIONS, PRESETS, check_value

#: Log10 range of the multiple sliders (0.01x to 100x the reference), and their step.
SLIDER_DECADES = (-2.0, 2.0)
SLIDER_STEP = 0.01
#: Significant digits of a value shown in a number box.
DISPLAY_DIGITS = 6


@dataclass(frozen=True)
class Control:
    """One number box of the page, bound to one FMU parameter.

    Attributes
    ----------
    name : str
        The FMU parameter.
    label : str
        What the page calls it.
    unit : str
        Display unit ("" for a pure number).
    factor : float
        SI value of one display unit, a power of ten (1e9 for GPa).
    log_slider : bool
        Whether the box has a log slider beside it (the multiples of a reference value).
    """

    name: str
    label: str
    unit: str
    factor: float
    log_slider: bool = False


#: The number boxes, by section.
SECTIONS: tuple[tuple[str, tuple[Control, ...]], ...] = (
    ("Radial lines", (
        Control("radial.stiffnessScale", "stiffness, x reference Kr", "x", 1.0, True),
        Control("radial.E", "Young's modulus E", "GPa", 1e9),
        Control("radial.diameter", "diameter d", "µm", 1e-6),
        Control("radial.restLength", "rest length L", "mm", 1e-3))),
    ("Tension line", (
        Control("tension.stiffnessScale", "stiffness, x reference Kt", "x", 1.0, True),
        Control("tension.E", "Young's modulus E", "GPa", 1e9),
        Control("tension.diameter", "diameter d", "µm", 1e-6),
        Control("tension.restLength", "rest length L", "mm", 1e-3))),
    ("Drag", (
        Control("web.dragScale", "web drag, x reference Cw", "x", 1.0, True),
        Control("air.viscosity", "air viscosity µ", "µPa·s", 1e-6))),
    ("Spider and release", (
        Control("spider.mass", "spider mass m", "mg", 1e-6),
        Control("release.x0", "release x0", "mm", 1e-3),
        Control("release.y0", "release y0", "mm", 1e-3))),
    ("Formulation (MODEL.md section 4)", (
        Control("radial.xFactor", "radial x-force factor kx", "", 1.0),)),
)
#: Every number box, in page order.
CONTROLS: tuple[Control, ...] = tuple(c for _, group in SECTIONS for c in group)
#: The formulation switches (MODEL.md section 4): parameter and what switching it on does.
SWITCHES: tuple[tuple[str, str], ...] = (
    ("formulation.trueTensionDirection", "true tension direction, ct = (Lte + y)/lt"),
    ("formulation.dragOpposesVelocity", "drag opposes the velocity vector"),
    ("formulation.signedQuadraticDrag", "quadratic drag carries the sign of v"),
)
#: Page labels of the presets.
PRESET_LABELS = {"sim1": "Simulation 1", "sim2": "Simulation 2", "consistent": "consistent",
                 "1d": "1-D (x0 = 0)"}

#: Component ids: pattern-matching ids for the boxes and sliders, plain ids for the rest.
NUMBER = "number"
SLIDER = "slider"
SWITCHES_ID = "switches"
PRESET_ID = "preset"
RESET_ID = "reset"
STOP_ID = "stop-time"
ZOOM_ID = "time-zoom"
#: The stop-time box: ms, its range and its step (a whole number of output intervals).
STOP_RANGE_MS = (20.0, 2000.0)
STOP_STEP_MS = 0.25
#: The time-zoom choices: label and the time axis's range in ms (None: the whole launch).
ZOOMS = {"launch": ("0–60 ms (the launch)", (0.0, 60.0)), "all": ("whole run", None)}


def number_id(name: str) -> dict:
    """Dash id of the number box of parameter `name`."""
    return {"role": NUMBER, "name": name}


def slider_id(name: str) -> dict:
    """Dash id of the log slider of parameter `name`."""
    return {"role": SLIDER, "name": name}


def to_display(control: Control, value: float) -> float:
    """An SI value in the control's display unit, rounded to :data:`DISPLAY_DIGITS` digits."""
    return float(f"{value / control.factor:.{DISPLAY_DIGITS}g}")


def to_si(control: Control, shown: float) -> float:
    """A value in the control's display unit in SI.

    The factor is a power of ten, so the decimal number shown is shifted, not multiplied:
    1.6 mg gives exactly 1.6e-06 kg, as the literal does, and a preset shown in the page
    comes back unchanged.
    """
    return float(Decimal(repr(float(shown))).scaleb(round(math.log10(control.factor))))


def slider_position(multiple) -> float | None:
    """Slider position (log10) of a multiple, clipped to the slider; None if not positive."""
    if multiple is None or not multiple > 0:
        return None
    low, high = SLIDER_DECADES
    return min(high, max(low, round(math.log10(multiple), 4)))


#: Browser-side helpers of the multiples' sliders (no server round trip): a positive multiple's
#: slider position (log10, clipped to the slider, four decimals) and a position's multiple
#: (three digits).
_SLIDER_JS = """
const low = %(low)r, high = %(high)r;
const position = (multiple) => Math.round(
    Math.min(high, Math.max(low, Math.log10(multiple))) * 1e4) / 1e4;
const multiple = (place) => Number(Math.pow(10, place).toPrecision(3));
""" % {"low": SLIDER_DECADES[0], "high": SLIDER_DECADES[1]}

#: Browser-side callback, slider -> box: the box gets 10**position (three digits), unless the
#: box already holds a multiple at that position (the slider followed the box: keep its value).
SLIDER_TO_BOX_JS = """
function (place, shown) {
    %s
    if (typeof shown === "number" && shown > 0 && position(shown) === place) {
        return window.dash_clientside.no_update;
    }
    return multiple(place);
}
""" % _SLIDER_JS

#: Browser-side callback, boxes -> sliders, with no output (so the redraw, which waits for the
#: outputs of the boxes' values, does not wait for it): a multiple typed into a box that the
#: FMU accepts (inside its declared range) moves its slider (clipped to
#: it), after the current task, unless the slider already stands where the box came from (the
#: box followed the slider); a refused value leaves the slider at the plotted design.
BOX_TO_SLIDER_JS = """
function (shown, places) {
    %(helpers)s
    const ranges = %(ranges)s;
    const ctx = window.dash_clientside.callback_context;
    const names = ctx.states_list[0].map(s => s.id.name);
    for (const trigger of ctx.triggered) {
        const id = JSON.parse(trigger.prop_id.slice(0, trigger.prop_id.lastIndexOf(".")));
        const k = names.indexOf(id.name), value = trigger.value, range = ranges[id.name];
        if (k < 0 || typeof value !== "number" || !(value > 0)) continue;
        if (range && !(value >= range[0] && value <= range[1])) continue;
        if (places[k] !== null && multiple(places[k]) === value) continue;
        const slider = ctx.states_list[0][k].id;
        setTimeout(() => window.dash_clientside.set_props(slider, {value: position(value)}));
    }
}
"""

#: Browser-side callback on Enter and on leaving a box (``n_submit``, ``n_blur``), with no
#: output: the box's value is what its text says. dcc.Input (dash 4.5) reads the value it
#: compares the text with from the render where ``n_submit`` (or ``n_blur``) last changed, so
#: after Reset, a lesson, a hint or a slider set the box, typing back the value typed before
#: sends nothing: the box says 5, the plots show x1. This callback sets the value from the text
#: (an empty or unreadable text is None: refused) whenever the two differ, and only then, so
#: an edit dcc.Input did send is not sent twice.
COMMIT_BOX_JS = """
function (submits, blurs) {
    const ctx = window.dash_clientside.callback_context;
    const ids = ctx.states_list[0].map(s => s.id), values = ctx.states_list[0].map(s => s.value);
    for (const trigger of ctx.triggered) {
        const key = trigger.prop_id.slice(0, trigger.prop_id.lastIndexOf("."));
        const element = document.getElementById(key);
        if (!element) continue;
        const k = ids.findIndex(id => id.name === JSON.parse(key).name);
        const text = element.value.trim();
        const typed = (text === "" || element.validity.badInput || !isFinite(Number(text)))
            ? null : Number(text);
        const held = (typeof values[k] === "number" && isFinite(values[k])) ? values[k] : null;
        if (k >= 0 && typed !== held) {
            window.dash_clientside.set_props(ids[k], {value: typed});
        }
    }
}
"""


def box_to_slider_js(variables: Mapping[str, VariableInfo]) -> str:
    """:data:`BOX_TO_SLIDER_JS` with the FMU's declared range of each multiple with a slider.

    Parameters
    ----------
    variables : mapping of str to VariableInfo
        The FMU's settable parameters (``slingctl.parameters.settable``).
    """
    ranges = {c.name: [to_display(c, variables[c.name].min), to_display(c, variables[c.name].max)]
              for c in CONTROLS if c.log_slider}
    return BOX_TO_SLIDER_JS % {"helpers": _SLIDER_JS, "ranges": json.dumps(ranges)}


def display_values(parameters: Mapping) -> dict:
    """What the page shows for a full parameter set.

    Parameters
    ----------
    parameters : mapping
        Every controlled parameter, SI (e.g. from
        :func:`~slingctl.dashboard.run.preset_parameters`).

    Returns
    -------
    dict
        ``{"numbers": {name: display value}, "switches": [names switched on]}``.
    """
    return {"numbers": {c.name: to_display(c, parameters[c.name]) for c in CONTROLS},
            "switches": [name for name, _ in SWITCHES if parameters[name]]}


def controlled(parameters: Mapping) -> dict:
    """The values of the parameters the page controls, from a full parameter set."""
    names = [c.name for c in CONTROLS] + [name for name, _ in SWITCHES]
    return {name: parameters[name] for name in names}


def read_inputs(variables: Mapping[str, VariableInfo], numbers: Mapping,
                switches_on: Sequence[str]) -> tuple[dict, dict]:
    """SI parameter values from the page's boxes, with a refusal for each bad box.

    Parameters
    ----------
    variables : mapping of str to VariableInfo
        The FMU's settable parameters (``slingctl.parameters.settable``).
    numbers : mapping
        ``{name: display value or None}`` as the page's number boxes hold them (None for an
        empty or unreadable box).
    switches_on : sequence of str
        The formulation switches that are on.

    Returns
    -------
    values : dict
        ``{name: SI value}`` of every accepted box and every switch.
    refusals : dict
        ``{name: message}`` for each box whose value is not a number or lies outside the
        range the FMU declares; the message gives the range in the display unit.
    """
    values = {name: name in switches_on for name, _ in SWITCHES}
    refusals = {}
    for control in CONTROLS:
        raw = numbers.get(control.name)
        info = variables[control.name]
        if not isinstance(raw, (int, float)) or isinstance(raw, bool):
            refusals[control.name] = f"{control.label}: enter a number"
            continue
        try:
            values[control.name] = check_value(info, to_si(control, raw))
        except SlingctlError:
            refusals[control.name] = _range_message(control, info, raw)
    return values, refusals


def read_stop_time(shown) -> tuple[float | None, str]:
    """The stop time in s from its box (ms), or None and a refusal message.

    Accepted: a number in :data:`STOP_RANGE_MS` that is a whole number of
    :data:`STOP_STEP_MS` (the page's output interval).
    """
    low, high = STOP_RANGE_MS
    steps = shown / STOP_STEP_MS if isinstance(shown, (int, float)) else math.nan
    if not (low <= steps * STOP_STEP_MS <= high and abs(steps - round(steps)) < 1e-9):
        return None, (f"stop time = {shown} ms refused: enter {low:g} to {high:g} ms in steps "
                      f"of {STOP_STEP_MS:g} ms; the plots show the last accepted design")
    return round(steps) * STOP_STEP_MS * 1e-3, ""


def _range_message(control: Control, info: VariableInfo, raw: float) -> str:
    unit = f" {control.unit}" if control.unit else ""
    low, high = (to_display(control, bound) for bound in (info.min, info.max))
    return (f"{control.label} = {raw:g}{unit} refused: the FMU accepts {low:g} to {high:g}{unit} "
            f"({control.name}); the plots show the last accepted design")


def panel(parameters: Mapping, stop_ms: float) -> html.Div:
    """The controls column: preset and reset, every number box and slider, the switches,
    the stop time and the time axis's zoom.

    Parameters
    ----------
    parameters : mapping
        The full parameter set the page starts with (SI).
    stop_ms : float
        The stop time the page starts with, ms.

    Returns
    -------
    dash.html.Div
    """
    shown = display_values(parameters)
    sections = [html.Div([
        dcc.Dropdown(id=PRESET_ID, value="sim1", clearable=False,
                     options=[{"label": PRESET_LABELS[p], "value": p, "title":
                               PRESET_DESCRIPTIONS[p]} for p in PRESETS]),
        html.Button("Reset", id=RESET_ID, title="back to the chosen preset's values"),
    ], className="preset-row")]
    for title, group in SECTIONS:
        rows = [_row(c, shown["numbers"][c.name]) for c in group]
        if title.startswith("Formulation"):
            rows.append(dcc.Checklist(id=SWITCHES_ID, value=shown["switches"],
                                      options=[{"label": text, "value": name}
                                               for name, text in SWITCHES]))
        sections.append(html.Fieldset([html.Legend(title), *rows]))
    sections.append(html.Fieldset([
        html.Legend("Run"),
        html.Div([html.Label("stop time", className="label", htmlFor=STOP_ID),
                  dcc.Input(id=STOP_ID, type="number", value=stop_ms, debounce=True,
                            step="any", className="number"),
                  html.Span("ms", className="unit")], className="control"),
        html.Div([html.Label("time axis", className="label"),
                  dcc.RadioItems(id=ZOOM_ID, value="all", inline=True,
                                 options=[{"label": text, "value": key}
                                          for key, (text, _) in ZOOMS.items()])],
                 className="control")]))
    return html.Div(sections, className="controls")


def _row(control: Control, shown: float) -> html.Div:
    box = dcc.Input(id=number_id(control.name), type="number", value=shown, debounce=True,
                    step="any", className="number")
    unit = html.Span(control.unit, className="unit")
    parts = [html.Label(control.label, className="label"), box, unit]
    if control.log_slider:
        low, high = SLIDER_DECADES
        marks = {d: f"{10.0 ** d:g}x" for d in range(int(low), int(high) + 1)}
        parts.append(html.Div(dcc.Slider(
            id=slider_id(control.name), min=low, max=high, step=SLIDER_STEP, marks=marks,
            value=slider_position(shown), updatemode="drag", allow_direct_input=False),
            className="slider"))
    return html.Div(parts, className="control")
