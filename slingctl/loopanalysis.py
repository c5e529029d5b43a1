"""Loop analysis of the tension-line loop at one operating point, with any controller.

The loop is :func:`slingctl.frequency.loop_transfer`: ``L = K G`` broken at the line input,
``G`` the minimal realisation from ``input.tensionRestLengthChange`` to ``position.y`` (and
``velocity.y`` for the sampled PID, whose loop is discrete with its zero-order hold and one
sample of delay), closed as ``u = -K y``. Everything below is python-control on ``L``:

- **margins**: ``stability_margins`` (gain, phase; all crossovers with ``returnall``);
- **delay margin**: the smallest ``PM_i / wc_i`` over the gain crossovers (phase margin in rad
  over the crossover frequency): the extra pure delay, s, that the loop tolerates;
- **disk margin** (balanced, skew 0): ``disk_margins`` on the frequency grid: alpha, the
  simultaneous gain (dB) and phase (deg) variation the loop tolerates;
- **sensitivity** ``S = 1/(1 + L)`` and **complementary sensitivity** ``T = L/(1 + L)``:
  their peaks ``Ms`` and ``Mt`` (grid, refined by bounded Brent;
  ``Ms = 1/sm`` with python-control's stability margin ``sm``);
- **Nyquist**: ``nyquist_response``'s count of clockwise encirclements of -1, ``N``; with
  ``P`` open-loop poles of ``L`` right of the axis (outside the unit circle), the closed loop
  has ``Z = N + P`` (the Nyquist criterion; tested against its poles);
- **Evans root locus** of ``k L`` over gain multiples ``k`` of the controller
  (``root_locus_map``); the gain multiples where it crosses the stability boundary are the
  gain margins (for a continuous loop, and as ``z`` on the unit circle for the sampled one).

The frequencies span a tenth of the slowest to ten times the fastest pole or zero of ``L``
(:data:`POINTS_PER_DECADE` per decade), a sampled loop's stopping short of the Nyquist
frequency ``pi/Ts``. Units: frequencies in rad/s, margins as factors, dB and degrees, the delay
margin in s; ``S`` and ``T`` are ratios (m/m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from .frequency import (FAR, POINTS_PER_DECADE, LoopMargins, SampledPID, loop_margins,
                        loop_transfer, refined_peak, stability_margins)
from .iomodel import IOModel
from .stability import at_origin, axis_tolerance, stability

#: Default gain multiples of the root locus: 10^-2 to 10^2 of the controller.
LOCUS_GAINS = np.logspace(-2.0, 2.0, 401)
#: Points of the disk margin's refinement between the grid neighbours of the worst frequency.
DISK_REFINE = 401
#: A sampled loop's grid ends this fraction of the Nyquist frequency below it.
NYQUIST_FRACTION = 0.999

#: Units of :meth:`LoopAnalysis.to_dict`'s numbers.
UNITS = {"gain_margin": "1", "gain_margin_db": "dB", "phase_margin": "deg",
         "gain_crossover": "rad/s", "phase_crossover": "rad/s", "delay_margin": "s",
         "disk_margin": "1", "disk_gain_margin_db": "dB", "disk_phase_margin": "deg",
         "disk_frequency": "rad/s", "ms": "1", "ms_db": "dB", "ms_frequency": "rad/s",
         "mt": "1", "mt_db": "dB", "mt_frequency": "rad/s", "closed_loop_poles": "1/s",
         "loop_poles": "1/s (plane s) or 1 (plane z)", "loop_zeros": "1/s (plane s) or 1 (plane z)",
         "locus_poles": "1/s (plane s) or 1 (plane z)", "unreached_poles": "1/s",
         "locus_crossings": "1", "omega": "rad/s", "sample_period": "s",
         "encirclements": "", "open_loop_unstable": "", "closed_loop_unstable": ""}


def _images(poles, dt) -> np.ndarray:
    """Poles as s-plane poles (a discrete loop's ``ln z / Ts``, z = 0 left out)."""
    p = np.asarray(poles, dtype=complex).reshape(-1)
    if not dt:
        return p
    p = p[np.abs(p) > 0.0]
    return np.log(p) / dt


def loop_grid(loop) -> np.ndarray:
    """Log-spaced frequencies (rad/s) for `loop` (module docstring; zeros beyond
    :data:`slingctl.frequency.FAR` times the fastest pole, round-off images of infinite
    zeros, left out)."""
    dt = _dt(loop)
    poles = _images(control.poles(loop), dt)
    zeros = _images(control.zeros(loop), dt)
    fastest = float(np.abs(poles).max()) if poles.size else 1.0
    marks = np.concatenate([poles, zeros[np.abs(zeros) <= FAR * fastest]])
    marks = marks[np.isfinite(marks)]
    marks = np.abs(marks[~at_origin(marks, axis_tolerance(marks))]) if marks.size else marks
    low, high = (0.1 * marks.min(), 10.0 * marks.max()) if marks.size else (1.0, 1e4)
    if dt:
        high = min(high, NYQUIST_FRACTION * math.pi / dt)
        low = min(low, 1e-3 * high)
    n = max(2, int(round(math.log10(high / low) * POINTS_PER_DECADE)) + 1)
    return np.logspace(math.log10(low), math.log10(high), n)


def _dt(loop) -> float:
    return float(loop.dt) if control.isdtime(loop, strict=True) else 0.0


def response(system, omega) -> np.ndarray:
    """Complex frequency response of a SISO system at `omega` (rad/s; a discrete one at
    ``z = exp(j omega Ts)``), python-control's ``frequency_response``."""
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    return np.asarray(control.frequency_response(system, omega).complex,
                      dtype=complex).reshape(-1)


@dataclass(frozen=True)
class LoopAnalysis:
    """The loop at one operating point (module docstring for each number).

    Attributes
    ----------
    point : str
    margins : LoopMargins
        Gain and phase margins, crossovers and the whole closed loop's poles and verdict.
    sample_period : float
        Ts of a sampled controller, s (0 for a continuous one).
    open : bool
        The line does not act here: no loop, every loop number below NaN.
    delay_margin : float
        s (inf without a gain crossover, NaN when the loop is unstable).
    disk_margin, disk_gain_margin_db, disk_phase_margin, disk_frequency : float
        alpha, dB, deg and the frequency of the worst disk (rad/s).
    ms, ms_frequency, mt, mt_frequency : float
        Peaks of ``|S|`` and ``|T|`` and their frequencies (rad/s).
    encirclements, open_loop_unstable, closed_loop_unstable : int
        N (clockwise, of -1), P and Z = N + P.
    locus_crossings : tuple of float
        Gain multiples of the controller where the root locus crosses the stability boundary.
    omega : numpy.ndarray
        The frequency grid, rad/s.
    loop, sensitivity, complementary : numpy.ndarray
        L, S and T on it (complex).
    locus_gains : numpy.ndarray
        Gain multiples of the root locus (1 among them).
    locus_poles : numpy.ndarray
        The closed-loop poles of ``k L`` per gain (rows): s (1/s) for a continuous loop, z
        for a sampled one (see ``plane``).
    loop_poles, loop_zeros : numpy.ndarray
        Poles and zeros of L, in the same plane.
    unreached : numpy.ndarray
        Poles of the whole model the loop cannot move (the x-mode on the launch axis).
    crossing_poles : numpy.ndarray
        The closed-loop poles at the gain multiples of ``locus_crossings``.
    """

    point: str
    margins: LoopMargins
    sample_period: float
    open: bool
    delay_margin: float = math.nan
    disk_margin: float = math.nan
    disk_gain_margin_db: float = math.nan
    disk_phase_margin: float = math.nan
    disk_frequency: float = math.nan
    ms: float = math.nan
    ms_frequency: float = math.nan
    mt: float = math.nan
    mt_frequency: float = math.nan
    encirclements: int = 0
    open_loop_unstable: int = 0
    closed_loop_unstable: int = 0
    locus_crossings: tuple = ()
    omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    loop: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    sensitivity: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    complementary: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    locus_gains: np.ndarray = field(default_factory=lambda: np.zeros(0))
    locus_poles: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), complex))
    loop_poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    loop_zeros: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    unreached: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    crossing_poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))

    @property
    def plane(self) -> str:
        """``"s"`` (continuous loop) or ``"z"`` (sampled) for the locus, L's poles and zeros."""
        return "z" if self.sample_period else "s"

    def to_dict(self, curves: bool = False) -> dict:
        """Plain data (units in :data:`UNITS`); with `curves` the grid, L, S, T and the locus."""
        def db(v):
            return 20.0 * math.log10(v) if v > 0 and math.isfinite(v) else math.nan

        out = {"point": self.point, **self.margins.to_dict(), "open": self.open,
               "sample_period": self.sample_period, "delay_margin": self.delay_margin,
               "disk_margin": self.disk_margin, "disk_gain_margin_db": self.disk_gain_margin_db,
               "disk_phase_margin": self.disk_phase_margin,
               "disk_frequency": self.disk_frequency, "ms": self.ms, "ms_db": db(self.ms),
               "ms_frequency": self.ms_frequency, "mt": self.mt, "mt_db": db(self.mt),
               "mt_frequency": self.mt_frequency, "encirclements": self.encirclements,
               "open_loop_unstable": self.open_loop_unstable,
               "closed_loop_unstable": self.closed_loop_unstable,
               "locus_crossings": list(self.locus_crossings), "plane": self.plane,
               "loop_poles": _complex_list(self.loop_poles),
               "loop_zeros": _complex_list(self.loop_zeros),
               "unreached_poles": _complex_list(self.unreached)}
        if curves:
            out.update(omega=self.omega.tolist(), loop=_complex_list(self.loop),
                       sensitivity=_complex_list(self.sensitivity),
                       complementary=_complex_list(self.complementary),
                       locus_gains=self.locus_gains.tolist(),
                       locus_poles=[_complex_list(row) for row in self.locus_poles])
        return out


def _complex_list(values) -> list:
    return [{"re": float(v.real), "im": float(v.imag)} for v in np.asarray(values, complex)]


def delay_margin(loop) -> float:
    """The smallest ``PM_i (rad) / wc_i`` over the gain crossovers of `loop`, s (inf without a
    crossover). Valid for a stable closed loop (the caller's to check)."""
    _, pm, _, _, wgc, _ = stability_margins(loop, returnall=True)
    pairs = [(p, w) for p, w in zip(np.atleast_1d(pm), np.atleast_1d(wgc))
             if np.isfinite(p) and np.isfinite(w) and w > 0.0]
    if not pairs:
        return math.inf
    return min(math.radians(p % 360.0) / w for p, w in pairs)


def _unstable_count(poles, dt: float) -> int:
    p = np.asarray(poles, dtype=complex)
    if dt:
        return int(np.sum(np.abs(p) > 1.0 + 1e-12))
    return int(np.sum(p.real > axis_tolerance(p)))


def analyse_loop(model: IOModel, controller, gains=None) -> LoopAnalysis:
    """Every number of the module docstring for the loop at `model` with `controller`.

    Parameters
    ----------
    model : IOModel
        With the line among its inputs, ``position.y`` (and ``velocity.y`` for a sampled
        controller) among its outputs.
    controller : control.TransferFunction or SampledPID
        ``K``, as :func:`slingctl.frequency.parse_controller` makes it.
    gains : array_like, optional
        Gain multiples of the root locus (default :data:`LOCUS_GAINS`; 1 is always added).

    Returns
    -------
    LoopAnalysis
    """
    from .structure import minimal_realisation
    from .frequency import LOOP_INPUT, LOOP_OUTPUT
    margins = loop_margins(model, controller)
    sample_period = controller.sample_period if isinstance(controller, SampledPID) else 0.0
    loop = loop_transfer(model, controller)
    if loop is None:
        return LoopAnalysis(model.name, margins, sample_period, True)
    dt = _dt(loop)
    unreached = np.asarray(minimal_realisation(model, [LOOP_INPUT], [LOOP_OUTPUT]).removed,
                           dtype=complex)
    omega = loop_grid(loop)
    values = response(loop, omega)
    S, T = 1.0 / (1.0 + values), values / (1.0 + values)
    static = response(loop, 1e-6 * omega[0])[0]     # L towards omega = 0 (inf: an integrator)
    ms, ms_w = _supremum(lambda w: abs(1.0 / (1.0 + response(loop, w)[0])), omega, np.abs(S),
                         float(abs(1.0 / (1.0 + static))))
    mt, mt_w = _supremum(lambda w: abs(_t(response(loop, w)[0])), omega, np.abs(T),
                         float(abs(_t(static))))
    alpha, dgm, dpm, disk_w = _disk_margins(loop, omega)
    reachable = np.asarray(control.poles(control.feedback(loop, 1, sign=-1)), dtype=complex)
    reachable_stable = _unstable_count(reachable, dt) == 0 and (
        bool(dt) or stability(reachable).stable)
    count = control.nyquist_response(loop, omega, warn_encirclements=False,
                                     warn_nyquist=False).count
    P = _unstable_count(control.poles(loop), dt)
    k = np.unique(np.concatenate([np.asarray(LOCUS_GAINS if gains is None else gains,
                                             dtype=float), [1.0]]))
    locus = np.asarray(control.root_locus_map(loop, k).loci, dtype=complex)
    gm_all = np.atleast_1d(stability_margins(loop, returnall=True)[0])
    crossings = tuple(sorted(float(g) for g in gm_all if np.isfinite(g) and g > 0.0))
    at_crossings = (np.asarray(control.root_locus_map(loop, list(crossings)).loci,
                               dtype=complex).ravel() if crossings else np.zeros(0, complex))
    return LoopAnalysis(
        model.name, margins, sample_period, False,
        delay_margin=float(delay_margin(loop)) if reachable_stable else math.nan,
        disk_margin=float(alpha), disk_gain_margin_db=float(dgm), disk_phase_margin=float(dpm),
        disk_frequency=disk_w,
        ms=ms, ms_frequency=ms_w, mt=mt, mt_frequency=mt_w,
        encirclements=int(count), open_loop_unstable=P, closed_loop_unstable=int(count) + P,
        locus_crossings=crossings, omega=omega, loop=values, sensitivity=S, complementary=T,
        locus_gains=k, locus_poles=locus, loop_poles=np.asarray(control.poles(loop), complex),
        loop_zeros=np.asarray(control.zeros(loop), complex), unreached=unreached,
        crossing_poles=at_crossings)


def _disk_margins(loop, omega) -> tuple[float, float, float, float]:
    """python-control's ``disk_margins`` (alpha, dB, deg) on the grid, then again on
    :data:`DISK_REFINE` points between the grid neighbours of the worst frequency; and that
    frequency (rad/s)."""
    every = control.disk_margins(loop, omega, returnall=True)[0]
    k = int(np.argmin(every))
    fine = np.logspace(math.log10(omega[max(k - 1, 0)]),
                       math.log10(omega[min(k + 1, len(omega) - 1)]), DISK_REFINE)
    alpha, dgm, dpm = control.disk_margins(loop, fine)
    worst = control.disk_margins(loop, fine, returnall=True)[0]
    return float(alpha), float(dgm), float(dpm), float(fine[int(np.argmin(worst))])


def _supremum(magnitude_at, omega, magnitude, at_zero: float) -> tuple[float, float]:
    """The largest of a magnitude over omega >= 0 and its frequency: the refined peak on the
    grid, or the value towards omega = 0 (frequency 0) when that is larger."""
    peak, frequency = refined_peak(magnitude_at, omega, magnitude, at_zero)
    return (at_zero, 0.0) if at_zero > peak else (peak, frequency)


def _t(value: complex) -> complex:
    """T from L at one frequency (1 where L is infinite)."""
    return 1.0 + 0j if np.isinf(value) else value / (1.0 + value)
