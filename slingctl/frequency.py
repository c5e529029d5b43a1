"""Frequency response of the linear models: Bode data, resonance, bandwidth, loop margins.

Per operating point (:class:`~slingctl.iomodel.IOModel`) and input/output pair:

- magnitude (output units per input unit) and phase (degrees, unwrapped) on a frequency grid;
- the DC gain ``D - C A^-1 B``, infinite when the channel has a pole at the origin (within
  :func:`slingctl.stability.axis_tolerance` of the model's poles: below the rest point, where
  the radial lines' y-stiffness vanishes, the pole 12 um below it is -0.009 s^-1 beside the
  fastest 204 s^-1);
- the resonance: the largest magnitude and its frequency (refined between grid points), and the
  peak over the DC gain (``M_r``; none for a response that only falls);
- the bandwidth: the first frequency where the magnitude falls 3 dB below the DC gain, as
  python-control's ``bandwidth`` and MATLAB's ``bandwidth`` define it (``10^(-3/20)`` = 0.7079
  of the DC gain, not ``1/sqrt(2)`` = 0.7071); undefined when the DC gain is zero or infinite.

These describe a steady state, so they hold at an equilibrium of the web (a trim point,
:mod:`slingctl.trim`); at a snapshot of a moving web or at a switching point they describe no
steady state of the web (:attr:`slingctl.iomodel.IOModel.note` says so).

Loop margins: the spider reels its tension line from the measured height. The loop is closed
from ``position.y`` to ``input.tensionRestLengthChange`` as ``u = -K(s) y`` (negative feedback,
paying out line, u > 0, raises the spider, so a positive gain pulls it back), with the loop
transfer function ``L = K G`` and python-control's gain and phase margins of ``L``.
:func:`pid` makes ``K`` (PID with a first-order derivative filter), :func:`parse_controller`
reads it from text.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from typing import Sequence

import control
import numpy as np
from scipy.optimize import brentq, minimize_scalar

from .errors import SlingctlError
from .iomodel import IOModel
from .stability import Stability, at_origin, axis_tolerance, stability
from .units import parse_quantity

#: The loop of :func:`loop_margins`: measured output and the actuated input.
LOOP_OUTPUT = "position.y"
LOOP_INPUT = "input.tensionRestLengthChange"
#: Points per decade of :func:`frequency_grid`.
POINTS_PER_DECADE = 100
#: The bandwidth's level: 3 dB below the DC gain, as python-control's ``bandwidth`` (dbdrop=-3).
BANDWIDTH_DROP_DB = -3.0
BANDWIDTH_DROP = 10.0 ** (BANDWIDTH_DROP_DB / 20.0)


@dataclass(frozen=True)
class PairResponse:
    """The frequency response from one input to one output at one operating point.

    Attributes
    ----------
    point, input, output : str
        Operating point name and the FMU variable names.
    omega : numpy.ndarray
        Frequencies, rad/s.
    magnitude : numpy.ndarray
        ``|G(j omega)|`` in output units per input unit.
    phase_deg : numpy.ndarray
        Phase in degrees, unwrapped, starting within (-180, 180].
    dc_gain : float
        Steady output per unit input; ``inf`` with a pole at 0, 0 when the input does not act.
    peak_gain, peak_frequency : float
        Largest magnitude and its frequency (rad/s); ``|dc_gain|`` and 0 when the magnitude
        only falls; NaN when the input does not act.
    resonance_ratio : float
        ``peak_gain / |dc_gain|`` (``M_r``) when there is a peak above 0 rad/s and the DC gain
        is finite and nonzero, else NaN.
    bandwidth : float
        First frequency (rad/s) where the magnitude drops 3 dB below ``|dc_gain|`` (to
        ``BANDWIDTH_DROP`` of it); NaN when the DC gain is 0 or infinite (see ``note``).
    note : str
        Why a number is NaN, or empty.
    """

    point: str
    input: str
    output: str
    omega: np.ndarray
    magnitude: np.ndarray
    phase_deg: np.ndarray
    dc_gain: float
    peak_gain: float
    peak_frequency: float
    resonance_ratio: float
    bandwidth: float
    note: str

    def to_dict(self, curves: bool = False) -> dict:
        """Plain data; with `curves` also the omega, magnitude and phase arrays."""
        out = {"point": self.point, "input": self.input, "output": self.output,
               "dc_gain": self.dc_gain, "peak_gain": self.peak_gain,
               "peak_frequency": self.peak_frequency, "resonance_ratio": self.resonance_ratio,
               "bandwidth": self.bandwidth, "note": self.note}
        if curves:
            out.update(omega=self.omega.tolist(), magnitude=self.magnitude.tolist(),
                       phase_deg=self.phase_deg.tolist())
        return out


def frequency_grid(models: Sequence[IOModel]) -> np.ndarray:
    """Log-spaced frequencies from a tenth of the slowest pole to ten times the fastest (poles
    at the origin, within :func:`slingctl.stability.axis_tolerance`, left out).

    Parameters
    ----------
    models : sequence of IOModel
        The models whose poles (s^-1) set the range.

    Returns
    -------
    numpy.ndarray
        Frequencies in rad/s, increasing.
    """
    radii = []
    for m in models:
        poles = np.linalg.eigvals(m.A)
        radii.extend(np.abs(poles[~at_origin(poles, axis_tolerance(poles))]))
    radii = np.asarray(radii)
    low, high = (0.1 * radii.min(), 10.0 * radii.max()) if radii.size else (1.0, 1e4)
    decades = math.log10(high / low)
    return np.logspace(math.log10(low), math.log10(high),
                       max(2, int(round(decades * POINTS_PER_DECADE)) + 1))


def _response(system: control.StateSpace, omega: np.ndarray) -> np.ndarray:
    return np.asarray(system(1j * np.asarray(omega, dtype=float)), dtype=complex).reshape(-1)


def _dc_gain(system: control.StateSpace) -> float:
    """``D - C A^-1 B``; infinite when the channel (the modes its input and output see) has a
    pole at the origin within the model's axis tolerance, 0 when the input does not act."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    channel = channel_transfer_function(system)
    if not np.any(np.asarray(channel.num[0][0])):
        return 0.0
    if np.any(at_origin(channel.poles(), axis_tolerance(np.linalg.eigvals(A)))):
        return math.inf
    return float((D - C @ np.linalg.solve(A, B))[0, 0])


def _refined_peak(system, omega: np.ndarray, magnitude: np.ndarray,
                  dc: float) -> tuple[float, float]:
    """The largest magnitude and its frequency; ``(|dc|, 0)`` when it only falls."""
    k = int(np.argmax(magnitude))
    if k == 0:
        return abs(dc), 0.0
    if k == len(omega) - 1:
        return float(magnitude[k]), float(omega[k])
    lo, hi = math.log(omega[k - 1]), math.log(omega[k + 1])
    best = minimize_scalar(lambda w: -abs(_response(system, [math.exp(w)])[0]),
                           bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    return float(-best.fun), float(math.exp(best.x))


def _bandwidth(system, dc: float, omega: np.ndarray, magnitude: np.ndarray) -> float:
    level = abs(dc) * BANDWIDTH_DROP
    below = np.flatnonzero(magnitude < level)
    if below.size == 0:
        return math.nan
    k = int(below[0])
    if k == 0:
        return float(omega[0])
    lo, hi = math.log(omega[k - 1]), math.log(omega[k])
    return float(math.exp(brentq(lambda w: abs(_response(system, [math.exp(w)])[0]) - level,
                                 lo, hi, xtol=1e-12)))


def pair_response(model: IOModel, input_name: str, output_name: str,
                  omega: np.ndarray | None = None) -> PairResponse:
    """The frequency response of one pair of `model` (see :class:`PairResponse`).

    Parameters
    ----------
    model : IOModel
        The operating point's input/output model.
    input_name, output_name : str
        FMU names of the pair, e.g. ``"input.force.y"``, ``"position.y"``.
    omega : array_like, optional
        Frequencies in rad/s; default :func:`frequency_grid` of this model.
    """
    system = model.pair(input_name, output_name)
    omega = frequency_grid([model]) if omega is None else np.asarray(omega, dtype=float)
    values = _response(system, omega)
    magnitude = np.abs(values)
    phase = np.degrees(np.unwrap(np.angle(values)))
    dc = _dc_gain(system)
    note = ""
    if not np.any(magnitude > 0.0):
        note = f"{input_name} does not act on {output_name} here"
        return PairResponse(model.name, input_name, output_name, omega, magnitude, phase, dc,
                            math.nan, math.nan, math.nan, math.nan, note)
    peak, peak_frequency = _refined_peak(system, omega, magnitude, dc)
    if math.isinf(dc):
        note = ("pole at the origin (no restoring stiffness here, within the axis tolerance): "
                "infinite DC gain, no bandwidth")
        bandwidth = ratio = math.nan
    elif dc == 0.0:
        note = "zero DC gain: no bandwidth"
        bandwidth = ratio = math.nan
    else:
        bandwidth = _bandwidth(system, dc, omega, magnitude)
        ratio = peak / abs(dc) if peak_frequency > 0.0 else math.nan
        if peak_frequency == 0.0:
            note = "no resonance: the magnitude only falls"
        elif math.isnan(bandwidth):
            note = "the magnitude stays within 3 dB of the DC gain over the grid"
    return PairResponse(model.name, input_name, output_name, omega, magnitude, phase, dc,
                        peak, peak_frequency, ratio, bandwidth, note)


# ---- the loop from position.y to the tension line ---------------------------------------------


def pid(kp: float = 0.0, ki: float = 0.0, kd: float = 0.0, tf: float = 0.0) -> control.TransferFunction:
    """``K(s) = kp + ki/s + kd s/(tf s + 1)``: a PID controller with a derivative filter.

    Units: metres of line per metre of height (kp), per metre-second (ki), per metre/second
    (kd, s); tf is the derivative filter's time constant in s (0: no filter, then kd needs
    care: an improper K).

    Parameters
    ----------
    kp : float
        Proportional gain, m/m.
    ki : float
        Integral gain, 1/s (m of line per m of height and second).
    kd : float
        Derivative gain, s.
    tf : float
        Time constant of the derivative filter, s.

    Returns
    -------
    control.TransferFunction
        ``K(s)``, from height (m) to line change (m).

    Examples
    --------
    >>> K = pid(kp=0.2, kd=0.05, tf=5e-4)
    >>> round(float(abs(K(0.0))), 6)
    0.2
    """
    for name, value in (("kp", kp), ("ki", ki), ("kd", kd), ("tf", tf)):
        if not math.isfinite(value):
            raise SlingctlError(f"controller {name} must be a finite number, not {value!r}")
    if tf < 0.0:
        raise SlingctlError(f"controller tf is a time constant, >= 0 s, not {tf!r}")
    if kd != 0.0 and tf == 0.0:
        raise SlingctlError("a derivative gain kd needs a filter time constant tf > 0")
    s = control.tf("s")
    controller = control.tf([kp], [1.0])
    if ki:
        controller = controller + ki / s
    if kd:
        controller = controller + kd * s / (tf * s + 1.0)
    return controller


_TERM = re.compile(r"^\s*(kp|ki|kd|tf|ti|td|ts)\s*=\s*(.+?)\s*$")
#: The unit of each controller term (see :func:`pid` and :class:`SampledPID`); a term may be
#: given with a unit (``tf=0.5ms``).
TERM_UNITS = {"kp": "1", "ki": "1/s", "kd": "s", "tf": "s", "ti": "s", "td": "s", "ts": "s"}
#: The terms of a continuous controller (:func:`pid`) and of a sampled one (:class:`SampledPID`,
#: the controller FMU's parameters, ``ts`` its sample period).
CONTINUOUS_TERMS = ("kp", "ki", "kd", "tf")
SAMPLED_TERMS = ("kp", "ti", "td", "tf", "ts")


@dataclass(frozen=True)
class SampledPID:
    """The controller FMU's law (``fmu_src/controller/pid.c``, limits aside), sampled every
    ``sample_period``: ``u[k] = kp e[k] + I[k] + d[k]`` with ``e = -position.y``, the integral
    ``I[k] = I[k-1] + kp Ts/ti e[k]`` (none for ti = 0) and the derivative on the measured
    ``velocity.y`` through a first-order filter, ``d[k] = a d[k-1] - (1 - a) kp td vy[k]``,
    ``a = exp(-Ts/tf)``. The web holds each output over a sample (zero-order hold) and, in the
    co-simulation at step Ts, receives it one sample later: :func:`loop_transfer` closes the
    loop as :func:`slingctl.closedloop.loop_transfer` does, through ``c2d(..., "zoh")`` and
    a one-sample delay.

    Attributes
    ----------
    kp : float
        Proportional gain, m of line per m of height.
    ti, td, tf : float
        Integral time, derivative time and derivative filter time constant, s (ti = 0: no
        integral).
    sample_period : float
        Ts, s.
    """

    kp: float
    ti: float
    td: float
    tf: float
    sample_period: float

    def __post_init__(self):
        for name in ("kp", "ti", "td", "tf", "sample_period"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise SlingctlError(f"controller {name} must be a finite number, not {value!r}")
        for name in ("ti", "td", "tf"):
            if getattr(self, name) < 0.0:
                raise SlingctlError(f"controller {name} is a time, >= 0 s, not "
                                    f"{getattr(self, name)!r}")
        if not self.sample_period > 0.0:
            raise SlingctlError(f"controller ts is a sample period, > 0 s, not "
                                f"{self.sample_period!r}")
        if self.tf > 0.0 and self.td == 0.0:  # as pid_check_parameters refuses it
            raise SlingctlError("controller tf > 0 filters a derivative term that is off "
                                "(td = 0)")

    def law(self) -> control.StateSpace:
        """The discrete law from (position.y, velocity.y) to the line change (no delay)."""
        from .closedloop import controller_law
        return controller_law(self.kp, self.td, self.tf, self.sample_period, ti=self.ti)


def parse_controller(text: str) -> tuple[dict, control.TransferFunction | SampledPID]:
    """``"kp=1,kd=1e-3,tf=1e-4"`` -> (its terms, :func:`pid` of them); with ``ts=`` the
    controller FMU's sampled law, ``"kp=0.2,td=77.7ms,tf=0.5ms,ts=0.5ms"`` -> (its terms,
    :class:`SampledPID`).

    Parameters
    ----------
    text : str
        Comma-separated ``NAME=VALUE`` terms (a value may carry its unit, e.g. ``tf=0.5ms``):
        kp, ki, kd, tf for a continuous PID (units as :func:`pid`), or kp, ti, td, tf and ts
        for the sampled one (all but kp in s).

    Returns
    -------
    tuple of (dict, control.TransferFunction or SampledPID)
        The terms given (SI), and the controller.

    Raises
    ------
    SlingctlError
        For a term that is not ``NAME=VALUE`` with a known name, a term given twice, or terms
        of both kinds.
    """
    gains: dict[str, float] = {}
    for term in text.split(","):
        match = _TERM.match(term)
        if not match:
            raise SlingctlError(f"controller terms are kp=, ki=, kd=, tf= (continuous) or kp=, "
                                f"ti=, td=, tf=, ts= (sampled, as the controller FMU), with "
                                f"values, comma-separated (e.g. kp=1,kd=1e-3,tf=1e-4 or "
                                f"kp=0.2,td=77.7ms,tf=0.5ms,ts=0.5ms): not '{term}'")
        name, number = match.groups()
        if name in gains:
            raise SlingctlError(f"controller term {name} given twice in '{text}'")
        gains[name] = parse_quantity(number, TERM_UNITS[name], f"controller {name}")
    if "ts" not in gains:
        wrong = [n for n in gains if n not in CONTINUOUS_TERMS]
        if wrong:
            raise SlingctlError(f"controller term {', '.join(wrong)} belongs to the sampled "
                                f"PID: give its sample period too (ts=, e.g. ts=0.5ms), or use "
                                f"kp, ki, kd, tf for a continuous one")
        return gains, pid(**gains)
    wrong = [n for n in gains if n not in SAMPLED_TERMS]
    if wrong:
        raise SlingctlError(f"a sampled controller (ts=) takes the controller FMU's terms kp, "
                            f"ti, td, tf, ts: not {', '.join(wrong)} (kd = kp td, ki = kp/ti)")
    return gains, SampledPID(kp=gains.get("kp", 0.0), ti=gains.get("ti", 0.0),
                             td=gains.get("td", 0.0), tf=gains.get("tf", 0.0),
                             sample_period=gains["ts"])


@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of ``L = K G`` for the loop position.y -> tension line at one point.

    Attributes
    ----------
    point : str
    gain_margin : float
        Factor by which K may grow before instability (``inf`` when the phase never crosses
        -180 deg); ``gain_margin_db`` the same in dB.
    phase_margin : float
        Degrees at the gain crossover (``inf`` when ``|L|`` never reaches 1).
    phase_crossover, gain_crossover : float
        Frequencies in rad/s (NaN when absent).
    closed_loop_poles : numpy.ndarray
        Poles of the closed loop ``u = -K y`` on the linear model (all four states and the
        controller's).
    stability : Stability
        The closed loop's verdict: stable, marginally stable or unstable, with the stated
        tolerance (:mod:`slingctl.stability`).
    note : str
    """

    point: str
    gain_margin: float
    gain_margin_db: float
    phase_margin: float
    phase_crossover: float
    gain_crossover: float
    closed_loop_poles: np.ndarray
    stability: Stability
    note: str

    @property
    def stable(self) -> bool:
        """Asymptotically stable: every closed-loop pole left of the imaginary axis."""
        return self.stability.stable

    def to_dict(self) -> dict:
        return {"point": self.point, "gain_margin": self.gain_margin,
                "gain_margin_db": self.gain_margin_db, "phase_margin": self.phase_margin,
                "phase_crossover": self.phase_crossover, "gain_crossover": self.gain_crossover,
                "closed_loop_poles": [{"re": p.real, "im": p.imag}
                                      for p in self.closed_loop_poles],
                "stable": self.stable, "stability": self.stability.verdict,
                "stability_reason": self.stability.describe(), "note": self.note}


def _finite_or(value, default: float) -> float:
    value = float(value)
    return value if math.isfinite(value) else default


def channel_transfer_function(system: control.StateSpace) -> control.TransferFunction:
    """The SISO `system` as a transfer function with only the modes its input and output see.

    The numerator's leading coefficients that vanish structurally (relative degree r: the
    first nonzero Markov parameter ``C A^(r-1) B``, exact zeros here, since positions are
    states and forces enter accelerations) are removed rather than left as round-off, which
    would put a spurious -180 deg crossing at 1e9 rad/s; then common poles and zeros (a mode
    the input cannot reach, e.g. the x-mode on the launch axis) cancel (``control.minreal``).

    Parameters
    ----------
    system : control.StateSpace
        One input and one output (SI units).

    Returns
    -------
    control.TransferFunction
        The same input/output behaviour, minimal.
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    n = A.shape[0]
    markov, power = [float(D[0, 0])], B
    for _ in range(n):
        markov.append(float((C @ power)[0, 0]))
        power = A @ power
    degree = next((r for r, m in enumerate(markov) if m != 0.0), None)
    if degree is None:
        return control.tf([0.0], [1.0])
    full = control.tf(system)
    num = np.asarray(full.num[0][0], dtype=float)
    den = np.asarray(full.den[0][0], dtype=float)
    num = np.r_[np.zeros(n + 1 - len(num)), num][degree:]
    return control.minreal(control.tf(num, den), tol=1e-6, verbose=False)


def _listed(poles: np.ndarray) -> str:
    return ", ".join(f"{p:.3g}" for p in poles)


#: What a sampled controller measures, as the controller FMU does (closedloop.MEASURED).
SAMPLED_MEASURED = (LOOP_OUTPUT, "velocity.y")


def loop_plant(model: IOModel, controller) -> "control.StateSpace | None":
    """The minimal realisation (:func:`slingctl.structure.minimal_realisation`) of what the
    controller sees: from the line to ``position.y`` (a continuous K), or to ``position.y`` and
    ``velocity.y`` (a :class:`SampledPID`); None when the line does not act (slack).

    Raises
    ------
    SlingctlError
        For a sampled controller on a model without ``velocity.y`` among its outputs.
    """
    from .structure import minimal_realisation
    measured = SAMPLED_MEASURED if isinstance(controller, SampledPID) else (LOOP_OUTPUT,)
    missing = [n for n in (LOOP_INPUT, *measured) if n not in model.inputs + model.outputs]
    if missing:
        raise SlingctlError(f"the loop needs {', '.join(missing)} in the model at "
                            f"{model.name} (a sampled PID measures position.y and velocity.y)")
    minimal = minimal_realisation(model, [LOOP_INPUT], list(measured))
    return minimal.system if minimal.order else None


def loop_transfer(model: IOModel, controller) -> "control.StateSpace | None":
    """The loop broken at the line input, ``L`` with the closed loop ``1 + L = 0``.

    Continuous ``K(s)`` (:func:`pid`, any ``control`` LTI): ``L = K G`` with ``G`` the minimal
    realisation from the line to ``position.y``. A :class:`SampledPID`: the plant to
    (position.y, velocity.y) discretised with a zero-order hold at its sample period, its law
    and one sample of delay (:func:`slingctl.closedloop.loop_transfer`), discrete.

    Parameters
    ----------
    model : IOModel
        With ``input.tensionRestLengthChange`` among its inputs and ``position.y`` (and for a
        sampled controller ``velocity.y``) among its outputs.
    controller : control.TransferFunction, control.StateSpace or SampledPID

    Returns
    -------
    control.StateSpace or None
        None when the line does not act here (the loop is open).
    """
    plant = loop_plant(model, controller)
    if plant is None:
        return None
    if isinstance(controller, SampledPID):
        from .closedloop import loop_transfer as sampled_loop
        c = controller
        plant_d = control.c2d(plant, c.sample_period, "zoh")
        return sampled_loop(plant_d, c.kp, c.td, c.tf, c.sample_period, ti=c.ti)
    return control.series(plant, control.ss(controller))


def closed_loop_poles(model: IOModel, controller) -> np.ndarray:
    """s-plane poles of the whole closed loop ``u = -K y`` on the model (every state, the
    controller's too); a sampled loop's z-poles as ``ln z / Ts`` (the delay's pole at 0 has
    no image) with the modes the loop cannot reach (:func:`slingctl.structure.minimal_realisation`
    removes them: they keep their open-loop poles)."""
    if not isinstance(controller, SampledPID):
        plant = model.pair(LOOP_INPUT, LOOP_OUTPUT)
        closed = control.feedback(control.series(controller, plant), 1, sign=-1)
        return np.sort_complex(np.asarray(control.poles(closed), dtype=complex))
    from .closedloop import _s_plane
    from .structure import minimal_realisation
    minimal = minimal_realisation(model, [LOOP_INPUT], list(SAMPLED_MEASURED))
    loop = loop_transfer(model, controller)
    z = (np.linalg.eigvals(np.asarray(control.feedback(loop, 1, sign=-1).A, dtype=float))
         if loop is not None else np.zeros(0))
    return np.sort_complex(np.concatenate([_s_plane(z, controller.sample_period),
                                           np.asarray(minimal.removed, dtype=complex)]))


def stability_margins(loop) -> tuple:
    """python-control's ``stability_margins(loop)`` (gm, pm, sm, wpg, wpc, wms), a discrete
    loop on its frequency response (``method="frd"``: its polynomial form is ill-conditioned)."""
    if control.isdtime(loop, strict=True):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return control.stability_margins(loop, method="frd")
    return control.stability_margins(loop)


def loop_margins(model: IOModel, controller) -> LoopMargins:
    """Gain and phase margins of the tension-line loop at one operating point.

    Parameters
    ----------
    model : IOModel
        Must have ``input.tensionRestLengthChange`` among its inputs and ``position.y`` among
        its outputs (and ``velocity.y`` for a :class:`SampledPID`).
    controller : control.TransferFunction or SampledPID
        ``K(s)``, e.g. from :func:`pid`, or the sampled law; the loop is ``u = -K y``.

    Notes
    -----
    The margins are those of :func:`loop_transfer`, on the minimal realisation of the plant.
    ``stability`` is that of the whole closed loop on the linear model
    (:func:`closed_loop_poles`: every state and the controller's), so an open-loop mode the
    loop cannot reach (the reference formulation's anti-damped or undamped x-mode) decides it;
    the note says so.
    """
    poles = closed_loop_poles(model, controller)
    verdict = stability(poles)
    open_loop = stability(np.linalg.eigvals(model.A))
    notes = []
    if open_loop.unstable.size:
        notes.append(f"open-loop poles with Re > 0 ({_listed(open_loop.unstable)} s^-1, the "
                     "anti-damped x-mode) stay: this loop does not move them")
    elif open_loop.on_axis.size and not verdict.stable:
        notes.append(f"open-loop poles on the imaginary axis ({_listed(open_loop.on_axis)} "
                     "s^-1) stay: this loop does not move them")
    elif verdict.verdict == "unstable":
        notes.append("the closed loop is unstable on the linear model")
    loop = loop_transfer(model, controller)
    if loop is None:
        notes.append("the tension line is slack here: the loop is open")
        return LoopMargins(model.name, math.inf, math.inf, math.inf, math.nan, math.nan, poles,
                           verdict, "; ".join(notes))
    gm, pm, _, wpc, wgc, _ = stability_margins(loop)
    gm = _finite_or(gm, math.inf)
    pm = _finite_or(pm, math.inf)
    return LoopMargins(model.name, gm, 20.0 * math.log10(gm) if gm > 0 else -math.inf, pm,
                       _finite_or(wpc, math.nan), _finite_or(wgc, math.nan), poles, verdict,
                       "; ".join(notes))
