"""The spider reels its tension line to halt faster: a PID designed on the linear arrest regime,
run with the web as an SSP of two FMUs.

The loop: the controller FMU (``fmu_src/controller/``) samples the web's ``position.y`` and
``velocity.y`` every ``Ts`` and sets the web's ``input.tensionRestLengthChange`` (negative:
the spider reels line in, which pulls it back towards the anchor below). Both run at the
communication step ``h = Ts`` in a fixed-step Jacobi master (:mod:`slingctl.master` or
libcosim), so the controller's output reaches the web one step after its sample.

The design (:func:`design`) works on the linearised **arrest** regime, the operating point
"above rest" of :func:`slingctl.iomodel.linearise_io` (every line taut, the launch's speed at
the rest point). The y-subsystem from the line input to ``(position.y, velocity.y)`` is
discretised with a zero-order hold at ``Ts``; the controller, its derivative filter and a
delay of one sample close the loop as the FMUs do (limits aside): exactly for ``Ts = h`` (the
default); for ``Ts = N h`` the FMUs' delay is ``h``, shorter than the model's, a conservative
error. The rule:

- ``kp`` is fixed at :data:`KP`: it multiplies the arrest's static stiffness by ``1 + kp``
  (the constant term of the characteristic polynomial), its natural frequency by
  ``sqrt(1 + kp)`` = 1.095, within the 10 % the rise time may change; it returns the line to
  its rest length when the spider is back at rest;
- ``td`` is the smallest derivative time for which the linear arrest overshoots less than the
  target (bisection), started as :func:`predict` starts it: at the rest point at the launch's
  speed, with the controller in the state the co-simulation starts it in (filter and output
  zero; :data:`PREDICTION_ASSUMPTIONS` lists what else the prediction assumes);
- the loop is accepted only with gain margin >= 6 dB and phase margin >= 45 deg (loop broken at
  the controller output, python-control's ``stability_margins``).

The overshoot of a launch is the peak above the rest point over the release distance
(:func:`slingctl.metrics.step_metrics`), so the linear arrest's predicted peak over ``|y0|`` is
the same number.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

import numpy as np

from . import locate
from .errors import SlingctlError
from .iomodel import linearise_io
from .linearise import pole_damping
from .metrics import step_metrics
from .ssp import Component, Connection, System
from .stability import stability

if TYPE_CHECKING:  # python-control takes seconds to import: the functions import it on use
    import control

CONTROLLER_FILE = "SlingshotController.fmu"

#: The spider's limits (see the README): travel of the line end, m, and its speed, m/s.
TRAVEL = 3e-3
RATE_LIMIT = 0.5
#: Sample period of the controller and communication step of the master, s.
SAMPLE_PERIOD = 5e-4
#: Proportional gain (m of line per m of position error), see the module docstring.
KP = 0.2
#: Design targets: overshoot, and rise time relative to the open loop's.
TARGET_OVERSHOOT = 0.10
RISE_TOLERANCE = 0.10
MIN_GAIN_MARGIN_DB = 6.0
MIN_PHASE_MARGIN_DEG = 45.0
#: Horizon of the linear arrest response, s.
LINEAR_HORIZON = 0.2
#: Fewest communication steps the launch's rise time must span (:func:`check_step`), as a
#: sweep's grid (slingctl.sweep.evaluate.RISE_SAMPLES): read off samples 1/16 of the rise apart
#: (interpolated), the rise time is within 1 %, the peak time within 0.1 % and the overshoot
#: within 2e-5 of a 10 us grid's (worst of 40 random webs, radial stiffness x0.3-30 and drag
#: x0.3-3: 0.89 %, 0.07 %, 1.0e-5); at 8 steps the rise time was off by up to 3.4 %.
RISE_STEPS = 16
#: Samples of the launch :func:`check_step` reads the rise time from.
FINE_SAMPLES = 4000
#: What :func:`predict` assumes besides the linear arrest model, stated with its output.
PREDICTION_ASSUMPTIONS = (
    "the arrest entered at the rest point at the launch's speed (the linear model of the "
    "'above rest' snapshot: every line taut)",
    "the controller in its initial state there (filter and output zero), as the controller "
    "FMU starts; in the co-simulation it acts from the release on, and the line is already "
    "reeled in when the spider reaches the rest point",
    "no travel or rate limit on the line")
#: Limits that no design reaches: the controller FMU's widest travel (m) and rate (m/s), for
#: the unsaturated closed loop.
UNLIMITED_TRAVEL = 1.0
UNLIMITED_RATE = 1e3

LINE_INPUT = "input.tensionRestLengthChange"
MEASURED = ("position.y", "velocity.y")
CONNECTIONS = (Connection("web", "position.y", "controller", "measurement.position"),
               Connection("web", "velocity.y", "controller", "measurement.velocity"),
               Connection("controller", "output", "web", LINE_INPUT))


def web_fmu() -> Path:
    """The web FMU (FMI 2.0: what both masters run)."""
    return locate.fmu_path("2")


def controller_fmu() -> Path:
    """The controller FMU (FMI 2.0), from the package or a checkout's build/."""
    for folder in locate.search_folders():
        if (folder / CONTROLLER_FILE).is_file():
            return folder / CONTROLLER_FILE
    raise SlingctlError(f"FMU not found: no {CONTROLLER_FILE} in "
                        f"{' or '.join(map(str, locate.search_folders()))}; build it with "
                        "`python build_fmu.py`")


@dataclass(frozen=True)
class Arrest:
    """The linearised arrest regime: the y-subsystem and where the launch enters it.

    Attributes
    ----------
    plant : control.StateSpace
        Continuous, states (y, vy), input the line's rest-length change, outputs (y, vy).
    speed : float
        vy at the rest point, m/s (the launch's speed where it first crosses y = 0).
    release_distance : float
        ``|y0|``, m: the launch's step size.
    """

    plant: control.StateSpace
    speed: float
    release_distance: float


@dataclass(frozen=True)
class LinearPrediction:
    """The linear arrest from the rest point at the launch's speed.

    Attributes
    ----------
    overshoot : float
        Peak y over the release distance.
    peak_time : float
        Time of the peak after the rest point, s.
    max_output, max_rate : float
        Largest ``|line change|`` (m) and ``|rate|`` (m/s) the linear controller asks for.
    zeta, wn : float
        Damping ratio and natural frequency (rad/s) of the arrest y-mode (closed loop: the pole
        pair nearest the open loop's).
    stability : str
        The discrete closed loop's verdict (its poles mapped to the s-plane, ``ln z / Ts``,
        the one-sample delay's pole at 0 left out): see :mod:`slingctl.stability`.
    assumptions : tuple of str
        What the prediction rests on (:data:`PREDICTION_ASSUMPTIONS`).
    """

    overshoot: float
    peak_time: float
    max_output: float
    max_rate: float
    zeta: float
    wn: float
    stability: str
    assumptions: tuple = PREDICTION_ASSUMPTIONS


@dataclass(frozen=True)
class Design:
    """Gains, margins and linear predictions of a controller."""

    kp: float
    td: float
    tf: float
    sample_period: float
    gain_margin_db: float
    phase_margin_deg: float
    open_loop: LinearPrediction
    closed_loop: LinearPrediction

    def controller_parameters(self, travel: float = TRAVEL, rate: float = RATE_LIMIT) -> dict:
        """The controller FMU's parameter values for this design and these limits."""
        return {"controller.kp": self.kp, "controller.td": self.td, "controller.tf": self.tf,
                "controller.samplePeriod": self.sample_period, "controller.outputMin": -travel,
                "controller.outputMax": travel, "controller.rateLimit": rate}


def arrest(values: Mapping, fmu: Path | None = None) -> Arrest:
    """The arrest regime of the launch with parameter values `values` (default FMU: the web's).

    Parameters
    ----------
    values : mapping
        The web's parameter values (SI).
    fmu : path, optional
        The web FMU.

    Returns
    -------
    Arrest
        The y-subsystem of the "above rest" point and the launch's speed there.

    Raises
    ------
    SlingctlError
        If the arrest point is off the launch axis (y coupled to x).
    """
    import control
    models = linearise_io(values, fmu=fmu or web_fmu(), inputs=(LINE_INPUT,), outputs=MEASURED)
    point = next(m for m in models if m.name == "above rest")
    y = slice(2, 4)   # (x, vx, y, vy): on the launch axis the y-motion is decoupled from x
    if np.any(point.A[y, :2]) or np.any(point.C[:, :2]):
        raise SlingctlError("the arrest point is off the launch axis: the y-motion is coupled "
                            "to x and the one-axis design does not apply")
    plant = control.ss(point.A[y, y], point.B[y, :], point.C[:, y], point.D,
                       inputs=["line"], outputs=["y", "vy"], states=["y", "vy"])
    y0 = float(values.get("release.y0", -0.012))
    return Arrest(plant, float(point.state[3]), abs(y0))


def _derivative_filter(kp: float, td: float, tf: float,
                       sample_period: float) -> tuple[float, float]:
    """(pole, gain) of pid.h's filtered derivative term: ``d[k] = pole d[k-1] - gain vy[k]``."""
    pole = math.exp(-sample_period / tf) if tf > 0.0 else 0.0
    return pole, (1.0 - pole) * kp * td


def controller_law(kp: float, td: float, tf: float, sample_period: float,
                   ti: float = 0.0) -> control.StateSpace:
    """The controller FMU's law (pid.h, no limits) from (y, vy) to the line change, setpoint
    0: one state, the filtered derivative term of the previous sample, and with ``ti > 0`` a
    second, the integral term of the previous sample (``I[k] = I[k-1] - kp Ts/ti y[k]``, used
    at once, as pid.c adds it before the output).

    Parameters
    ----------
    kp : float
        Proportional gain, m of line per m of height.
    td, tf : float
        Derivative time and derivative filter time constant, s.
    sample_period : float
        Ts, s.
    ti : float
        Integral time, s (0: no integral term).

    Returns
    -------
    control.StateSpace
        Discrete at `sample_period`, inputs (y, vy), output the line change (m).
    """
    import control
    a, gain = _derivative_filter(kp, td, tf, sample_period)
    if ti <= 0.0:
        return control.ss([[a]], [[0.0, -gain]], [[a]], [[-kp, -gain]], sample_period)
    g = kp * sample_period / ti
    return control.ss([[a, 0.0], [0.0, 1.0]], [[0.0, -gain], [-g, 0.0]], [[a, 1.0]],
                      [[-kp - g, -gain]], sample_period)


def _delay(sample_period: float) -> control.StateSpace:
    import control
    return control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], sample_period)


def loop_transfer(plant_d: control.StateSpace, kp: float, td: float, tf: float,
                  sample_period: float, ti: float = 0.0) -> control.StateSpace:
    """The loop broken at the controller output (negative feedback convention).

    Parameters
    ----------
    plant_d : control.StateSpace
        The arrest plant discretised at `sample_period` (line change in m to y in m, vy in m/s).
    kp : float
        Proportional gain, m of line per m of height.
    td : float
        Derivative time, s (the derivative acts on the measured velocity).
    tf : float
        Time constant of the derivative filter, s.
    sample_period : float
        The controller's sample period, s.
    ti : float
        Integral time, s (0: none).

    Returns
    -------
    control.StateSpace
        The discrete loop transfer, one sample of delay included.
    """
    return -(controller_law(kp, td, tf, sample_period, ti) * plant_d) * _delay(sample_period)


def _closed_loop_matrix(plant_d: control.StateSpace, kp: float, td: float, tf: float,
                        sample_period: float, ti: float = 0.0) -> np.ndarray:
    """State matrix over (y, vy, derivative term, [integral term,] line input held by the
    web): the integral term of the previous sample is a state only when ``ti > 0``."""
    a, gain = _derivative_filter(kp, td, tf, sample_period)
    phi, gamma, c = plant_d.A, plant_d.B[:, 0], plant_d.C
    n = 5 if ti > 0.0 else 4
    A = np.zeros((n, n))
    A[:2, :2], A[:2, -1] = phi, gamma
    A[2, :2], A[2, 2] = -gain * c[1], a
    A[-1, :2], A[-1, 2] = -kp * c[0] - gain * c[1], a
    if ti > 0.0:   # I[k] = I[k-1] - kp Ts/ti y[k], added to the output at once (pid.c)
        g = kp * sample_period / ti
        A[3, :2], A[3, 3] = -g * c[0], 1.0
        A[-1, :2] -= g * c[0]
        A[-1, 3] = 1.0
    return A


def _s_plane(z_poles: np.ndarray, sample_period: float) -> np.ndarray:
    """Discrete poles as s-plane poles ``ln z / Ts`` (the delay's pole at 0 has no image)."""
    z = z_poles[np.abs(z_poles) > 0.0].astype(complex)
    return np.log(z) / sample_period


def _mode(poles: np.ndarray, near: complex) -> tuple[float, float]:
    """Damping ratio and natural frequency of the s-plane pole nearest `near`."""
    s = poles[np.argmin(np.abs(poles - near))]
    return pole_damping(s)[::-1]


def predict(arrest_model: Arrest, kp: float, td: float, tf: float,
            sample_period: float, ti: float = 0.0) -> LinearPrediction:
    """The linear arrest with these gains (kp = td = 0: the open loop).

    Parameters
    ----------
    arrest_model : Arrest
        From :func:`arrest`.
    kp : float
        Proportional gain, m of line per m of height.
    td : float
        Derivative time, s (the derivative acts on the measured velocity).
    tf : float
        Time constant of the derivative filter, s.
    sample_period : float
        The controller's sample period, s.
    ti : float
        Integral time, s (0: no integral term, as in the controller FMU).

    Returns
    -------
    LinearPrediction
        Overshoot, peak time (s), line travel (m) and rate (m/s), zeta and wn (rad/s).
    """
    import control
    plant_d = control.c2d(arrest_model.plant, sample_period, "zoh")
    A = _closed_loop_matrix(plant_d, kp, td, tf, sample_period, ti)
    # (y, vy, filter, [integral,] line held by the web): the controller as the co-simulation
    # starts it
    x = np.zeros(len(A))
    x[1] = arrest_model.speed
    n = int(round(LINEAR_HORIZON / sample_period))
    states = np.empty((n, len(A)))
    for k in range(n):
        states[k] = x
        x = A @ x
    y, u = states[:, 0], states[:, -1]
    s_ol = np.linalg.eigvals(arrest_model.plant.A)
    near = s_ol[np.argmax(s_ol.imag)]
    poles = _s_plane(np.linalg.eigvals(A), sample_period)
    zeta, wn = _mode(poles, near)
    k_peak = int(np.argmax(y))
    return LinearPrediction(overshoot=float(y[k_peak] / arrest_model.release_distance),
                            peak_time=k_peak * sample_period,
                            max_output=float(np.abs(u).max()),
                            max_rate=float(np.abs(np.diff(u)).max() / sample_period),
                            zeta=zeta, wn=wn, stability=stability(poles).verdict)


def margins(arrest_model: Arrest, kp: float, td: float, tf: float,
            sample_period: float, ti: float = 0.0) -> tuple[float, float]:
    """Gain margin (dB) and phase margin (deg) of the loop; inf where a margin does not exist.

    Parameters
    ----------
    arrest_model : Arrest
        From :func:`arrest`.
    kp : float
        Proportional gain, m of line per m of height.
    td : float
        Derivative time, s (the derivative acts on the measured velocity).
    tf : float
        Time constant of the derivative filter, s.
    sample_period : float
        The controller's sample period, s.
    ti : float
        Integral time, s (0: none).

    Returns
    -------
    tuple of float
        Gain margin in dB and phase margin in degrees.
    """
    import control
    plant_d = control.c2d(arrest_model.plant, sample_period, "zoh")
    with warnings.catch_warnings():   # scipy's conditioning note on the loop's polynomial form
        warnings.simplefilter("ignore")
        gm, pm, *_ = control.stability_margins(
            loop_transfer(plant_d, kp, td, tf, sample_period, ti), method="frd")
    gm_db = 20.0 * math.log10(gm) if gm is not None and np.isfinite(gm) and gm > 0 else math.inf
    return gm_db, (float(pm) if pm is not None and np.isfinite(pm) else math.inf)


def design(values: Mapping, *, target: float = TARGET_OVERSHOOT, kp: float = KP,
           sample_period: float = SAMPLE_PERIOD, tf: float | None = None,
           fmu: Path | None = None) -> Design:
    """The derivative time that meets `target` on the linear arrest (module docstring).

    Parameters
    ----------
    values : mapping
        The web's parameter values (SI).
    target : float
        The overshoot to stay below, a fraction.
    kp : float
        Proportional gain, m/m.
    sample_period : float
        The controller's sample period, s.
    tf : float, optional
        The derivative filter's time constant, s; default the sample period (the filter then
        slows with the sampling, which costs phase: at Ts = 1 ms the design has 3.1 dB and
        21 deg with tf = Ts, 5.1 dB and 41 deg with tf = 0.5 ms; both miss the margins).
    fmu : path, optional
        The web FMU.

    Returns
    -------
    Design
        Gains, margins (dB, deg) and the open- and closed-loop linear predictions.

    Raises
    ------
    SlingctlError
        No derivative time up to 1 s meets the target, or the design misses a margin.
    """
    model = arrest(values, fmu)
    tf = sample_period if tf is None else tf

    def overshoot(td: float) -> float:
        return predict(model, kp, td, tf, sample_period).overshoot

    low, high = 0.0, 1e-3
    while overshoot(high) >= target:
        low, high = high, 2.0 * high
        if high > 1.0:
            raise SlingctlError(f"no derivative time up to 1 s brings the linear arrest's "
                                f"overshoot below {target:.0%} with kp = {kp:g}")
    while high - low > 1e-6:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if overshoot(middle) >= target else (low, middle)
    gm, pm = margins(model, kp, high, tf, sample_period)
    if gm < MIN_GAIN_MARGIN_DB or pm < MIN_PHASE_MARGIN_DEG:
        raise SlingctlError(f"the design kp = {kp:g}, td = {high:.4g} s, tf = {tf:.4g} s at "
                            f"Ts = {sample_period:.4g} s has gain margin {gm:.1f} dB and "
                            f"phase margin {pm:.1f} deg (needs >= {MIN_GAIN_MARGIN_DB:g} dB "
                            f"and {MIN_PHASE_MARGIN_DEG:g} deg)")
    return Design(kp=kp, td=high, tf=tf, sample_period=sample_period, gain_margin_db=gm,
                  phase_margin_deg=pm, open_loop=predict(model, 0.0, 0.0, 0.0, sample_period),
                  closed_loop=predict(model, kp, high, tf, sample_period))


def check_step(web_values: Mapping, step: float, stop_time: float,
               fmu: Path | None = None) -> float:
    """Refuse a communication step too coarse for the metrics read off the master's samples.

    The achieved metrics are read off the samples of the master's fixed step (interpolated).
    One launch of the web alone (the open loop: the controller's output is 0 without gains)
    gives the rise time, which must span :data:`RISE_STEPS` steps.

    Parameters
    ----------
    web_values : mapping
        The web's parameter values.
    step, stop_time : float
        The communication step and the horizon, s.
    fmu : path, optional
        The web FMU.

    Returns
    -------
    float
        The open loop's rise time, s (NaN if it does not rise).

    Raises
    ------
    SlingctlError
        If the rise spans fewer than :data:`RISE_STEPS` steps (naming the largest step that
        gives it that many).
    """
    from .simulator import Simulator
    with Simulator(fmu or web_fmu()) as sim:
        launch = sim.launch(web_values, stop_time=stop_time,
                            output_interval=stop_time / FINE_SAMPLES, outputs=["position.y"])
    rise = step_metrics(launch.time, launch.y, final_value=0.0,
                        t0=launch.release_time).rise_time
    if math.isfinite(rise) and rise < RISE_STEPS * step:
        raise SlingctlError(f"the communication step (--step) {step * 1e3:g} ms is too coarse "
                            f"for the metrics read off its samples: the launch rises in "
                            f"{rise * 1e3:.3g} ms, {rise / step:.2g} steps; give a step of at "
                            f"most {rise / RISE_STEPS * 1e3:.2g} ms ({RISE_STEPS} steps per rise)")
    return rise


def check_sample_period(sample_period: float, step: float) -> None:
    """An error unless the controller's sample period is a whole number of communication steps.

    Parameters
    ----------
    sample_period, step : float
        The controller's sample period and the master's communication step, s.

    Raises
    ------
    SlingctlError
        If `sample_period` is not a positive whole multiple of `step`.
    """
    ratio = sample_period / step
    if not (step > 0.0 and ratio >= 1.0 - 1e-9 and abs(ratio - round(ratio)) <= 1e-9 * ratio):
        raise SlingctlError(f"the controller's sample period {sample_period:g} s is not a "
                            f"multiple of the communication step {step:g} s")


def system(web_values: Mapping, controller_values: Mapping, *, stop_time: float = 0.2,
           web: Path | None = None, controller: Path | None = None) -> System:
    """The web and the controller, connected (see :data:`CONNECTIONS`); default FMUs: the
    built FMI 2.0 ones.

    Parameters
    ----------
    web_values, controller_values : mapping
        Parameter values of the two FMUs (SI).
    stop_time : float
        The experiment's stop time, s.
    web, controller : path, optional
        The two FMUs.

    Returns
    -------
    System
        The system, ready for :func:`slingctl.ssp.write_ssp` or :func:`slingctl.master.run_system`.
    """
    return System("SpiderReelsTensionLine",
                  (Component("web", Path(web or web_fmu()), dict(web_values)),
                   Component("controller", Path(controller or controller_fmu()),
                             dict(controller_values))),
                  CONNECTIONS, 0.0, stop_time)


@dataclass(frozen=True)
class Limits:
    """The line's limits as the controller FMU applies them: travel (m) and rate (m/s)."""

    output_min: float
    output_max: float
    rate: float

    @classmethod
    def of(cls, controller: Mapping) -> "Limits":
        """The limits in controller parameter values (the FMU's defaults where not given)."""
        from .parameters import settable
        known = settable(controller_fmu())
        value = {n: controller.get(n, known[n].start) for n in
                 ("controller.outputMin", "controller.outputMax", "controller.rateLimit")}
        return cls(value["controller.outputMin"], value["controller.outputMax"],
                   value["controller.rateLimit"])


#: Relative distance from a limit within which the line counts as at it.
LIMIT_RTOL = 1e-9


@dataclass(frozen=True)
class Achieved:
    """Metrics of a co-simulated launch (the nonlinear model).

    Attributes
    ----------
    overshoot, rise_time, settling_time_absolute, settling_time_relative : float
        Step metrics with the rest point as final value (fraction, s).
    max_output, max_rate : float
        Largest ``|line change|`` (m) and fastest change per sample (m/s).
    time_at_travel_limit, time_at_rate_limit : float
        How long the line sat at a travel limit, and for how many samples' worth of time it
        moved at the rate limit (not onto a travel limit), s (NaN when the limits are not
        given).
    """

    overshoot: float
    rise_time: float
    settling_time_absolute: float
    settling_time_relative: float
    max_output: float
    max_rate: float
    time_at_travel_limit: float = math.nan
    time_at_rate_limit: float = math.nan


def achieved(time: np.ndarray, y: np.ndarray, line: np.ndarray, body_length: float, *,
             sample_period: float | None = None, limits: Limits | None = None) -> Achieved:
    """Step metrics of a launch (rest point as final value) and the line's travel and rate.

    Parameters
    ----------
    time : numpy.ndarray
        Sample times, s, evenly spaced (the communication points).
    y : numpy.ndarray
        The web's ``position.y``, m.
    line : numpy.ndarray
        The controller's output (line change), m.
    body_length : float
        Half-width of the absolute settling band, m.
    sample_period : float, optional
        The controller's sample period, a whole number of communication steps; default one
        step. The rate is the change per sample over it.
    limits : Limits, optional
        The controller's limits, for the time spent at each.

    Returns
    -------
    Achieved
    """
    m = step_metrics(time, y, final_value=0.0, absolute_band=body_length)
    step = float(time[1] - time[0])
    every = max(1, int(round((sample_period or step) / step)))
    changes = line[every:] - line[:-every]     # each window of one period holds one sample
    at_travel = at_rate = math.nan
    if limits is not None:
        travel = _at_limit(line, limits.output_min) | _at_limit(line, limits.output_max)
        samples = line[::every]
        # a sample moving at the full rate onto a travel limit counts as at the travel limit
        moving = (_at_limit(np.abs(np.diff(samples)), limits.rate * every * step)
                  & ~travel[::every][1:])
        at_travel = float(np.count_nonzero(travel) * step)
        at_rate = float(np.count_nonzero(moving) * every * step)
    return Achieved(overshoot=m.overshoot, rise_time=m.rise_time,
                    settling_time_absolute=m.settling_time_absolute,
                    settling_time_relative=m.settling_time_relative,
                    max_output=float(np.abs(line).max()),
                    max_rate=float(np.abs(changes).max() / (every * step)),
                    time_at_travel_limit=at_travel, time_at_rate_limit=at_rate)


def _at_limit(values: np.ndarray, limit: float) -> np.ndarray:
    return np.abs(values - limit) <= LIMIT_RTOL * abs(limit)


def unsaturated(controller: Mapping) -> dict:
    """The controller's parameter values with travel and rate limits that no design reaches.

    Parameters
    ----------
    controller : mapping
        Controller parameter values.

    Returns
    -------
    dict
    """
    return {**controller, "controller.outputMin": -UNLIMITED_TRAVEL,
            "controller.outputMax": UNLIMITED_TRAVEL, "controller.rateLimit": UNLIMITED_RATE}


#: What :func:`co_simulate` records of each run.
RECORD = {"web": ["position.y", "velocity.y"], "controller": ["output"]}
#: The controller's parameter values that hold the line (the open loop).
HELD = {"controller.kp": 0.0, "controller.td": 0.0, "controller.ti": 0.0, "controller.tf": 0.0}


@dataclass(frozen=True)
class Runs:
    """The co-simulations of a loop and their metrics.

    Attributes
    ----------
    open_loop, closed_loop, unlimited : slingctl.master.Result
        The line held, the loop as given, and the loop without the line's travel and rate
        limits (:func:`unsaturated`).
    achieved : dict
        ``{"open", "closed", "no limits"}`` to :class:`Achieved` (the time at each limit for
        the first two).
    body_length : float
        The settling band's half-width, m.
    """

    open_loop: object
    closed_loop: object
    unlimited: object
    achieved: dict
    body_length: float


def with_controller(loop: System, values: Mapping) -> System:
    """`loop` with the controller's parameter values `values` (the web's as they are)."""
    components = tuple(replace(c, parameters=dict(values)) if c.name == "controller" else c
                       for c in loop.components)
    return replace(loop, components=components)


def co_simulate(loop: System, step: float, stop_time: float, progress=None) -> Runs:
    """Run `loop` (as :func:`slingctl.ssp.read_ssp` returns it) in slingctl's master, and the
    same FMUs with the line held and without limits; read each run's metrics.

    Parameters
    ----------
    loop : System
        Components ``web`` and ``controller``, connected as :data:`CONNECTIONS`.
    step, stop_time : float
        Communication step and horizon, s.
    progress : slingctl.progress.Progress, optional
        Says each run as it starts.

    Returns
    -------
    Runs
    """
    from .master import run_system
    from .parameters import settable

    say = progress or (lambda step: None)
    web = loop.component("web")
    controller = dict(loop.component("controller").parameters)
    check_sample_period(controller.get("controller.samplePeriod",
                                       settable(controller_fmu())["controller.samplePeriod"].start),
                        step)
    say("co-simulating the closed loop")
    closed = run_system(loop, step, stop_time, RECORD)
    say("co-simulating the open loop (line held) and the loop without limits")
    opened = run_system(with_controller(loop, {**controller, **HELD}), step, stop_time, RECORD)
    free = run_system(with_controller(loop, unsaturated(controller)), step, stop_time, RECORD)
    band = float(web.parameters.get("spider.bodyLength",
                                    settable(web.fmu)["spider.bodyLength"].start))
    limits = Limits.of(controller)
    sample_period = controller.get("controller.samplePeriod",
                                   settable(controller_fmu())["controller.samplePeriod"].start)
    metrics = {label: achieved(r.time, r["web.position.y"], r["controller.output"], band,
                               sample_period=sample_period, limits=limit)
               for label, r, limit in (("open", opened, limits), ("closed", closed, limits),
                                       ("no limits", free, None))}
    return Runs(opened, closed, free, metrics, band)


def plot_runs(top, bottom, runs, body_length: float) -> None:
    """Draw y(t) on `top` and the line change on `bottom` for each run.

    Parameters
    ----------
    top, bottom : matplotlib.axes.Axes
        The two axes (time shared).
    runs : sequence of (slingctl.master.Result, str, str, str)
        Each run with its label, colour and line style.
    body_length : float
        Half-width of the band drawn around the rest point, m.
    """
    from .figures import _label

    for result, label, colour, style in runs:
        t = result.time * 1e3
        top.plot(t, result["web.position.y"] * 1e3, color=colour, ls=style, label=label)
        bottom.plot(t, result["controller.output"] * 1e3, color=colour, ls=style, label=label)
    for sign in (1, -1):
        top.axhline(sign * body_length * 1e3, color="grey", lw=0.6, ls=":")
    top.axhline(0.0, color="grey", lw=0.6)
    _label(top, "", "position.y (mm)", "Launch and arrest (band: 1 body length)")
    _label(bottom, "time (ms)", "line change (mm)", "input.tensionRestLengthChange "
           "(negative: reeled in)")


def figure(open_loop, closed_loop, body_length: float):
    """y(t) and the line change, open against closed loop (two :class:`~slingctl.master.Result`
    with ``web.position.y`` and ``controller.output``).

    Parameters
    ----------
    open_loop, closed_loop : slingctl.master.Result
        The two co-simulations.
    body_length : float
        Half-width of the band drawn around the rest point, m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .figures import _figure

    fig = _figure((7.5, 5.0))
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    plot_runs(top, bottom, ((open_loop, "open loop (line held)", "tab:blue", "-"),
                            (closed_loop, "closed loop (spider reels)", "tab:red", "-")),
              body_length)
    top.set_title("Launch and arrest: the tension line reeled by a PID (band: 1 body length)")
    return fig
