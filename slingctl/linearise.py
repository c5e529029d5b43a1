"""Piecewise linearisation of the web at operating points of a launch (MODEL.md section 7).

The dynamics switch with the lines' Heaviside terms, so the launch is a sequence of regimes, each
with its own linear dynamics. This module asks the FMU (Model Exchange, one instance reused) for
its analytic Jacobian at chosen states, checks it against central differences of the FMU's own
derivatives, and reads the poles as an x-like and a y-like mode.

Operating points, as :func:`linearise` chooses them from a launch:

``release``
    The first sample: the spider at (x0, y0), at rest.
``mid-launch``
    The first sample at or above half the release height, y >= y0 / 2.
``above rest``, ``below rest``
    The rest point (the origin) approached along the launch axis from above and from below:
    the state (0, 0, +-d, vy_c) with d = ``REST_OFFSET * |y0|`` and vy_c the launch's speed where
    it first crosses y = 0 upwards. These reproduce MODEL.md section 7: above, the tension line
    alone gives the y-stiffness (wn = sqrt(Kt/m), about 169 rad/s for Sim 1); below, the radial
    lines' y-stiffness vanishes (their force is cubic in y) and the y-poles are about -Cw/(2m)
    (the drag) and 0.
    The launch itself does not pass through the rest point: with x0 != 0 it crosses y = 0 with
    x of a few tenths of a millimetre, one radial slack and the other pre-stretched by about ``|x|``,
    which adds y-stiffness (180 rad/s above, 60 rad/s below for Sim 1). Those crossing states
    are regime points of their own (see below).
``equilibrium``
    The origin at rest. Every line is exactly at its rest length, so every Heaviside term sits on
    its switch and the FMU (as the reference) uses the value 1/2: the Jacobian there is the mean
    of the one-sided ones and describes neither side (a switching point, see below).
regime points
    One per further regime (set of taut lines, from the trajectory's ``taut.*`` outputs) the
    launch visits, not already that of the release or mid-launch points: the middle sample of its
    first visit, named after the regime (e.g. ``"launch, radial 2 slack"``).

Only the equilibrium is a state the web can rest in; the others are snapshots of a moving web
(frozen-time Jacobians). :attr:`OperatingPoint.kind` says which, and each point's notes say what
that means for the numbers read from it; :mod:`slingctl.trim` finds the equilibria under
constant inputs.
"""

from __future__ import annotations

import ctypes
import math
import threading
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from . import parameters as params
from .errors import SlingctlError
from .locate import fmu_path
from .modeldesc import fmu_mtime
from .simulator import Simulator
from .stability import AXIS_TOLERANCE, Stability, axis_tolerance, stability
from .trajectory import Trajectory

#: The mechanical states, in the order of the Jacobian's rows and columns.
STATES = ("position.x", "velocity.x", "position.y", "velocity.y")
#: Typical magnitudes of x, vx, y, vy in a launch (1 mm, 1 m/s): column weights of
#: :func:`relative_difference`.
STATE_SCALES = np.array([1e-3, 1.0, 1e-3, 1.0])
#: Largest central-difference steps: positions in m, velocities in m/s.
FD_POSITION_STEP = 1e-8
FD_VELOCITY_STEP = 1e-6
#: The rest-point states lie this fraction of the release distance ``|y0|`` above and below it.
REST_OFFSET = 1e-3

_LINES = ("radial1", "radial2", "tension")
_N_FMU_STATES = 5  # the four mechanical states and energy.dissipated


# ---- modes -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Mode:
    """One pole pair of a linearisation.

    Natural frequency and damping ratio are those of each pole, as python-control's and
    MATLAB's ``damp`` give them: ``wn = |p|`` and ``zeta = -Re p / |p|`` (so a real pole has
    ``zeta = 1`` when it decays, -1 when it grows, none at the origin). A complex pair's two
    poles share them; a real pair's differ, and the mode's ``wn`` and ``zeta`` are its slower
    pole's (the one that dominates the response).

    Attributes
    ----------
    label : str
        ``"x-like"`` or ``"y-like"`` for a complex pair, ``"real"`` for a pair of real poles
        (overdamped, or no restoring stiffness).
    poles : tuple of complex
        The two poles, in s^-1.
    damp : tuple of (float, float)
        ``(wn, zeta)`` of each pole, in the order of `poles` (rad/s, dimensionless; zeta NaN
        for a pole at 0).
    wn, zeta : float
        The dominant pole's (the larger real part): for a complex pair the pair's.
    time_constant : float
        ``1 / |Re p|`` of the slower pole in s; ``inf`` for a pole at 0.
    stability : str
        ``"damped"``, ``"marginal"`` (a pole on the imaginary axis within
        :func:`slingctl.stability.axis_tolerance` of the point's poles) or ``"anti-damped"``
        (a pole right of it: the motion grows locally).
    axis : str
        ``"x"`` or ``"y"``: the axis the mode's eigenvectors move along most (the label of a
        real pair does not say it).
    """

    label: str
    poles: tuple
    damp: tuple
    wn: float
    zeta: float
    time_constant: float
    stability: str
    axis: str

    @property
    def anti_damped(self) -> bool:
        """Whether a pole lies right of the imaginary axis (beyond the tolerance)."""
        return self.stability == "anti-damped"

    def to_dict(self) -> dict:
        """The mode as plain JSON-able data (poles as ``{"re", "im", "wn", "zeta"}``)."""
        return {"label": self.label, "axis": self.axis,
                "poles": [{"re": p.real, "im": p.imag, "wn": wn, "zeta": zeta}
                          for p, (wn, zeta) in zip(self.poles, self.damp)],
                "wn": self.wn, "zeta": self.zeta, "time_constant": self.time_constant,
                "stability": self.stability, "anti_damped": self.anti_damped}


def _x_share(vector: np.ndarray) -> float:
    """Fraction of an eigenvector's displacement along x.

    The first and third rows of A are the kinematic identities (d/dt x = vx, d/dt y = vy), so an
    eigenvector's velocity components are the eigenvalue times its position components: the
    position components alone, both in metres, say which way the mode moves.
    """
    x, y = abs(vector[0]) ** 2, abs(vector[2]) ** 2
    return x / (x + y)


def pole_damping(pole: complex) -> tuple[float, float]:
    """``(wn, zeta)`` of one pole as ``control.damp`` gives them: ``|p|`` and ``-Re p/|p|``.

    Parameters
    ----------
    pole : complex
        s^-1.

    Returns
    -------
    tuple of float
        rad/s and the damping ratio (NaN for a pole at 0).

    Examples
    --------
    >>> pole_damping(-3.0 + 4.0j)
    (5.0, 0.6)
    >>> pole_damping(-75.6)
    (75.6, 1.0)
    """
    wn = abs(complex(pole))
    return wn, (-complex(pole).real / wn + 0.0 if wn > 0.0 else math.nan)  # + 0.0: no -0


def _mode(pair: Sequence[complex], axis: str, tolerance: float) -> Mode:
    p1, p2 = sorted((complex(pair[0]), complex(pair[1])), key=lambda p: -p.real)
    damp = (pole_damping(p1), pole_damping(p2))
    slowest = min(abs(p1.real), abs(p2.real))
    stability = ("anti-damped" if p1.real > tolerance else
                 "marginal" if p1.real >= -tolerance else "damped")
    return Mode(label=f"{axis}-like" if p1.imag != 0.0 else "real", poles=(p1, p2), damp=damp,
                wn=damp[0][0], zeta=damp[0][1],
                time_constant=1.0 / slowest if slowest > 0.0 else math.inf,
                stability=stability, axis=axis)


def classify_modes(A) -> list[Mode]:
    """Split the poles of a 4x4 state matrix over (x, vx, y, vy) into an x- and a y-mode.

    Parameters
    ----------
    A : array_like
        State matrix whose first and third rows are the kinematic identities.

    Returns
    -------
    list of Mode
        Two modes: the x-mode, whose eigenvectors move more along x than the other's, then the
        y-mode. A complex pair is one mode; real poles are paired by how much their eigenvectors
        move along x.
    """
    A = np.asarray(A, dtype=float)
    if A.shape != (len(STATES), len(STATES)):
        raise SlingctlError(f"a state matrix over (x, vx, y, vy) is 4x4, not {A.shape}")
    eigenvalues, vectors = np.linalg.eig(A)
    shares = [_x_share(vectors[:, i]) for i in range(len(eigenvalues))]
    # LAPACK returns a real matrix's complex poles as exact conjugates
    pairs = [((eigenvalues[i], np.conj(eigenvalues[i])), shares[i])
             for i in range(len(eigenvalues)) if eigenvalues[i].imag > 0.0]
    real = sorted((i for i in range(len(eigenvalues)) if eigenvalues[i].imag == 0.0),
                  key=lambda i: -shares[i])
    pairs += [((eigenvalues[i], eigenvalues[j]), 0.5 * (shares[i] + shares[j]))
              for i, j in zip(real[::2], real[1::2])]
    pairs.sort(key=lambda pair: -pair[1])
    tolerance = axis_tolerance(eigenvalues)
    return [_mode(pair, axis, tolerance) for (pair, _), axis in zip(pairs, ("x", "y"))]


# ---- the FMU -----------------------------------------------------------------------------------


class _ModelExchange:
    """One Model Exchange instance of an FMU, in continuous-time mode for Jacobian queries."""

    def __init__(self, fmu: Path) -> None:
        self.sim = Simulator(fmu, interface="me")
        known = self.sim.variables
        self.fmi3 = self.sim.fmi_version == "3"
        self.state_vrs = [known[n].vr for n in STATES]
        self.derivative_vrs = [known[f"der({n})"].vr for n in STATES]
        self.stretch_vrs = [known[f"stretch.{n}"].vr for n in _LINES]
        self.values: dict | None = None
        self.lock = threading.Lock()

    def call(self, action, what: str):
        """`Simulator.call`; a refusal also leaves the instance in the FMI error state (FMI 2
        Error, FMI 3 Terminated), so the next `prepare` initialises it again."""
        try:
            return self.sim.call(action, what)
        except SlingctlError:
            self.values = None
            raise

    def prepare(self, values: Mapping) -> None:
        """Initialise with `values` (reset first) unless the instance already runs with them."""
        values = dict(values)
        if values == self.values:
            return
        values = self.sim.checked(values)
        self.values = None
        sim, inst = self.sim, self.sim.instance
        sim.initialize(values)
        update = inst.updateDiscreteStates if self.fmi3 else inst.newDiscreteStates
        while sim.call(update, "the event iteration after initialisation")[0]:
            pass
        sim.call(inst.enterContinuousTimeMode, "enterContinuousTimeMode")
        # the spider is free from the release time on
        release = params.release_time(values, self.sim.variables)
        sim.call(lambda: inst.setTime(release), "setTime")
        self.values = values

    def set_state(self, state: np.ndarray) -> None:
        full = (ctypes.c_double * _N_FMU_STATES)(*state, 0.0)
        self.call(lambda: self.sim.instance.setContinuousStates(full, _N_FMU_STATES),
                  "setContinuousStates")

    def derivatives(self) -> np.ndarray:
        inst = self.sim.instance
        get = inst.getContinuousStateDerivatives if self.fmi3 else inst.getDerivatives
        out = (ctypes.c_double * _N_FMU_STATES)()
        self.call(lambda: get(out, _N_FMU_STATES), "getDerivatives")
        return np.array(out[:len(STATES)])

    def stretches(self) -> np.ndarray:
        inst = self.sim.instance
        get = inst.getFloat64 if self.fmi3 else inst.getReal
        return np.array(self.call(lambda: get(self.stretch_vrs), "reading the stretches"))

    def directional(self, known_vrs: list[int]) -> np.ndarray:
        """d(derivatives)/d(knowns), one column per known."""
        inst = self.sim.instance
        columns = [self.call(
            lambda seed=seed: inst.getDirectionalDerivative(self.derivative_vrs, known_vrs,
                                                            list(seed)),
            "getDirectionalDerivative") for seed in np.eye(len(known_vrs))]
        return np.array(columns, dtype=float).T


def _fmu_path(fmu) -> Path:
    return (Path(fmu) if fmu is not None else fmu_path("2")).resolve()


@lru_cache(maxsize=4)
def _cached_instance(path: str, mtime: float) -> _ModelExchange:
    return _ModelExchange(Path(path))


@lru_cache(maxsize=4)
def _cached_simulator(path: str, mtime: float) -> Simulator:
    return Simulator(Path(path))


def _instance(fmu) -> _ModelExchange:
    path = _fmu_path(fmu)
    return _cached_instance(str(path), fmu_mtime(path))


def _checked_state(state) -> np.ndarray:
    s = np.asarray(state, dtype=float)
    if s.shape != (len(STATES),) or not np.all(np.isfinite(s)):
        raise SlingctlError(f"a state is four finite numbers (x, vx, y, vy in m and m/s), "
                            f"not {state!r}")
    return s


def analytic_jacobian(fmu, values: Mapping, state) -> np.ndarray:
    """The FMU's analytic Jacobian d(x, vx, y, vy)'/d(x, vx, y, vy) at a state.

    Parameters
    ----------
    fmu : path or None
        The FMU (FMI 2 or 3); default ``build/SlingshotWeb.fmu``.
    values : mapping
        Parameter values (as ``Simulator.resolve`` returns them; ``{}`` for the defaults).
    state : array_like
        ``(x, vx, y, vy)`` in m and m/s.

    Returns
    -------
    numpy.ndarray
        4x4 state matrix, from ``getDirectionalDerivative``.
    """
    me, s = _instance(fmu), _checked_state(state)
    with me.lock:
        me.prepare(values)
        me.set_state(s)
        return me.directional(me.state_vrs)


def _fd_steps(stretches: np.ndarray, step) -> np.ndarray:
    """Central-difference steps for (x, vx, y, vy).

    Automatic (``step=None``): a position step moves each stretch by at most its own size, so it
    is kept to a tenth of the smallest nonzero |stretch| (and at most FD_POSITION_STEP); the
    differences then stay in the state's regime. A line exactly at its rest length is straddled
    symmetrically, which averages the two sides as the FMU's Heaviside value 1/2 does.
    """
    if step is not None:
        steps = np.broadcast_to(np.asarray(step, dtype=float), (len(STATES),)).copy()
        if not np.all(np.isfinite(steps) & (steps > 0)):
            raise SlingctlError(f"finite-difference steps must be positive numbers, not {step!r}")
        return steps
    nonzero = np.abs(stretches[stretches != 0.0])
    h_pos = min(FD_POSITION_STEP, 0.1 * nonzero.min()) if nonzero.size else FD_POSITION_STEP
    return np.array([h_pos, FD_VELOCITY_STEP, h_pos, FD_VELOCITY_STEP])


def _finite_difference(me: _ModelExchange, s: np.ndarray, step) -> np.ndarray:
    me.set_state(s)
    steps = _fd_steps(me.stretches(), step)
    jac = np.empty((len(STATES), len(STATES)))
    for j, h in enumerate(steps):
        offset = np.zeros(len(STATES))
        offset[j] = h
        me.set_state(s + offset)
        plus = me.derivatives()
        me.set_state(s - offset)
        jac[:, j] = (plus - me.derivatives()) / (2.0 * h)
    me.set_state(s)
    return jac


def finite_difference_jacobian(fmu, values: Mapping, state, *, step=None) -> np.ndarray:
    """Central differences of the FMU's own derivatives at a state.

    Parameters
    ----------
    fmu, values, state
        As for :func:`analytic_jacobian`.
    step : float or sequence of 4 floats, optional
        Steps for x, vx, y, vy (m, m/s). Default: automatic, 1e-6 m/s for the velocities and for
        the positions 1e-8 m or a tenth of the smallest line stretch, whichever is smaller, so
        that no difference crosses a line's switch.

    Returns
    -------
    numpy.ndarray
        4x4 state matrix.
    """
    me, s = _instance(fmu), _checked_state(state)
    with me.lock:
        me.prepare(values)
        return _finite_difference(me, s, step)


def relative_difference(analytic, numeric, scales=STATE_SCALES) -> float:
    """Largest row-wise relative difference of two state matrices.

    ``max_ij |a_ij - n_ij| s_j / max_k |a_ik| s_k`` with column weights ``s = scales``
    (default STATE_SCALES, 1 mm, 1 m/s): each entry's error measured against the largest term of
    its row, so entries that vanish analytically (coupling terms at symmetric states) do not
    divide by zero.

    Parameters
    ----------
    analytic, numeric : array_like
        Two matrices of the same shape (rows: equations, columns: states in SI units).
    scales : array_like
        Typical size of each column's state (m for positions, m/s for velocities).

    Returns
    -------
    float
        The largest relative difference (dimensionless).

    Examples
    --------
    >>> relative_difference([[1.0, 0.0], [0.0, 2.0]], [[1.0, 1e-9], [0.0, 2.0]], scales=[1.0, 1.0])
    1e-09
    """
    a, n = np.asarray(analytic, dtype=float), np.asarray(numeric, dtype=float)
    error = np.abs(a - n) * scales
    scale = np.abs(a * scales).max(axis=1, keepdims=True)
    scale[scale == 0.0] = 1.0
    return float((error / scale).max())


# ---- operating points --------------------------------------------------------------------------


#: The kinds of operating point (:attr:`OperatingPoint.kind`).
SNAPSHOT, EQUILIBRIUM, SWITCHING = "snapshot", "equilibrium", "switching point"
#: The kind of :func:`slingctl.iomodel.one_sided_models`: one side of a switching point.
ONE_SIDED = "one-sided"
#: A state is an equilibrium when its velocities are zero and each acceleration is below this
#: fraction of its row's typical term ``max_j |A_ij| STATE_SCALES_j``.
EQUILIBRIUM_TOLERANCE = 1e-8


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """The linearised dynamics at one state of a launch.

    Attributes
    ----------
    name : str
        ``"release"``, ``"mid-launch"``, ``"above rest"``, ``"below rest"``, ``"equilibrium"``,
        or a regime point's name such as ``"launch, radial 2 slack"``.
    regime : str
        Which lines are taut, e.g. ``"launch: radials taut, tension slack"``.
    taut : tuple of bool
        Radial 1, radial 2 and the tension line taut (stretch > 0, as the FMU's ``taut.*``).
    kind : str
        ``"snapshot"``: the web moves through this state (a frozen-time Jacobian: the poles say
        how nearby motions diverge or converge while the regime lasts; a DC gain, bandwidth or
        loop margin, which assume a steady state, describes no steady state of the web here);
        ``"equilibrium"``: the web can rest here (velocities zero, accelerations below
        :data:`EQUILIBRIUM_TOLERANCE`); ``"switching point"``: an equilibrium with a line exactly
        at its rest length, where the Jacobian is the mean of the one-sided ones and describes
        neither side.
    state : numpy.ndarray
        ``(x, vx, y, vy)`` in m and m/s.
    derivatives : numpy.ndarray
        The FMU's ``d(x, vx, y, vy)/dt`` at the state (m/s, m/s^2).
    time : float
        Time from the release at which the launch was at (or, for the rest points, crossed)
        this point, s; NaN for the equilibrium.
    A : numpy.ndarray
        4x4 state matrix over (x, vx, y, vy), the FMU's analytic Jacobian (the input and
        output matrices are in :mod:`slingctl.iomodel`).
    poles : numpy.ndarray
        Eigenvalues of A, s^-1, in the order of ``modes``.
    modes : list of Mode
        The x-like (or real x) mode, then the y-like one.
    fd_max_rel_error : float
        :func:`relative_difference` between A and central differences of the FMU's derivatives.
    notes : list of str
        What a reader must know about this point (its kind, anti-damped modes and why,
        degeneracy).
    """

    name: str
    regime: str
    taut: tuple
    kind: str
    state: np.ndarray
    derivatives: np.ndarray
    time: float
    A: np.ndarray
    poles: np.ndarray
    modes: list
    fd_max_rel_error: float
    notes: list

    @property
    def stability(self) -> Stability:
        """The verdict on the point's poles (:func:`slingctl.stability.stability`)."""
        return stability(self.poles)

    def mode(self, axis: str) -> Mode:
        """The mode moving along ``"x"`` or ``"y"``."""
        for m in self.modes:
            if m.axis == axis:
                return m
        raise SlingctlError(f"{self.name} has no {axis}-mode (its modes move along "
                            f"{', '.join(m.axis for m in self.modes)})")

    def to_dict(self) -> dict:
        """The point as plain JSON-able data."""
        return {"name": self.name, "regime": self.regime, "taut": list(self.taut),
                "kind": self.kind, "state": self.state.tolist(),
                "derivatives": self.derivatives.tolist(), "time": self.time,
                "A": self.A.tolist(), "stability": self.stability.describe(),
                "poles": [{"re": p.real, "im": p.imag} for p in self.poles],
                "modes": [m.to_dict() for m in self.modes],
                "fd_max_rel_error": self.fd_max_rel_error, "notes": list(self.notes)}


def _line_word(stretch: float) -> str:
    return "taut" if stretch > 0.0 else ("slack" if stretch < 0.0 else "at rest length")


def regime_label(stretches: Sequence[float]) -> str:
    """Human label of a regime from the stretches of radial 1, radial 2 and the tension line.

    The phase word follows the tension line: ``launch`` while it is slack, ``arrest`` once it is
    taut (for small x that is below and above the rest point), ``rest`` at its rest length.

    Parameters
    ----------
    stretches : sequence of float
        Length minus rest length of radial 1, radial 2 and the tension line, m.

    Returns
    -------
    str
        E.g. ``"launch: radials taut, tension slack"``.

    Examples
    --------
    >>> regime_label([1e-3, 2e-3, -5e-3])
    'launch: radials taut, tension slack'
    >>> regime_label([-1e-4, 2e-3, 1e-3])
    'arrest: radial 1 slack, radial 2 taut, tension taut'
    """
    r1, r2, t = (_line_word(d) for d in stretches)
    if r1 == r2 == t == "at rest length":
        return "rest point: every line at its rest length"
    phase = {"taut": "arrest", "slack": "launch", "at rest length": "rest"}[t]
    radials = f"radials {r1}" if r1 == r2 else f"radial 1 {r1}, radial 2 {r2}"
    return f"{phase}: {radials}, tension {t}"


def _regime_point_name(taut: tuple) -> str:
    r1, r2, t = taut
    radials = {(True, True): "radials taut", (False, True): "radial 1 slack",
               (True, False): "radial 2 slack", (False, False): "radials slack"}[(r1, r2)]
    return f"{'arrest' if t else 'launch'}, {radials}"


def _trajectory_state(trajectory: Trajectory, k: int) -> np.ndarray:
    return np.array([trajectory[n][k] for n in STATES], dtype=float)


def _rest_crossing(trajectory: Trajectory) -> tuple[float, float]:
    """Time from release and speed vy of the first upward crossing of y = 0 (NaN, 0 if none)."""
    y, vy, t = trajectory.y, trajectory["velocity.y"], trajectory.time
    above = np.flatnonzero((y[1:] >= 0.0) & (y[:-1] < 0.0))
    if above.size == 0:
        return math.nan, 0.0
    k = int(above[0])
    frac = -y[k] / (y[k + 1] - y[k])
    return (float(t[k] + frac * (t[k + 1] - t[k]) - trajectory.release_time),
            float(vy[k] + frac * (vy[k + 1] - vy[k])))


def _chosen_states(trajectory: Trajectory) -> list[tuple[str, np.ndarray, float, list[str]]]:
    """(name, state, time from release, notes) of every operating point of a launch."""
    t = trajectory.time - trajectory.release_time
    y = trajectory.y
    free = np.flatnonzero(t >= 0.0)
    if free.size < 2:
        raise SlingctlError("the trajectory ends before the release: run it past release.time")
    k0 = int(free[0])
    y0 = float(y[k0])
    if not y0 < 0.0:
        raise SlingctlError(f"the release height is y0 = {y0:g} m: the launch points need a "
                            "release below the rest point (release.y0 < 0)")
    halfway = np.flatnonzero(y[k0:] >= 0.5 * y0)
    if halfway.size == 0:
        raise SlingctlError("the launch never rises halfway to the rest point: run it longer "
                            "(a larger stop time) or check the drag parameters")
    k_mid = k0 + int(halfway[0])
    chosen = [("release", _trajectory_state(trajectory, k0), float(t[k0]), []),
              ("mid-launch", _trajectory_state(trajectory, k_mid), float(t[k_mid]), [])]

    crossing_time, crossing_speed = _rest_crossing(trajectory)
    offset = REST_OFFSET * abs(y0)
    how = (f"the rest point approached along the launch axis: x = 0, y = {{sign}}{offset:.3g} m "
           f"({REST_OFFSET:g} |y0|), vy = {crossing_speed:.4g} m/s")
    how += (f", the launch's speed where it first crosses y = 0 (t = {crossing_time * 1e3:.2f} "
            "ms); the launch itself crosses off-axis (see the regime points)"
            if math.isfinite(crossing_time) else
            ", at rest: the launch never crosses the rest point")
    chosen += [("above rest", np.array([0.0, 0.0, offset, crossing_speed]), crossing_time,
                [how.format(sign="+")]),
               ("below rest", np.array([0.0, 0.0, -offset, crossing_speed]), crossing_time,
                [how.format(sign="-")]),
               ("equilibrium", np.zeros(len(STATES)), math.nan,
                ["every line is exactly at its rest length: the sides are 'above rest' and "
                 "'below rest' along y, one radial slack along x; the radial lines add no "
                 "y-stiffness here (their force is cubic in y)"])]

    taut = np.column_stack([np.asarray(trajectory[f"taut.{n}"], bool) for n in _LINES])[k0:]
    seen = {tuple(taut[0].tolist()), tuple(taut[k_mid - k0].tolist())}
    starts = np.flatnonzero(np.r_[True, np.any(taut[1:] != taut[:-1], axis=1), True])
    for begin, end in zip(starts[:-1], starts[1:]):
        regime = tuple(taut[begin].tolist())
        if regime in seen:
            continue
        seen.add(regime)
        k = k0 + int((begin + end - 1) // 2)
        chosen.append((_regime_point_name(regime), _trajectory_state(trajectory, k),
                       float(t[k]), [f"middle of the launch's first visit of this regime "
                                     f"({t[k0 + begin] * 1e3:.2f} to {t[k0 + end - 1] * 1e3:.2f} "
                                     "ms)"]))
    return chosen


def format_poles(mode: Mode) -> str:
    """A mode's poles as text: ``-35.5 +- 288.1j`` or ``-75.64, -0.01`` (s^-1).

    Parameters
    ----------
    mode : Mode
        A pole pair of :func:`linearise`.

    Returns
    -------
    str
        The pair with 4 significant digits, in s^-1.
    """
    p1, p2 = mode.poles
    if p1.imag:
        return _pole_text(p1)
    return f"{p1.real:.4g}, {p2.real:.4g}"


def _pole_text(pole: complex) -> str:
    return f"{pole.real:.4g} +- {abs(pole.imag):.4g}j" if pole.imag else f"{pole.real:.4g}"


def _mode_notes(modes: list[Mode], A: np.ndarray, values: Mapping) -> list[str]:
    notes = []
    tolerance = axis_tolerance([p for m in modes for p in m.poles])
    for m in (m for m in modes if m.stability == "marginal"):
        where = ("at the origin: no restoring stiffness" if m.label == "real" else
                 "on the imaginary axis: no damping")
        notes.append(f"{m.axis}-mode pole {_pole_text(m.poles[0])} s^-1 {where} (within "
                     f"{tolerance:.3g} s^-1, {AXIS_TOLERANCE:g} of the fastest pole): small "
                     "deviations neither decay nor grow on this linearisation's time scale")
    for m in (m for m in modes if m.anti_damped):
        text = (f"{m.label} mode anti-damped (poles {format_poles(m)} s^-1, zeta = "
                f"{m.zeta:.3g}): small deviations grow by e every {m.time_constant:.3g} s here")
        if m.axis == "x" and A[1, 1] > 0.0 and not values.get(
                "formulation.dragOpposesVelocity", False):
            text += (f"; the cause is the x-velocity feedback d(ax)/d(vx) = {A[1, 1]:+.3g} s^-1 "
                     "> 0 of the reference formulation's drag, projected on the radial angles "
                     "as (Cw vx + Cs vx^2)(s1 + s2)/4, whose sign follows y: the x-motion is "
                     "anti-damped while y < 0 (MODEL.md sections 4 and 7); "
                     "formulation.dragOpposesVelocity=true (preset consistent) removes it")
        notes.append(text)
    return notes


def point_kind(state: np.ndarray, derivatives: np.ndarray, A: np.ndarray,
               stretches: np.ndarray) -> str:
    """:data:`SNAPSHOT`, :data:`EQUILIBRIUM` or :data:`SWITCHING` (see :class:`OperatingPoint`).

    Parameters
    ----------
    state, derivatives : numpy.ndarray
        ``(x, vx, y, vy)`` and its time derivative from the FMU.
    A : numpy.ndarray
        The Jacobian there (its rows' typical terms scale the acceleration tolerance).
    stretches : numpy.ndarray
        Stretches of radial 1, radial 2 and the tension line, m.

    Returns
    -------
    str
    """
    typical = np.abs(A * STATE_SCALES).max(axis=1)
    accelerations = np.abs(derivatives[[1, 3]])
    resting = (state[1] == 0.0 and state[3] == 0.0
               and bool(np.all(accelerations <= EQUILIBRIUM_TOLERANCE * typical[[1, 3]])))
    if not resting:
        return SNAPSHOT
    return SWITCHING if np.any(stretches == 0.0) else EQUILIBRIUM


def kind_note(kind: str, state: np.ndarray, derivatives: np.ndarray) -> str:
    """What a reader must know about a point of this kind before reading a number from it.

    Parameters
    ----------
    kind : str
        From :func:`point_kind`.
    state, derivatives : numpy.ndarray
        ``(x, vx, y, vy)`` and its time derivative.

    Returns
    -------
    str
        Empty for an equilibrium.
    """
    if kind == SNAPSHOT:
        return (f"snapshot (frozen-time) linearisation, not an equilibrium: the web moves "
                f"through this state (vy {state[3]:.3g} m/s, ay {derivatives[3]:.3g} m/s^2); "
                "the poles say how nearby motions converge or diverge while the regime lasts, "
                "but a DC gain, bandwidth or loop margin assumes a steady state that does not "
                "exist here (for those, analyse an equilibrium: slingctl bode --trim "
                "NAME=VALUE)")
    if kind == SWITCHING:
        return ("switching point: the web can rest here, but a line is exactly at its rest "
                "length, so its Heaviside term is on its switch and takes the value 1/2 (as "
                "in the reference): A is the mean of the one-sided Jacobians and describes "
                "neither side; no transfer function holds here (slingctl bode reports the "
                "one-sided models, each with the side it applies to)")
    return ""


def _point(me: _ModelExchange, name: str, state: np.ndarray, time: float, notes: list[str],
           values: Mapping) -> OperatingPoint:
    me.set_state(state)
    stretches = me.stretches()
    derivatives = me.derivatives()
    A = me.directional(me.state_vrs)
    fd = _finite_difference(me, state, None)
    modes = classify_modes(A)
    kind = point_kind(state, derivatives, A, stretches)
    notes = [n for n in (kind_note(kind, state, derivatives),) if n] + notes
    if name in ("above rest", "below rest"):
        notes = notes + [f"the x-mode assumes both radials taut, true only for |x| below their "
                         f"stretch {stretches[0]:.2g} m; beyond it one radial slackens"]
    return OperatingPoint(
        name=name, regime=regime_label(stretches), taut=tuple(bool(d > 0.0) for d in stretches),
        kind=kind, state=state, derivatives=derivatives, time=time, A=A,
        poles=np.array([p for m in modes for p in m.poles]), modes=modes,
        fd_max_rel_error=relative_difference(A, fd),
        notes=notes + _mode_notes(modes, A, values))


def linearise(values: Mapping | None = None, trajectory: Trajectory | None = None, *,
              fmu=None, preset: str = "sim1") -> list[OperatingPoint]:
    """Linearise the web at the operating points of a launch.

    Parameters
    ----------
    values : mapping, optional
        Parameter values; default the trajectory's parameters, or else the preset's.
    trajectory : Trajectory, optional
        The launch (with every output; at least the states and ``taut.*``); default: run it
        with `values` through the FMU's co-simulation.
    fmu : path, optional
        The FMU; default ``build/SlingshotWeb.fmu``.
    preset : str
        Preset used when neither `values` nor `trajectory` is given.

    Returns
    -------
    list of OperatingPoint
        release, mid-launch, above rest, below rest, equilibrium, then one point per further
        regime of the launch (see the module docstring for how each is chosen).
    """
    path = _fmu_path(fmu)
    if values is None:
        values = (dict(trajectory.parameters) if trajectory is not None
                  else params.resolve(path, preset))
    me = _instance(path)
    if trajectory is None:
        trajectory = _cached_simulator(str(path), fmu_mtime(path)).launch(values)
    chosen = _chosen_states(trajectory)
    with me.lock:
        me.prepare(values)
        return [_point(me, name, state, time, notes, values)
                for name, state, time, notes in chosen]
