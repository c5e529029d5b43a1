"""An FMU's documentation/index.html, generated from its variable table (the web's text here,
the controller's in :mod:`buildtools.controller_documentation`).

The page stands alone (an importer has only the FMU): it states the model, its geometry, how
each interface behaves and every variable with the type names of its FMI version.
"""

from __future__ import annotations

from html import escape

from . import dependencies
from .model_description import DEFAULT_EXPERIMENT, MODEL_NAME, TYPE_TAGS, _start, fmi2_variables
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
and is launched along +y when it lets go. <code>input.tensionRestLengthChange</code> = u lengthens
(positive) or shortens the tension line's rest length to Lte + u; its anchor stays. The line's
stiffness follows its rest length: Kt(u) = Et At / (Lte + u) = Kt Lte / (Lte + u), with Kt =
<code>tension.stiffness</code> (its value at u = 0), so u changes the tension force through both
the stretch and the stiffness.</p>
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
stiff that the 2e6 internal steps one call may take are spent before the step's end, or the
internal step falls below 1e-14 of the time), <code>doStep</code> returns Discard, the FMU stays
at the communication point (the last successful time), and a shorter step may be tried; the
log message says how far the internal steps got and which communication step to use. A doStep
gives up only then, never on an estimate of the steps still to come.</p>
<h3>Stop time</h3>
<p>A stop time the importer defines (setupExperiment / enterInitializationMode) binds: a doStep
that would end past it (by more than 1e-9 of it) is an error, as the standard requires.</p>
<h3>Tolerance</h3>
<p>The relative tolerance is the importer's (setupExperiment / enterInitializationMode with a
defined tolerance) when it gives one, whatever <code>solver.tolerance</code> is set to; only
when the importer defines none is <code>solver.tolerance</code> used. The FMU logs the
tolerance it uses at exitInitializationMode (category logEvents).</p>"""

_MODEL_EXCHANGE = """<h2>Model Exchange</h2>
<p>Five continuous states (position, velocity, and <code>energy.dissipated</code>), the three
line stretches as event indicators, and a time event at <code>release.time</code> while it lies
ahead. <code>taut.*</code> are discrete: in continuous-time mode they keep the value of the
last event (each switch is a state event, so the next event mode updates them). The importer
integrates, so its tolerance is its own solver's: the FMU neither uses nor logs one, and
<code>solver.tolerance</code> has no effect here. A stop time the importer defines binds its own
integration: the FMU answers at any time it is set to (CVODE, for one, evaluates the model past
its output point and interpolates back).</p>
<h2>Directional derivatives</h2>
<p><code>GetDirectionalDerivative</code> gives every output, state derivative and calculated
parameter with respect to the states and inputs, and in Initialization Mode the initial
unknowns with respect to the Real parameters and inputs. The state derivatives, the
accelerations and the dissipated power are analytic; the other outputs are central differences
of the model's outputs. They are also given in Terminated (and, in FMI 2, the Error state), for
debugging. The ModelStructure declares each unknown's direct dependencies (the list of what each
input acts on is above).</p>"""

#: The FMU-state paragraph every FMU of the project shares (the glue's instance.c).
FMU_STATE = """<h2>FMU state</h2>
<p>FMU states can be taken, restored and serialized in every state but Fatal. A serialized
state has a fixed little-endian layout (the same on every platform) with a format version, the
FMI version and a CRC-32; bytes that were changed, or that come from the FMU of the other FMI
version, are refused with a message.</p>"""


_LOGGING = {
    "2.0": """<h2>Logging and the call sequence</h2>
<p>Log categories: logEvents (what the FMU decided), logStatusWarning, logStatusDiscard and
logStatusError; every message carries the category of its status. With loggingOn = false the
FMU still reports warnings and errors (FMI 2.0.5 section 2.1.3); fmi2SetDebugLogging switches
the named categories (all of them for nCategories = 0). Each function may be called in the
states the tables of FMI 2.0.5 sections 3.2.3 and 4.2.4 allow it; a call that returns fmi2Error
leaves the FMU in the Error state, where the getters (for debugging), the FMU state functions,
fmi2SetDebugLogging, fmi2Reset and fmi2FreeInstance remain.</p>""",
    "3.0": """<h2>Logging and the call sequence</h2>
<p>Log categories: logEvents (what the FMU decided), logStatusWarning, logStatusDiscard and
logStatusError; every message carries the category of its status. With loggingOn = false the
FMU calls no logger at all; fmi3SetDebugLogging switches the named categories (all of them for
nCategories = 0). Each function may be called in the states FMI 3.0.2 allows it; a call that
returns fmi3Error leaves the FMU in Terminated (section 2.3.1), where the getters (for
debugging), the FMU state functions, fmi3Reset and fmi3FreeInstance remain.</p>""",
}


def _input_effects(variables: list[Variable]) -> str:
    """Which outputs and state derivatives each input acts on directly, as the ModelStructure
    declares it (buildtools.dependencies)."""
    unknowns = [v.name for v in variables if v.causality in ("OUTPUT", "LOCAL")]
    items = []
    for v in variables:
        if v.causality != "INPUT":
            continue
        acted_on = [u for u in unknowns if v.name in dependencies.continuous(u)]
        items.append(f"<li><code>{escape(v.name)}</code>: "
                     + ", ".join(f"<code>{escape(u)}</code>" for u in acted_on) + "</li>")
    return ("<h3>What each input acts on</h3>\n<p>The outputs and state derivatives that depend "
            "directly on each input (the ModelStructure's dependencies); the others follow "
            "through the states.</p>\n<ul>\n" + "\n".join(items) + "\n</ul>")


def _default_experiment() -> str:
    e = DEFAULT_EXPERIMENT
    return (f"<h3>Default experiment</h3>\n<p>From {e['startTime']} s to {e['stopTime']} s (a "
            f"launch and its settling), relative tolerance {e['tolerance']}, communication step "
            f"{e['stepSize']} s (modelDescription.xml's DefaultExperiment).</p>")


def web_sections(variables: list[Variable], fmi_version: str) -> tuple[str, ...]:
    """The web FMU's sections, in page order."""
    return (_MODEL, _input_effects(variables), _default_experiment(), _COSIMULATION,
            _MODEL_EXCHANGE, _LOGGING[fmi_version], FMU_STATE)


def documentation_page(variables: list[Variable], fmi_version: str, model_name: str = MODEL_NAME,
                       sections: tuple[str, ...] | None = None) -> str:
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
    sections = web_sections(variables, fmi_version) if sections is None else sections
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
