"""The nonlinear FMU's frequency response, measured with sinusoidal inputs, against the linear model.

The web's linear models hold near an operating point; a launch passes through its regimes too
fast to measure a steady response in any of them. So the test holds the web at a taut point:
a constant ``input.force.y`` pre-loads it upwards, past the rest point, where the tension line
and both radial lines are stretched (:func:`preloaded_point` finds the static equilibrium with
the FMU's own derivatives, Model Exchange). The spider is released there at rest, and a small
sinusoid is added to one input through the co-simulation inputs, one ``doStep`` per
communication step. After the transient has decayed, the output's fundamental over whole periods
gives gain and phase, compared with the linear model at the same point.

Inputs are held constant over each communication step (FMI co-simulation). The input is sampled
at each step's midpoint, so the staircase's fundamental has no delay, only the amplitude factor
``sinc(omega h / 2)``, which the measurement divides out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from scipy.optimize import brentq

from .errors import SlingctlError
from .frequency import channel_transfer_function
from .iomodel import INPUTS, io_model_at
from .linearise import _fmu_path, _instance
from .simulator import Simulator
from .trim import trim

#: Transient allowance before the measured periods, in time constants of the slowest pole.
SETTLE_TIME_CONSTANTS = 10.0
#: Whole periods of the fit (and at least MEASURE_TIME seconds).
MEASURE_PERIODS = 6
MEASURE_TIME = 0.05
#: Communication steps per period (at most MAX_STEP).
STEPS_PER_PERIOD = 400
MAX_STEP = 2e-5


@dataclass(frozen=True)
class SinePoint:
    """Gain and phase of the nonlinear FMU at one frequency, beside the linear model's.

    Attributes
    ----------
    omega : float
        rad/s.
    amplitude : float
        The sinusoid's amplitude, in the input's unit.
    gain, phase_deg : float
        Measured fundamental: output amplitude per input amplitude, and phase in degrees.
    mean_output : float
        The output's mean over the measured periods (where the web settled).
    model_gain, model_phase_deg : float
        The linear model's ``|G(j omega)|`` and ``arg G(j omega)``.
    gain_error : float
        ``gain / model_gain - 1``.
    phase_error_deg : float
        ``phase_deg - model_phase_deg``, wrapped to (-180, 180].
    always_taut : bool
        Every line stayed stretched at every communication point.
    """

    omega: float
    amplitude: float
    gain: float
    phase_deg: float
    mean_output: float
    model_gain: float
    model_phase_deg: float
    gain_error: float
    phase_error_deg: float
    always_taut: bool

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def preloaded_point(values: Mapping | None, force_y: float, *, fmu=None) -> tuple[dict, np.ndarray]:
    """Parameter values and the state of the static equilibrium under a constant upward force.

    Parameters
    ----------
    values : mapping, optional
        Parameter values (default the FMU's defaults); ``release.x0`` is set to 0.
    force_y : float
        The pre-load ``input.force.y`` in N, > 0.
    fmu : path, optional

    Returns
    -------
    values : dict
        `values` with ``input.force.y = force_y``, ``release.x0 = 0``, ``release.y0`` the
        equilibrium height and ``release.time = 0``: a co-simulation started with them sits at
        the equilibrium.
    state : numpy.ndarray
        ``(0, 0, y_eq, 0)``.
    """
    if not (math.isfinite(force_y) and force_y > 0.0):
        raise SlingctlError(f"the pre-load force must be a positive number of N, not {force_y!r}")
    loaded, state = trim({**dict(values or {}), "release.x0": 0.0},
                         {"input.force.y": float(force_y)}, fmu=fmu)
    me = _instance(_fmu_path(fmu))
    with me.lock:
        me.prepare(loaded)
        me.set_state(state)
        if not np.all(me.stretches() > 0.0):
            raise SlingctlError(f"a pre-load of {force_y:g} N leaves a line slack")
    return loaded, state


def _run(sim: Simulator, values: Mapping, input_name: str, output_name: str, omega: float,
         amplitude: float, duration: float, step: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """Communication-point times and outputs of one sinusoidal run; whether every line stayed
    taut."""
    sim.initialize(values)
    inst, known = sim.instance, sim.variables
    fmi3 = sim.fmi_version == "3"
    set_real = inst.setFloat64 if fmi3 else inst.setReal
    get_real = inst.getFloat64 if fmi3 else inst.getReal
    in_vr = [known[input_name].vr]
    out_vrs = [known[n].vr for n in (output_name, "stretch.radial1", "stretch.radial2",
                                     "stretch.tension")]
    base = float(values.get(input_name, 0.0))
    n = int(round(duration / step))
    times = step * np.arange(1, n + 1)
    outputs = np.empty(n)
    taut = True
    for k in range(n):
        t = k * step
        u = base + amplitude * math.sin(omega * (t + 0.5 * step))
        sim.call(lambda: set_real(in_vr, [u]), f"setting {input_name}")
        sim.call(lambda: inst.doStep(t, step), f"doStep at t = {t:.6g} s")
        reading = sim.call(lambda: get_real(out_vrs), "reading the outputs")
        outputs[k] = reading[0]
        taut = taut and min(reading[1:]) > 0.0
    return times, outputs, taut


def _fundamental(times: np.ndarray, signal: np.ndarray, omega: float) -> complex:
    """Least-squares phasor of the fundamental (with an offset and the second harmonic)."""
    w = omega * times
    basis = np.column_stack([np.ones_like(w), np.sin(w), np.cos(w), np.sin(2 * w),
                             np.cos(2 * w)])
    coefficients, *_ = np.linalg.lstsq(basis, signal - signal.mean(), rcond=None)
    s, c = coefficients[1], coefficients[2]
    # s sin(wt) + c cos(wt) = |.| sin(wt + phi) with phi = atan2(c, s)
    return complex(s, c)


@dataclass(frozen=True)
class SineRun:
    """The nonlinear FMU's steady response to one sinusoid (see :func:`sine_response`).

    Attributes
    ----------
    omega, amplitude : float
        rad/s, and the input's unit.
    response : complex
        Output phasor per input amplitude (gain ``abs``, phase ``angle``), the zero-order
        hold's amplitude factor divided out.
    mean_output : float
        The output's mean over the measured periods.
    always_taut : bool
        Every line stayed stretched at every communication point.
    """

    omega: float
    amplitude: float
    response: complex
    mean_output: float
    always_taut: bool


def sine_response(sim: Simulator, values: Mapping, input_name: str, output_name: str,
                  omega: float, amplitude: float, settle: float) -> SineRun:
    """Drive the co-simulation with a sinusoid on `input_name` and fit the steady response.

    Parameters
    ----------
    sim : Simulator
        The web FMU's co-simulation (re-initialised here).
    values : mapping
        Parameter values and constant inputs; the run starts at ``release.x0``, ``release.y0``
        at rest (from ``release.time = 0``).
    input_name, output_name : str
        The pair, e.g. ``"input.force.y"`` and ``"position.y"``.
    omega : float
        rad/s.
    amplitude : float
        Amplitude of the sinusoid in the input's unit, added to the input's value in `values`.
    settle : float
        Time allowed for the transient before the measured periods, s (rounded up to whole
        periods).

    Returns
    -------
    SineRun
    """
    if input_name not in INPUTS:
        raise SlingctlError(f"unknown input {input_name} (the inputs are: {', '.join(INPUTS)})")
    period = 2.0 * math.pi / omega
    step = min(MAX_STEP, period / STEPS_PER_PERIOD)
    measured_periods = max(MEASURE_PERIODS, math.ceil(MEASURE_TIME / period))
    duration = (math.ceil(settle / period) + measured_periods) * period
    times, output, taut = _run(sim, values, input_name, output_name, omega, amplitude,
                               duration, step)
    window = times > duration - measured_periods * period - 0.5 * step
    phasor = _fundamental(times[window], output[window], omega)
    held = amplitude * np.sinc(omega * step / (2.0 * math.pi))  # sin(x)/x, x = w h / 2
    return SineRun(omega, amplitude, phasor / held, float(output[window].mean()), taut)


def measure(values: Mapping, state, input_name: str, output_name: str,
            omegas: Sequence[float], amplitude: float, *, fmu=None) -> list[SinePoint]:
    """Measure the nonlinear FMU's response at `omegas` and compare with the linear model.

    Parameters
    ----------
    values, state
        The operating point, an equilibrium as :func:`slingctl.trim.trim` (or
        :func:`preloaded_point`) returns it.
    input_name, output_name : str
        The pair, e.g. ``"input.force.y"`` and ``"position.y"``.
    omegas : sequence of float
        Frequencies in rad/s.
    amplitude : float
        Amplitude of the sinusoid in the input's unit (small: the model is linear near the
        point; larger ones show how far it is).
    fmu : path, optional

    Returns
    -------
    list of SinePoint
    """
    if input_name not in INPUTS:
        raise SlingctlError(f"unknown input {input_name} (the inputs are: {', '.join(INPUTS)})")
    path = _fmu_path(fmu)
    model = io_model_at(state, values, fmu=path, inputs=(input_name,), outputs=(output_name,))
    channel = channel_transfer_function(model.pair(input_name, output_name))
    decay = float(np.min(-np.real(channel.poles())))
    if not decay > 0.0:
        raise SlingctlError("the linear model at this point does not decay: no steady response")
    points = []
    with Simulator(path) as sim:
        for omega in map(float, omegas):
            run = sine_response(sim, values, input_name, output_name, omega, amplitude,
                                SETTLE_TIME_CONSTANTS / decay)
            g = complex(np.asarray(model.system(1j * omega)).reshape(-1)[0])
            gain, phase = abs(run.response), math.degrees(np.angle(run.response))
            model_phase = math.degrees(np.angle(g))
            points.append(SinePoint(omega, amplitude, gain, phase, run.mean_output, abs(g),
                                    model_phase, gain / abs(g) - 1.0,
                                    (phase - model_phase + 180.0) % 360.0 - 180.0,
                                    run.always_taut))
    return points
