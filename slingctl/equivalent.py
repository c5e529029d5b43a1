"""Equivalent second-order systems of a launch: four ways to read one zeta and wn from it.

The web is piecewise and nonlinear (MODEL.md section 7), so no single linear second-order system
is *the* model of a launch; each estimate here answers a different question, and its ``applies``
text says which:

``overshoot``
    zeta from the overshoot, ``-ln OS / sqrt(pi^2 + ln^2 OS)``, and wn from the peak time,
    ``pi / (tp sqrt(1 - zeta^2))``: the linear system with the same first swing.
``log-decrement``
    zeta from the decay of successive peaks about the final value on the overshoot side (one
    period apart: the web swings further on its softer side of the rest point, so peaks on
    opposite sides are not compared), wn from their spacing.
``least-squares``
    zeta and wn of the second-order step response (from the launch's y0 to its final value) that
    fits the whole record best (``scipy.optimize.least_squares``, with the response's analytic
    gradient). A record that creeps like a first-order lag has no best zeta (the fit runs
    towards zeta -> inf): at the bound ``LEAST_SQUARES_MAX_ZETA`` the estimate is NaN and its
    note gives the lag's time constant.
``bilinear``
    A bilinear oscillator (one linear stiffness per half-cycle) built from the y-modes of the
    launch and arrest operating points of :func:`slingctl.linearise.linearise`:
    ``wn = 2 w1 w2 / (w1 + w2)`` (the period is the mean of the two half-cycles' periods).

Whether an estimate stands for the record is one rule, :func:`does_not_apply`, which every
surface (CLI, report, dashboard, lessons) uses: an estimate that is NaN, of a run that is not
valid, or a least-squares fit that leaves more than :data:`LEAST_SQUARES_RESIDUAL` of the step
unexplained gives "does not apply: <why>" instead of a number.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import least_squares

from .errors import SlingctlError
from .fielddata import FieldTrajectory
from .linearise import OperatingPoint
from .metrics import log_decrement_zeta, step_metrics, zeta_from_overshoot
from .trajectory import Trajectory

#: Half-cycles smaller than this fraction of the step are noise to the logarithmic decrement
#: (the field record's jitter is about 0.05 % of its step).
NOISE_FLOOR = 0.01
#: Upper bound of the least-squares zeta: a fit that reaches it has a record that is a first-order
#: lag to within the fit (poles 4 zeta^2 = 400 times apart), whose zeta and wn it cannot tell.
LEAST_SQUARES_MAX_ZETA = 10.0
#: Within this distance of 1 - zeta^2 = 0 the fit's gradient takes its critically damped form.
CRITICAL_BAND = 1e-6
#: Operating points whose y-modes stand for the launch and the arrest half-cycles.
LAUNCH_POINT, ARREST_POINT = "mid-launch", "above rest"
#: Largest rms residual (fraction of the step) at which the least-squares fit stands for the
#: record.
LEAST_SQUARES_RESIDUAL = 0.05


@dataclass(frozen=True)
class SecondOrderEstimate:
    """One equivalent second-order system of a launch.

    Attributes
    ----------
    method : str
        ``"overshoot"``, ``"log-decrement"``, ``"least-squares"`` or ``"bilinear"``.
    zeta : float
        Damping ratio (NaN when the method does not apply to this record; see ``note``).
    wn : float
        Natural frequency in rad/s (NaN likewise).
    applies : str
        When this estimate is the right one to use.
    note : str
        What it was computed from, or why it is NaN.
    rms : float
        The least-squares fit's rms residual as a fraction of the step (NaN for the other
        methods, and when there is no step to fit).
    """

    method: str
    zeta: float
    wn: float
    applies: str
    note: str
    rms: float = math.nan

    def to_dict(self) -> dict:
        """The estimate as a plain dict."""
        return asdict(self)


def does_not_apply(estimate: SecondOrderEstimate, run_valid: bool = True) -> str:
    """``"does not apply: <why>"`` when `estimate` does not stand for its record, else "".

    The one rule of every surface: the estimate is NaN (its note says why), the run is not
    valid (:mod:`slingctl.validity`), or the least-squares fit's rms residual is above
    :data:`LEAST_SQUARES_RESIDUAL` of the step.

    Parameters
    ----------
    estimate : SecondOrderEstimate
        One method's estimate.
    run_valid : bool
        Whether the run is inside its formulation (True for a measured record).

    Returns
    -------
    str
    """
    if not run_valid:
        return "does not apply: the run is outside what its formulation represents"
    if not (math.isfinite(estimate.zeta) and math.isfinite(estimate.wn)):
        return f"does not apply: {estimate.note}"
    if estimate.method == "least-squares" and estimate.rms > LEAST_SQUARES_RESIDUAL:
        return (f"does not apply: rms residual {100 * estimate.rms:.2f} % of the step (above "
                f"{100 * LEAST_SQUARES_RESIDUAL:g} %): no second-order response fits this "
                "record")
    return ""


def judged(estimate: SecondOrderEstimate, run_valid: bool = True) -> dict:
    """The estimate as plain data under :func:`does_not_apply`: ``zeta`` and ``wn`` None where
    it does not apply, and ``does_not_apply`` the message ("" where it applies)."""
    verdict = does_not_apply(estimate, run_valid)
    data = {**estimate.to_dict(), "does_not_apply": verdict}
    return {**data, "zeta": None, "wn": None} if verdict else data


def second_order_step_response(t, zeta: float, wn: float) -> np.ndarray:
    """Unit step response of ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` from rest.

    Parameters
    ----------
    t : array_like
        Times from the step, s (negative times give 0).
    zeta : float
        Damping ratio, >= 0 (under-, critically and overdamped all work).
    wn : float
        Natural frequency, rad/s, > 0.

    Returns
    -------
    numpy.ndarray
        The response, 0 at t = 0 and tending to 1.

    Examples
    --------
    A damping ratio of 0.4 overshoots by 25.4 %, at the peak time pi / (wn sqrt(1 - zeta^2)):

    >>> import numpy as np
    >>> wn, zeta = 160.0, 0.4
    >>> tp = np.pi / (wn * np.sqrt(1 - zeta**2))
    >>> round(float(second_order_step_response([tp], zeta, wn)[0]), 4)
    1.2538
    """
    a = wn * np.clip(np.asarray(t, dtype=float), 0.0, None)
    if zeta < 1.0:
        wd = math.sqrt(1.0 - zeta * zeta)
        return 1.0 - np.exp(-zeta * a) * (np.cos(wd * a) + zeta / wd * np.sin(wd * a))
    if zeta == 1.0:
        return 1.0 - np.exp(-a) * (1.0 + a)
    root = math.sqrt(zeta * zeta - 1.0)
    fast, slow = -zeta - root, -zeta + root
    return 1.0 + (fast * np.exp(slow * a) - slow * np.exp(fast * a)) / (slow - fast)


def _step_response_gradient(t: np.ndarray, zeta: float, wn: float) -> np.ndarray:
    """d/dzeta and d/dwn of :func:`second_order_step_response`, one row per time.

    With ``a = wn t`` and ``wd = sqrt(1 - zeta^2)``: ``dS/dwn = t e^(-zeta a) sin(wd a) / wd``
    (``t`` times the impulse response) and ``dS/dzeta = e^(-zeta a) (a cos(wd a) -
    sin(wd a) / wd) / wd^2``; for zeta > 1 the same with ``wd = i r``, ``r = sqrt(zeta^2 - 1)``,
    and within ``CRITICAL_BAND`` of zeta = 1 their limits there, ``t a e^(-a)`` and
    ``-a^3 e^(-a) / 3`` (the closed forms cancel catastrophically as ``wd -> 0``).
    """
    a = wn * np.clip(t, 0.0, None)
    gap = 1.0 - zeta * zeta
    if abs(gap) < CRITICAL_BAND:
        decay = np.exp(-a)
        return np.column_stack([-a ** 3 * decay / 3.0, t * a * decay])
    if gap > 0.0:
        wd = math.sqrt(gap)
        decay, cos, sin_wd = np.exp(-zeta * a), np.cos(wd * a), np.sin(wd * a) / wd
        return np.column_stack([decay * (a * cos - sin_wd) / gap, t * decay * sin_wd])
    r = math.sqrt(-gap)
    slow, fast = np.exp((r - zeta) * a), np.exp((-r - zeta) * a)
    cosh, sinh_r = 0.5 * (slow + fast), 0.5 * (slow - fast) / r
    return np.column_stack([(a * cosh - sinh_r) / gap, t * sinh_r])


def _samples(trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Times from the release and positions y of the samples from the release on."""
    if isinstance(trajectory, Trajectory):
        t, y = trajectory.time - trajectory.release_time, trajectory.y
    elif isinstance(trajectory, FieldTrajectory):
        t, y = trajectory.t, trajectory.y
    else:
        raise SlingctlError(f"expected a Trajectory or FieldTrajectory, not "
                            f"{type(trajectory).__name__}")
    free = t >= 0.0
    if np.count_nonzero(free) < 3:
        raise SlingctlError("the trajectory has fewer than 3 samples after the release: "
                            "run it longer")
    return np.asarray(t[free], dtype=float), np.asarray(y[free], dtype=float)


def _from_overshoot(t, y, final_value, convention) -> SecondOrderEstimate:
    applies = ("a linear second-order system's step response, where it is exact; for the web it "
               "reads only the first swing (release to main peak) and lumps the launch and "
               "arrest stiffnesses into one wn")
    m = step_metrics(t, y, final_value=final_value, convention=convention)
    if not m.overshoot > 0.0:
        return SecondOrderEstimate("overshoot", math.nan, math.nan, applies,
                                   "no overshoot: the formula needs a response that passes its "
                                   "final value (zeta >= 1 is all it says)")
    if m.overshoot >= 1.0:
        return SecondOrderEstimate("overshoot", math.nan, math.nan, applies,
                                   f"overshoot {m.overshoot_percent:.1f} % is 100 % or more: "
                                   "not a damped second-order response")
    zeta = float(zeta_from_overshoot(m.overshoot))
    wn = math.pi / (m.peak_time * math.sqrt(1.0 - zeta * zeta))
    return SecondOrderEstimate("overshoot", zeta, wn, applies,
                               f"overshoot {m.overshoot_percent:.2f} %, peak time "
                               f"{m.peak_time * 1e3:.2f} ms ({convention})")


def _half_cycle_extrema(t, y, final_value) -> tuple[np.ndarray, np.ndarray]:
    """Times and amplitudes |y - y_eq| of the extrema of the half-cycles after the first
    crossing of the final value, down to the first one below the noise floor."""
    error = y - final_value
    floor = NOISE_FLOOR * abs(final_value - y[0])
    crossings = np.flatnonzero((error[1:] > 0.0) != (error[:-1] > 0.0)) + 1
    bounds = list(crossings) + [len(y)]
    times, amplitudes = [], []
    for begin, end in zip(bounds[:-1], bounds[1:]):
        k = begin + int(np.argmax(np.abs(error[begin:end])))
        if abs(error[k]) < floor or k == len(y) - 1:  # noise, or still moving at the end
            break
        times.append(t[k])
        amplitudes.append(abs(error[k]))
    return np.array(times), np.array(amplitudes)


def _from_log_decrement(t, y, final_value) -> SecondOrderEstimate:
    applies = ("a linear oscillator decaying over several cycles about its final value; the "
               "web's later cycles are small and spend their time near the rest point, where "
               "the radial stiffness vanishes, so their decay need not match the first swing's")
    times, amplitudes = _half_cycle_extrema(t, y, final_value)
    times, amplitudes = times[::2], amplitudes[::2]  # the overshoot side, a period apart
    if amplitudes.size < 2:
        return SecondOrderEstimate(
            "log-decrement", math.nan, math.nan, applies,
            f"only {amplitudes.size} peak(s) on the overshoot side above {NOISE_FLOOR:.0%} of "
            "the step: at least two, a period apart, are needed")
    zeta = log_decrement_zeta(amplitudes)
    period = (times[-1] - times[0]) / (amplitudes.size - 1)
    wn = 2.0 * math.pi / (period * math.sqrt(1.0 - zeta * zeta))
    return SecondOrderEstimate("log-decrement", zeta, wn, applies,
                               f"{amplitudes.size} successive peaks from "
                               f"{amplitudes[0] * 1e3:.3g} to {amplitudes[-1] * 1e3:.3g} mm, "
                               f"{period * 1e3:.2f} ms apart")


def _from_least_squares(t, y, final_value, guess) -> SecondOrderEstimate:
    applies = ("the whole record as one linear second-order step response (y0 and final value "
               "fixed): the best single linear stand-in, weighting the slow creep near the rest "
               "point as much as the main swing")
    y0, step = y[0], final_value - y[0]
    if step == 0.0:
        return SecondOrderEstimate("least-squares", math.nan, math.nan, applies,
                                   "zero step: the final value equals y(0)")

    def residual(p):
        return (y0 + step * second_order_step_response(t, p[0], p[1]) - y) / abs(step)

    def jacobian(p):
        return math.copysign(1.0, step) * _step_response_gradient(t, p[0], p[1])

    fit = least_squares(residual, guess, jac=jacobian,
                        bounds=([0.0, 1e-9], [LEAST_SQUARES_MAX_ZETA, np.inf]),
                        x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    rms = math.sqrt(np.mean(fit.fun ** 2))
    zeta, wn = (float(v) for v in fit.x)
    fitted = f"fit to {t.size} samples over {t[-1] * 1e3:.1f} ms, rms residual {100 * rms:.2f} %"
    if zeta >= LEAST_SQUARES_MAX_ZETA * (1.0 - 1e-9):
        lag = 1.0 / (wn * (zeta - math.sqrt(zeta * zeta - 1.0)))  # the slow pole's
        return SecondOrderEstimate(
            "least-squares", math.nan, math.nan, applies,
            f"the record creeps like a first-order lag (time constant {lag * 1e3:.3g} ms): the "
            f"fit runs to its bound zeta = {LEAST_SQUARES_MAX_ZETA:g} ({fitted}), so zeta and wn "
            "are not determined, only the lag", rms)
    return SecondOrderEstimate("least-squares", zeta, wn, applies, f"{fitted} of the step", rms)


def _from_bilinear(points: Sequence[OperatingPoint] | None) -> SecondOrderEstimate:
    applies = ("a piecewise-linear spring, one stiffness per half-cycle: the launch half-cycle "
               f"(the '{LAUNCH_POINT}' point's y-mode) and the arrest half-cycle, tension taut "
               f"(the '{ARREST_POINT}' point's y-mode); zeta from the decay over a quarter-cycle "
               "in each")
    by_name = {p.name: p for p in points or ()}
    missing = [n for n in (LAUNCH_POINT, ARREST_POINT) if n not in by_name]
    if missing:
        return SecondOrderEstimate("bilinear", math.nan, math.nan, applies,
                                   f"needs the operating points {' and '.join(missing)} of a "
                                   "linearised launch (a measured record has none)")
    modes = [by_name[n].mode("y") for n in (LAUNCH_POINT, ARREST_POINT)]
    if not all(0.0 <= m.zeta < 1.0 for m in modes):
        return SecondOrderEstimate("bilinear", math.nan, math.nan, applies,
                                   "a half-cycle's y-mode is not an underdamped oscillation "
                                   f"(zeta = {modes[0].zeta:.3g}, {modes[1].zeta:.3g})")
    w1, w2 = modes[0].wn, modes[1].wn
    decrement = sum(0.5 * math.pi * m.zeta / math.sqrt(1.0 - m.zeta ** 2) for m in modes)
    zeta = decrement / math.sqrt(math.pi ** 2 + decrement ** 2)
    return SecondOrderEstimate("bilinear", zeta, 2.0 * w1 * w2 / (w1 + w2), applies,
                               f"launch y-mode {w1:.1f} rad/s (zeta {modes[0].zeta:.3f}), arrest "
                               f"y-mode {w2:.1f} rad/s (zeta {modes[1].zeta:.3f})")


def equivalent_second_order(trajectory, *, final_value: float | None = 0.0,
                            operating_points: Sequence[OperatingPoint] | None = None,
                            convention: str = "interpolated") -> list[SecondOrderEstimate]:
    """Equivalent second-order systems of a launch, by four methods.

    Parameters
    ----------
    trajectory : Trajectory or FieldTrajectory
        A simulated launch (samples before its release are ignored) or a measured one.
    final_value : float or None
        The value y settles at, in the trajectory's y (0, the rest point, for a simulation;
        None for the last sample, as for the field record whose y is relative to its start).
    operating_points : sequence of OperatingPoint, optional
        From :func:`slingctl.linearise.linearise`; needed for the bilinear estimate (NaN with a
        note without them).
    convention : {"interpolated", "on-sample"}
        How the overshoot and peak time are read (see :func:`slingctl.metrics.step_metrics`).

    Returns
    -------
    list of SecondOrderEstimate
        overshoot, log-decrement, least-squares, bilinear, in that order.
    """
    t, y = _samples(trajectory)
    final = float(y[-1]) if final_value is None else float(final_value)
    if not math.isfinite(final):
        raise SlingctlError(f"the final value must be a finite number, not {final_value!r}")
    overshoot = _from_overshoot(t, y, final, convention)
    guess = ((overshoot.zeta, overshoot.wn) if math.isfinite(overshoot.zeta)
             else (1.0, 10.0 / t[-1]))
    return [overshoot, _from_log_decrement(t, y, final), _from_least_squares(t, y, final, guess),
            _from_bilinear(operating_points)]
