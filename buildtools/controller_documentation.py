"""The controller FMU's documentation/index.html: its law and sampling (fmu_src/controller/pid.h,
pid_instance.c), on the page layout of :mod:`buildtools.documentation`."""

from __future__ import annotations

from .controller_description import MODEL_NAME
from .documentation import FMU_STATE, documentation_page
from .variable_table import Variable

_LAW = """<h2>Controller</h2>
<p>A discrete PID controller for the spider's tension line: it measures the spider's position
y and velocity v (the web's <code>position.y</code> and <code>velocity.y</code>) and pays out
(positive) or reels in (negative) line, the web's <code>input.tensionRestLengthChange</code>.
At every sample instant (sample period Ts = <code>controller.samplePeriod</code>) it computes,
with e = <code>controller.setpoint</code> &minus; y:</p>
<ul>
<li>P = kp e;</li>
<li>D = a D<sub>prev</sub> &minus; (1 &minus; a) kp td v with a = exp(&minus;Ts / tf) (a = 0
for tf = 0): the derivative acts on the measured velocity, filtered with time constant tf;</li>
<li>I = I<sub>prev</sub> + kp Ts / ti e (only for ti &gt; 0), kept only when the output is not
pushed further into a limit (conditional integration: no wind-up);</li>
<li>output = P + I + D, clamped to [<code>controller.outputMin</code>,
<code>controller.outputMax</code>] and then to a change of at most
<code>controller.rateLimit</code> Ts from the last output.</li>
</ul>
<p>Before <code>controller.enableTime</code> (the release) the output stays 0: the line as it
is. <code>saturated</code> says whether the last sample hit the travel or the rate limit;
<code>integral</code> and <code>derivative</code> are the terms of the last sample.
exitInitializationMode refuses parameters that describe no controller (outputMin &le; 0 &le;
outputMax, outputMin &lt; outputMax, no derivative filter with the derivative off), with a
message.</p>"""

_SAMPLING = """<h2>Co-Simulation</h2>
<p>The samples are at startTime + k Ts, counted from the start time (no rounding error
accumulates). A <code>doStep</code> from t to t + h takes every sample instant in [t, t + h)
with the inputs set at t (they are held over the step), so h may be any size: shorter than Ts
(the output then changes only in the steps that hold a sample), longer than Ts (several samples
in one step), and not a divisor of Ts. The output of the last sample is visible at t + h. A
sample instant closer to t + h than 1e-9 of the time (1e-9 s below 1 s) belongs to the next step,
so a master that adds up its step sizes, and so drifts from the exact communication points by
rounding, still samples every instant once, with the inputs it means. One doStep takes at most
1e8 samples; a longer step returns Discard with a message, the FMU staying at t. The controller uses no
tolerance. There is no Model Exchange interface (a sampled controller has no continuous states)
and no directional derivative; the outputs change only in doStep, so they depend on no input
directly.</p>"""

#: The controller FMU's sections, in page order.
CONTROLLER_SECTIONS = (_LAW, _SAMPLING, FMU_STATE)


def controller_documentation_page(variables: list[Variable], fmi_version: str) -> str:
    """The controller FMU's self-contained documentation/index.html."""
    return documentation_page(variables, fmi_version, MODEL_NAME, CONTROLLER_SECTIONS)
