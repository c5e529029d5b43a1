"""The FMU's documentation/index.html, generated from the variable table."""

from __future__ import annotations

from html import escape

from .variable_table import Variable

_INTRO = """<p>A point-mass spider on two lumped radial springs and a tension line, each of which
only pulls (Heaviside on the stretch), damped by web Stokes drag and quadratic spider drag.
The spider holds still at (release.x0, release.y0) until release.time, then the web launches it
along +y; the origin is the rest point. All parameters default to the reference formulation
(Simulation 1 of Challita, Alexander et al.); the <code>formulation.*</code> switches and
<code>radial.xFactor = 1</code> give the physically consistent formulation.</p>
<p>Co-Simulation: <code>doStep</code> integrates exactly to t + h with an adaptive
Dormand&ndash;Prince 5(4) method (relative tolerance <code>solver.tolerance</code>) and ends an
internal step on every slack/taut switch of the three lines. Model Exchange: five continuous
states, the three line stretches as event indicators, the analytic Jacobian through
<code>GetDirectionalDerivative</code>. Forces are those acting on the spider, so
m&middot;a equals the sum of the <code>force.*</code> outputs plus the input force.</p>"""


def documentation_page(variables: list[Variable], fmi_version: str) -> str:
    """A self-contained HTML page describing the model and every variable."""
    rows = []
    for v in variables:
        valid = f"[{v.min}, {v.max}]" if v.has_range else ""
        start = v.start if v.causality in ("PARAMETER", "INPUT") else ""
        rows.append("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in (
            v.name, v.vr, v.causality.lower(), v.type.lower(), v.unit, start, valid,
            v.description)) + "</tr>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>SlingshotWeb (FMI {fmi_version})</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style>
</head><body><h1>SlingshotWeb &mdash; FMI {fmi_version}</h1>
{_INTRO}
<h2>Variables</h2>
<table><tr><th>name</th><th>value reference</th><th>causality</th><th>type</th><th>unit</th>
<th>default</th><th>valid range</th><th>description</th></tr>
{chr(10).join(rows)}
</table></body></html>
"""
