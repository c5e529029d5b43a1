"""Teaching mode, the page: the Teaching tab's layout, its two figures and its live blocks.

The tab shows the step response beside the targets (with the pinned runs), each target's
second-order requirement beside the run's equivalent ζ and ωn, the allowed region on an
s-plane with the equivalent poles in it, hints computed from the model, the web's Kr, Kt and
Cw in SI units, lesson presets and a "predict, then reveal" mode.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from dash import dcc, html

from . import docsite, figures, tables, teaching
from .run import Run

#: Where the lessons that use this tab live: the built documentation, served by the dashboard.
LESSONS_URL = docsite.PREFIX + docsite.LESSONS_PAGE
#: Component ids of the tab.
LESSON_ID = "lesson"
HINT = "hint"
#: Browser-side callback, a hint's Apply button -> the boxes: the button's id carries the
#: knobs' new values (``"name=value;name=value"``). The buttons are drawn anew with each
#: redraw, which fires the callback (Dash does for a changed set of ALL-matched inputs) with
#: nothing clicked: no update, and no round trip to the server.
APPLY_HINT_JS = """
function (clicks, ids, values) {
    const chosen = window.dash_clientside.callback_context.triggered_id;
    if (!clicks.some(Boolean) || !chosen) {
        return window.dash_clientside.no_update;
    }
    const suggested = Object.fromEntries(chosen.value.split(";").map(
        part => [part.slice(0, part.indexOf("=")), Number(part.slice(part.indexOf("=") + 1))]));
    return ids.map((id, k) => id.name in suggested ? suggested[id.name] : values[k]);
}
"""
HINT_SEARCH_ID = "hint-search"
PREDICT_ID, PREDICT_OVERSHOOT, PREDICT_SETTLING = "predict", "predict-overshoot", \
    "predict-settling"
REVEAL_ID = "reveal"
#: The calculated parameters shown in SI beside their multiples.
COEFFICIENTS = (("radial.stiffness", "Kr", "radial.stiffnessScale", "N/m"),
                ("tension.stiffness", "Kt", "tension.stiffnessScale", "N/m"),
                ("web.dragCoefficient", "Cw", "web.dragScale", "kg/s"))
REGION_COLOUR = "#2ca02c"
#: A figure's note while predict mode hides the run.
HIDDEN_FIGURE_NOTE = "Predict first: this run is hidden until Reveal"
#: A table's place while predict mode hides the run.
HIDDEN_TABLE_NOTE = "Hidden until Reveal (predict mode, Teaching tab)."


def predict_row() -> html.Div:
    """The "predict, then reveal" controls and the verdict line, above the tabs: the mode hides
    the run on every tab, and the controls stay mounted (a control inside a tab forgets its
    value when the tab is left)."""
    return html.Div([
        html.Div([
            dcc.Checklist(id=PREDICT_ID, options=[{"label": " predict, then reveal",
                                                   "value": "on"}], value=[],
                          inline=True),
            html.Label("overshoot (%)", htmlFor=PREDICT_OVERSHOOT),
            html.Div(dcc.Input(id=PREDICT_OVERSHOOT, type="number", step="any"),
                     className="guess"),
            html.Label("settling ±1 BL (ms)", htmlFor=PREDICT_SETTLING),
            html.Div(dcc.Input(id=PREDICT_SETTLING, type="number", step="any"),
                     className="guess"),
            html.Button("Reveal", id=REVEAL_ID),
        ], className="predict-row"),
        html.Div(id="prediction", className="prediction"),
    ])


def panel() -> html.Div:
    """The Teaching tab's fixed parts and the placeholders the callback fills."""
    lessons = [html.Button(label, id={"role": LESSON_ID, "name": key}, title=text,
                           className="lesson")
               for key, label, text, _ in teaching.LESSONS]
    return html.Div([
        html.H3("Design challenge: a fast launch that halts quickly"),
        html.P(["Press ", html.B("Challenge start"), " (Simulation 1's web in the physically "
                "consistent formulation, where drag only ever brakes). Then change the web — "
                "radial and tension-line stiffness, drag — until every target is met. ",
                html.A("Lessons for this tab", href=LESSONS_URL, id="lessons-link",
                       target="_blank"), "."]),
        html.Div([html.Span("Lessons: ", className="label"), *lessons], className="buttons"),
        html.Div([
            html.Div(dcc.Graph(id="teach-response", config={"displaylogo": False}),
                     className="cell"),
            html.Div([tables.table_place("targets"), html.P(id="mass-rule", className="rule"),
                      tables.table_place("coefficients")], className="cell"),
        ], className="graphs"),
        html.Div([
            html.Div(dcc.Graph(id="teach-splane", config={"displaylogo": False}),
                     className="cell"),
            html.Div([tables.table_place("requirements"),
                      html.P(id="arrest", className="rule"), html.H4("Hints from the model"),
                      html.Button("Search", id=HINT_SEARCH_ID,
                                  title="slingctl design over the three knobs (×0.1 to ×10 "
                                  "each): a few hundred launches, a few seconds"),
                      dcc.Loading(html.Div(id="hints"), type="dot")], className="cell"),
        ], className="graphs"),
        html.Details([html.Summary("What each choice does to ζ and ωn"),
                      *[html.Div([html.H4(title), html.P(text)], className="explanation")
                        for title, text in EXPLANATIONS]]),
    ], className="teaching")


#: What each design choice does to the damping ratio and natural frequency.
EXPLANATIONS = (
    ("Radial stiffness Kr",
     "Stiffer radial lines pull harder for the same stretch: the launch's ωn ∝ √(Kr/m) "
     "rises and the rise time falls (∝, not ≈: only the part of Kr along y acts, set by the "
     "release geometry, so the release ωn is 290 rad/s where √(Kr/m) is 721). The drag "
     "stays, so ζ ∝ Cw/√(Kr·m) falls: more overshoot."),
    ("Tension line Kt",
     "The tension line is slack during the launch and pulls once the spider has passed the "
     "rest point: it sets the arrest's ωn ≈ √(Kt/m) and stops the spider in a shorter "
     "distance, but its own ζ falls."),
    ("Drag Cw",
     "Web drag is the web's damping: ζ grows in proportion to Cw while ωn stays. In the "
     "consistent formulation more drag removes the overshoot and, from about twice the "
     "reference, the spider creeps to the rest point. In the reference formulation the "
     "projected drag anti-damps x: past about three times the reference the launch creates "
     "energy and the page says the run is not valid."),
)


def response(run: Run, pinned, time_range, hidden: bool) -> dict:
    """y(t) with the targets drawn: the overshoot limit, the settling band and deadline, the
    rise deadline. `hidden` hides this run's traces (predict mode, before the reveal)."""
    fig = figures.response_figure(run, pinned=pinned, time_range=time_range,
                                  title="This run against the targets")
    step = run.metrics.step * figures.MM
    by_key = teaching.TARGETS_BY_KEY
    limit = step * (1 + by_key["overshoot"].limit)
    line = {"color": "#d62728", "width": 1.5, "dash": "dash"}
    fig["layout"]["shapes"] = fig["layout"]["shapes"] + [
        {"type": "line", "xref": "paper", "x0": 0, "x1": 1, "yref": "y", "y0": limit,
         "y1": limit, "line": line, "name": "overshoot limit", "showlegend": True},
        {"type": "line", "xref": "x", "x0": by_key["settling"].limit * figures.MS,
         "x1": by_key["settling"].limit * figures.MS, "yref": "paper", "y0": 0, "y1": 1,
         "line": {**line, "color": "#2ca02c"}, "name": "settled by", "showlegend": True},
        {"type": "line", "xref": "x", "x0": by_key["rise"].limit * figures.MS,
         "x1": by_key["rise"].limit * figures.MS, "yref": "paper", "y0": 0, "y1": 1,
         "line": {**line, "color": "#9467bd"}, "name": "risen by", "showlegend": True}]
    if not hidden:
        return fig
    return figures.hide_current(fig, HIDDEN_FIGURE_NOTE, figures.hidden_step_range(run))


def _region(need: teaching.Requirements, radius: float) -> dict:
    """The allowed region (upper and lower half) as one filled polygon trace."""
    zetas = np.linspace(need.zeta_min, 0.999, 60)
    inner = np.array([max(need.sigma_min / z, need.wn_min(z)) for z in zetas])
    inner = np.minimum(inner, radius)
    unit = -zetas + 1j * np.sqrt(1 - zetas**2)
    # one closed ring sector across the real axis: inner edge down, outer arc back up
    outline = np.concatenate([inner * unit, np.conj(inner * unit)[::-1],
                              np.conj(radius * unit), (radius * unit)[::-1]])
    return figures._scatter(outline.real, outline.imag, "allowed by the targets", "region",
                            figures.CURRENT, mode="lines", fill="toself",
                            fillcolor="rgba(44,160,44,0.18)",
                            line={"color": REGION_COLOUR, "width": 1}, hoverinfo="skip")


def _equivalent_poles(zeta: float, wn: float) -> np.ndarray:
    if zeta >= 1.0:
        root = math.sqrt(zeta**2 - 1.0)
        return np.array([-wn * (zeta - root), -wn * (zeta + root)], dtype=complex)
    wd = wn * math.sqrt(1.0 - zeta**2)
    return np.array([-zeta * wn + 1j * wd, -zeta * wn - 1j * wd])


def locus_traces(locus: Mapping, label: str) -> list[dict]:
    """The y-mode poles of the release and arrest points along a control's root locus
    (:func:`slingctl.rootlocus.poles_vs_parameter` over :data:`LOCUS_MULTIPLES`)."""
    out = []
    for name, colour in (("release", "#ff7f0e"), ("above rest", "#9467bd")):
        poles = np.asarray(locus.get(name, []), dtype=complex)
        if not poles.size:
            continue
        upper = poles[:, 2:][np.arange(len(poles)), np.argmax(poles[:, 2:].imag, axis=1)]
        point = figures.POINT_LABELS.get(name, name)
        out.append(figures._scatter(
            upper.real, upper.imag, f"root locus, {label} ×{LOCUS_MULTIPLES[0]:g}–"
            f"×{LOCUS_MULTIPLES[-1]:g}: {point} y-mode", "locus", figures.CURRENT,
            mode="lines+markers", line={"color": colour, "width": 1.5},
            marker={"size": 5, "color": colour},
            hovertext=[f"{label} ×{m:g}: s = {p.real:.1f} + {p.imag:.1f}j"
                       for m, p in zip(LOCUS_MULTIPLES, upper)], hoverinfo="text"))
    return out


#: Multiples of the control the root locus runs over (fixed, so that changing the control
#: itself reuses the locus).
LOCUS_MULTIPLES = (0.25, 0.5, 1.0, 2.0, 4.0)


def splane(run: Run, pinned, hidden: bool, locus: list | None = None) -> dict:
    """The allowed region of the targets' requirements, the equivalent poles in it and the
    root locus of the control being changed (traces of :func:`locus_traces`)."""
    need = teaching.requirements(run)
    runs = [("this run", figures.CURRENT, run, None)] * (not hidden)
    runs += [(figures.pin_name(k), figures.PINNED, pin, k)
             for k, pin in enumerate(figures.pins(pinned))]
    marks = []
    for name, which, r, k in runs:
        eq = teaching.equivalent(r)
        if eq is not None:
            marks.append((name, which, k, eq, _equivalent_poles(eq[0], eq[1])))
    corner = need.sigma_min / need.zeta_min  # where the ζ ray meets the ζωn line
    poles = np.concatenate([p for *_, p in marks] + [np.array(
        [corner * (-need.zeta_min + 1j * math.sqrt(1 - need.zeta_min**2)),
         -need.wn_min(need.zeta_min) * 1.6 + 0j])]
                           + [np.asarray(t["x"]) + 1j * np.asarray(t["y"]) for t in locus or []])
    x_range, y_range = figures.splane_window(poles)
    data, annotations = figures.splane_grid(x_range, y_range)
    data.append(_region(need, math.hypot(x_range[0], y_range[1]) * 1.5))
    data += locus or []
    for name, which, k, (zeta, wn, method), p in marks:
        marker = ({"symbol": "x", "size": 13, "color": "#1f77b4", "line": {"width": 2}}
                  if which == figures.CURRENT else
                  {"symbol": "circle-open", "size": 12 + 3 * k, "color": "#7f7f7f",
                   "line": {"width": 2}})
        trace = figures._scatter(p.real, p.imag, f"{name}: ζ = {zeta:.2f}, ωn = {wn:.0f}",
                                 "equivalent-poles", which, mode="markers", marker=marker,
                                 hovertext=[f"{name} ({method}): ζ = {zeta:.3f}, ωn = "
                                            f"{wn:.1f} rad/s"] * len(p), hoverinfo="text")
        if k is not None:
            trace["meta"]["pin"] = k
        data.append(trace)
    return figures._figure(data, "Equivalent poles and the region the targets allow",
                           annotations=annotations, legend_columns=1,
                           height=figures.SPLANE_HEIGHT,
                           **figures.splane_axes(x_range, y_range))


def coefficients_table(run: Run, si: Mapping) -> tables.Table:
    """Kr, Kt, Cw in SI beside their multiples of the reference."""
    rows = tuple((name, (tables.Cell(symbol, name), tables.Cell(f"{si[name]:.4g} {unit}"),
                         tables.Cell(f"×{run.parameters[scale]:g}")))
                 for name, symbol, scale, unit in COEFFICIENTS)
    return tables.Table("coefficients", "The web in SI units",
                        (("symbol", ""), ("si", "value"), ("multiple", "multiple")), rows)


def hint_block(hint, current, failing: int, hidden: bool, valid: bool = True) -> list:
    """The Hints block: the search's answer for this design with an Apply button, or the
    button that starts the search (:mod:`.hints`).

    Parameters
    ----------
    hint : hints.Hint or None
        The remembered search of this design (None: not searched yet).
    current : StepMetrics
        This run's metrics.
    failing : int
        Targets this run misses.
    hidden, valid : bool
        Predict mode before the reveal; whether the run is a physical launch.
    """
    if hidden:
        return [html.P("Hints appear after the reveal.", className="note")]
    if not valid:
        return [html.P("This run is not a physical launch: follow the advice above first.",
                       className="note")]
    if not failing:
        return [html.P("Every target is met.", className="note")]
    if hint is None:
        return [html.P("Search: the nearest design that meets every target, changing radial "
                       "stiffness, tension-line stiffness and drag together, and what the "
                       "change buys and costs.", className="note")]
    text = html.Span(hint.text(current), className="hint-text", id="hint-text")
    if not hint.changes():
        return [html.Div(text, className="hint")]
    value = ";".join(f"{name}={v!r}" for name, v in hint.values.items())
    return [html.Div([html.Button("Apply", id={"role": HINT, "name": "design", "value": value},
                                  className="apply"), text], className="hint")]


def arrest_text(run: Run, hidden: bool) -> str:
    """Why the arrest mode's ζ and the step formula disagree (:class:`.teaching.ArrestReading`),
    computed for this run ("" when it has no underdamped arrest)."""
    if hidden:
        return "The arrest's ζ against the step formula: after the reveal."
    reading = teaching.arrest_reading(run)
    return reading.text() if reading is not None else ""


def mass_rule(run: Run, reference_mass: float) -> str:
    """The mass rule and whether the run keeps it."""
    kept = teaching.mass_kept(run, reference_mass)
    mass = float(run.parameters["spider.mass"])
    return (f"{teaching.MASS_RULE} ({reference_mass * 1e6:g} mg): this run "
            f"{mass * 1e6:g} mg — {'kept ✔' if kept else 'broken ✘: set it back'}")


def prediction_text(run: Run, overshoot, settling) -> str:
    """The student's predictions against the revealed run, with the errors."""
    parts = []
    m = run.metrics
    for label, guess, value, factor, unit, difference in (
            ("overshoot", overshoot, m.overshoot, 100.0, "%", "pp"),
            ("settling", settling, m.settling_time_absolute, 1e3, "ms", "ms")):
        if not isinstance(guess, (int, float)):
            parts.append(f"{label}: no prediction entered")
            continue
        actual = value * factor
        if not math.isfinite(actual):
            parts.append(f"{label}: predicted {guess:g} {unit}, the run never settles")
            continue
        parts.append(f"{label}: predicted {guess:g} {unit}, actual {actual:.1f} {unit}, "
                     f"error {guess - actual:+.1f} {difference}")
    return "Revealed — " + "; ".join(parts)
