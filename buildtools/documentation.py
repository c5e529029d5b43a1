"""An FMU's documentation/index.html, generated from its variable table (the web's text here,
the controller's in :mod:`buildtools.controller_documentation`).

The page stands alone (an importer has only the FMU): it states the model, its geometry, how
each interface behaves and every variable with the type names of its FMI version.
"""

from __future__ import annotations

from html import escape

from .model_description import MODEL_NAME, TYPE_TAGS, _start, fmi2_variables
from .variable_table import Variable

_MODEL = """<h2>Model</h2>
<p>A point-mass spider (<code>spider.mass</code>) on two lumped radial springs of stiffness
Kr/2 each and a tension line of stiffness Kt. Each line only pulls: its force is zero while its
stretch (length minus rest length) is negative. The spider is damped by the web's Stokes drag
(coefficient Cw) and its own quadratic drag (Cs). Kr, Kt, Cw and Cs follow from the physical
parameters and are reported as calculated parameters.</p>
<h3>Geometry</h3>
<p>The origin is the rest point, where every line is exactly at its rest length. The radial
anchors are at (&minus;Lre, 0) and (+Lre, 0), Lre = <code>radial.restLength</code>; the tension
line's anchor is at (0, &minus;Lte), Lte = <code>tension.restLength</code>. The spider pulls the
web back to (<code>release.x0</code>, <code>release.y0</code>) (y0 &lt; 0 stretches the radials)
and is launched along +y when it lets go. <code>input.tensionRestLengthChange</code> lengthens
(positive) or shortens the tension line's rest length; its anchor stays.</p>
<h3>Formulations</h3>
<p>Every parameter defaults to the reference formulation (Simulation 1 of Challita, Alexander et
al.): radial x-forces scaled by <code>radial.xFactor</code> = 0.08, the tension direction cosine
(Lte &minus; y)/lt, and drag projected on the radial angles. In the reference formulation the
x-motion is not damped while y &lt; 0 (the projection makes it locally anti-damped), so x keeps
oscillating after the launch has settled in y. <code>formulation.trueTensionDirection</code>,
<code>formulation.dragOpposesVelocity</code>, <code>formulation.signedQuadraticDrag</code>
switched on and <code>radial.xFactor</code> = 1 give the physically consistent formulation.</p>
<h3>Before the release</h3>
<p>Until <code>release.time</code> the spider holds the web still at (x0, y0): the state does not
move, the accelerations are zero and the inputs are ignored (the FMU logs a warning once when an
input is non-zero then). From <code>release.time</code> on the inputs act.</p>"""

_COSIMULATION = """<h2>Co-Simulation</h2>
<p><code>doStep</code> integrates to t + h with an adaptive Dormand&ndash;Prince 5(4) method and
ends an internal step on every slack/taut switch of the three lines, including a line that goes
taut and slack again inside one step. The inputs are held constant over each communication step
(no input interpolation). The result does not depend on the communication step size (1 ms and
0.01 ms agree to rounding), so choose it for the output you need: 0.1 ms resolves the launch
well, 1 ms is enough for the settling. If a step cannot be completed (for example parameters so
stiff that the internal steps shrink below what one call may take), <code>doStep</code> returns
Discard, the FMU stays at the communication point (the last successful time), and a shorter
step may be tried; the log message says which.</p>
<h3>Tolerance</h3>
<p>The relative tolerance is the importer's (setupExperiment / enterInitializationMode with a
defined tolerance) when it gives one, whatever <code>solver.tolerance</code> is set to; only
when the importer defines none is <code>solver.tolerance</code> used. The FMU logs the
tolerance it uses at exitInitializationMode (category logEvents). The default experiment's
tolerance is 1e-8.</p>"""

_MODEL_EXCHANGE = """<h2>Model Exchange</h2>
<p>Five continuous states (position, velocity, and <code>energy.dissipated</code>), the three
line stretches as event indicators, and a time event at <code>release.time</code> while it lies
ahead. <code>taut.*</code> are discrete: in continuous-time mode they keep the value of the
last event (each switch is a state event, so the next event mode updates them).</p>
<h2>Directional derivatives</h2>
<p><code>GetDirectionalDerivative</code> gives every output, state derivative and calculated
parameter with respect to the states and inputs, and in Initialization Mode the initial
unknowns with respect to the Real parameters and inputs. The state derivatives, the
accelerations and the dissipated power are analytic; the other outputs are central differences
of the model's outputs. The ModelStructure declares each unknown's dependencies: position and
velocity depend on no input, the accelerations and the tension force do.</p>"""

#: The FMU-state paragraph every FMU of the project shares (the glue's instance.c).
FMU_STATE = """<h2>FMU state</h2>
<p>FMU states can be taken, restored and serialized in every state but Fatal. A serialized
state has a fixed little-endian layout (the same on every platform) with a format version, the
FMI version and a CRC-32; bytes that were changed, or that come from the FMU of the other FMI
version, are refused with a message.</p>"""


#: The web FMU's sections, in page order.
WEB_SECTIONS = (_MODEL, _COSIMULATION, _MODEL_EXCHANGE, FMU_STATE)


def documentation_page(variables: list[Variable], fmi_version: str, model_name: str = MODEL_NAME,
                       sections: tuple[str, ...] = WEB_SECTIONS) -> str:
    """A self-contained HTML page describing a model (its `sections`, HTML) and every variable.

    Parameters
    ----------
    variables : list of Variable
        The model's table; the FMI 2.0 page leaves out what its model description does.
    fmi_version : {"2.0", "3.0"}
        Gives the variables' type names.
    model_name, sections
        The page's title and its text before the table of variables (default: the web's).
    """
    types = TYPE_TAGS[fmi_version]
    rows = []
    for v in fmi2_variables(variables) if fmi_version == "2.0" else variables:
        valid = f"[{v.min}, {v.max}]" if v.has_range else ""
        rows.append("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in (
            v.name, v.vr, v.causality.lower(), types[v.type], v.unit, _start(v) or "", valid,
            v.description)) + "</tr>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{model_name} (FMI {fmi_version})</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style>
</head><body><h1>{model_name} &mdash; FMI {fmi_version}</h1>
{chr(10).join(sections)}
<h2>Variables</h2>
<table><tr><th>name</th><th>value reference</th><th>causality</th><th>type</th><th>unit</th>
<th>default</th><th>valid range</th><th>description</th></tr>
{chr(10).join(rows)}
</table></body></html>
"""
