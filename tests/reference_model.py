"""Independent plain-numpy reference of the slingshot-web model (MODEL.md sections 1-4).

Written from the specification only, as a cross-check of the FMU. Parameters are a dict keyed by
the FMU's variable names (``fmu_src/variables.h``); the state is ordered as in the FMU:
``(x, vx, y, vy, energy.dissipated)``. Forces are the forces *on the spider* as they enter the
equations of motion, keyed by the FMU's output names.
"""

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

#: Model parameters with the defaults of ``fmu_src/variables.h`` (Simulation 1).
DEFAULTS = {
    "spider.mass": 1.6e-6,
    "spider.diameter": 1.3e-3,
    "spider.dragCoefficient": 1.25,
    "radial.count": 8,
    "radial.E": 4.5e9,
    "radial.diameter": 1e-6,
    "radial.restLength": 0.03395,
    "radial.length": 0.045,
    "radial.stiffnessScale": 1.0,
    "radial.xFactor": 0.08,
    "radial.stiffnessAsymmetry": 0.0,
    "radial1.restLengthChange": 0.0,
    "radial2.restLengthChange": 0.0,
    "capture.segmentsPerRadial": 13,
    "capture.segmentLength": 6.5e-3,
    "tension.E": 3.5e9,
    "tension.diameter": 1e-6,
    "tension.restLength": 0.06,
    "tension.stiffnessScale": 1.0,
    "air.viscosity": 1.85e-5,
    "air.density": 1.0,
    "web.dragScale": 1.0,
    "formulation.trueTensionDirection": False,
    "formulation.dragOpposesVelocity": False,
    "formulation.signedQuadraticDrag": False,
    "release.x0": -4.5e-4,
    "release.y0": -0.012,
    "release.time": 0.0,
}

#: Overrides turning the defaults (Simulation 1) into Simulation 2.
SIMULATION_2 = {"release.x0": -1.8e-3}

#: Overrides selecting the physically consistent formulation (MODEL.md section 4).
CONSISTENT = {
    "formulation.trueTensionDirection": True,
    "formulation.dragOpposesVelocity": True,
    "formulation.signedQuadraticDrag": True,
    "radial.xFactor": 1.0,
}

#: Names of the force outputs, x and y for each source, as the FMU names them.
FORCE_NAMES = tuple(
    f"force.{source}.{axis}"
    for source in ("radial1", "radial2", "tension", "webDrag", "spiderDrag")
    for axis in ("x", "y")
)


def parameters(*overrides):
    """Return the default parameters updated by the given override dicts.

    Parameters
    ----------
    *overrides : dict
        Dicts keyed by parameter name, applied in order.

    Returns
    -------
    dict
        A new parameter dict.
    """
    p = dict(DEFAULTS)
    for override in overrides:
        unknown = set(override) - set(DEFAULTS)
        if unknown:
            raise KeyError(f"unknown parameters: {sorted(unknown)}")
        p.update(override)
    return p


def derived(p):
    """Derived coefficients Kr, Kt, Cw, Cs (MODEL.md section 2), keyed by the FMU's names.

    Parameters
    ----------
    p : dict
        Model parameters.

    Returns
    -------
    dict
        ``radial.stiffness`` Kr [N/m], ``tension.stiffness`` Kt [N/m],
        ``web.dragCoefficient`` Cw [kg/s], ``spider.quadraticDragCoefficient`` Cs [kg/m].
    """
    area_r = np.pi * p["radial.diameter"] ** 2 / 4.0
    area_t = np.pi * p["tension.diameter"] ** 2 / 4.0
    n_r = p["radial.count"]
    silk_length = n_r * (p["radial.length"]
                         + p["capture.segmentsPerRadial"] * p["capture.segmentLength"])
    return {
        "radial.stiffness": p["radial.stiffnessScale"] * n_r * p["radial.E"] * area_r
        / p["radial.restLength"],
        "tension.stiffness": p["tension.stiffnessScale"] * p["tension.E"] * area_t
        / p["tension.restLength"],
        "web.dragCoefficient": p["web.dragScale"] * 4.0 * np.pi * p["air.viscosity"] * silk_length,
        "spider.quadraticDragCoefficient": 0.5 * p["spider.dragCoefficient"] * p["air.density"]
        * np.pi / 4.0 * p["spider.diameter"] ** 2,
    }


def lengths(p, x, y):
    """Lengths of radial 1, radial 2 and the tension line at spider position (x, y).

    Parameters
    ----------
    p : dict
        Model parameters.
    x, y : float
        Spider position [m].

    Returns
    -------
    numpy.ndarray
        ``(lr1, lr2, lt)`` [m].
    """
    l_re = p["radial.restLength"]
    l_te = p["tension.restLength"]
    return np.array([np.hypot(y, l_re + x), np.hypot(y, l_re - x), np.hypot(x, l_te + y)])


def stretches(p, x, y):
    """Stretches (length minus rest length) of radial 1, radial 2 and the tension line.

    Computed as (l² − L²)/(l + L), which keeps full relative precision near zero stretch (the
    integrator's tautness events need it).

    Parameters
    ----------
    p : dict
        Model parameters.
    x, y : float
        Spider position [m].

    Returns
    -------
    numpy.ndarray
        ``(Δ1, Δ2, Δt)`` [m].
    """
    l_re = p["radial.restLength"]
    l_te = p["tension.restLength"]
    d1, d2 = p["radial1.restLengthChange"], p["radial2.restLengthChange"]
    rest = np.array([*_radial_rest_lengths(p), l_te])
    # a radial of rest length Lre + d: l² − (Lre + d)² = (l² − Lre²) − d (2 Lre + d)
    excess = np.array([y * y + x * (2.0 * l_re + x) - d1 * (2.0 * l_re + d1),
                       y * y + x * (x - 2.0 * l_re) - d2 * (2.0 * l_re + d2),
                       x * x + y * (2.0 * l_te + y)])
    return excess / (lengths(p, x, y) + rest)


def _radial_rest_lengths(p):
    """Rest lengths of radial 1 and radial 2: Lre plus each one's change (anchors stay at
    ∓Lre)."""
    l_re = p["radial.restLength"]
    return l_re + p["radial1.restLengthChange"], l_re + p["radial2.restLengthChange"]


def tautness(p, x, y):
    """Heaviside factors Θ(Δ) of the three lines, 0.5 at exactly zero stretch (MODEL.md 1).

    Parameters
    ----------
    p : dict
        Model parameters.
    x, y : float
        Spider position [m].

    Returns
    -------
    numpy.ndarray
        ``(Θ1, Θ2, Θt)``.
    """
    return np.heaviside(stretches(p, x, y), 0.5)


def _radial_stiffnesses(p):
    """Stiffness of radial 1 and radial 2: (1 + a) Kr/2 and (1 - a) Kr/2, a the asymmetry,
    each as K = E A / L for its own rest length L (Kr is for Lre)."""
    a = p["radial.stiffnessAsymmetry"]
    half = 0.5 * derived(p)["radial.stiffness"]
    l_re = p["radial.restLength"]
    rest1, rest2 = _radial_rest_lengths(p)
    return (1.0 + a) * half * l_re / rest1, (1.0 - a) * half * l_re / rest2


def _line_forces(p, x, y, taut):
    """Radial and tension forces on the spider, keyed by force output name."""
    l_re = p["radial.restLength"]
    l_te = p["tension.restLength"]
    c = derived(p)
    lr1, lr2, lt = lengths(p, x, y)
    d1, d2, dt = stretches(p, x, y)
    k1, k2 = _radial_stiffnesses(p)
    f1 = k1 * d1 * taut[0]
    f2 = k2 * d2 * taut[1]
    ft = c["tension.stiffness"] * dt * taut[2]
    kx = p["radial.xFactor"]
    ct = (l_te + y) / lt if p["formulation.trueTensionDirection"] else (l_te - y) / lt
    return {
        "force.radial1.x": -kx * f1 * (l_re + x) / lr1,
        "force.radial1.y": -f1 * y / lr1,
        "force.radial2.x": kx * f2 * (l_re - x) / lr2,
        "force.radial2.y": -f2 * y / lr2,
        "force.tension.x": -ft * x / lt,
        "force.tension.y": -ft * ct,
    }


def _drag_forces(p, x, vx, y, vy):
    """Web (Stokes) and spider (quadratic) drag forces on the spider, keyed by output name."""
    c = derived(p)
    cw = c["web.dragCoefficient"]
    cs = c["spider.quadraticDragCoefficient"]
    if p["formulation.dragOpposesVelocity"]:
        speed = np.hypot(vx, vy)
        return {
            "force.webDrag.x": -0.5 * cw * vx,
            "force.webDrag.y": -0.5 * cw * vy,
            "force.spiderDrag.x": -cs * speed * vx,
            "force.spiderDrag.y": -cs * speed * vy,
        }
    lr1, lr2, _ = lengths(p, x, y)
    l_re = p["radial.restLength"]
    proj_x = 0.25 * (y / lr1 + y / lr2)
    proj_y = 0.25 * ((l_re + x) / lr1 + (l_re - x) / lr2)
    if p["formulation.signedQuadraticDrag"]:
        qx, qy = vx * abs(vx), vy * abs(vy)
    else:
        qx, qy = vx ** 2, vy ** 2
    return {
        "force.webDrag.x": -proj_x * cw * vx,
        "force.webDrag.y": -proj_y * cw * vy,
        "force.spiderDrag.x": -proj_x * cs * qx,
        "force.spiderDrag.y": -proj_y * cs * qy,
    }


def forces(p, state, taut=None):
    """All forces on the spider as they enter the equations of motion.

    Parameters
    ----------
    p : dict
        Model parameters.
    state : array_like
        ``(x, vx, y, vy[, energy.dissipated])``.
    taut : array_like, optional
        Θ factors of (radial 1, radial 2, tension) to use instead of Θ(Δ) (the integrator
        freezes them between stretch events).

    Returns
    -------
    dict
        Force components [N] keyed by the names in :data:`FORCE_NAMES`.
    """
    x, vx, y, vy = state[:4]
    if taut is None:
        taut = tautness(p, x, y)
    return _line_forces(p, x, y, taut) | _drag_forces(p, x, vx, y, vy)


def rhs(p, state, taut=None):
    """Right-hand side of the equations of motion and of the dissipated energy.

    Parameters
    ----------
    p : dict
        Model parameters.
    state : array_like
        ``(x, vx, y, vy, energy.dissipated)``.
    taut : array_like, optional
        Frozen Θ factors, see :func:`forces`.

    Returns
    -------
    numpy.ndarray
        ``(vx, ax, vy, ay, D·v)``: D·v is the power taken out by drag.
    """
    x, vx, y, vy = state[:4]
    f = forces(p, state, taut)
    fx = sum(f[name] for name in FORCE_NAMES if name.endswith(".x"))
    fy = sum(f[name] for name in FORCE_NAMES if name.endswith(".y"))
    drag_x = f["force.webDrag.x"] + f["force.spiderDrag.x"]
    drag_y = f["force.webDrag.y"] + f["force.spiderDrag.y"]
    m = p["spider.mass"]
    return np.array([vx, fx / m, vy, fy / m, -(drag_x * vx + drag_y * vy)])


def kinetic_energy(p, state):
    """Kinetic energy ½ m |v|² [J] of the spider at ``state``."""
    return 0.5 * p["spider.mass"] * (state[1] ** 2 + state[3] ** 2)


def elastic_energy(p, state):
    """Elastic energy [J] of the taut lines: ½k1Δ1²Θ1 + ½k2Δ2²Θ2 + ½KtΔt²Θt (k1 = k2 = Kr/2
    for symmetric radials)."""
    k = np.array([*_radial_stiffnesses(p), derived(p)["tension.stiffness"]])
    d = stretches(p, state[0], state[2])
    return float(np.sum(0.5 * k * d ** 2 * np.heaviside(d, 0.5)))


def initial_state(p):
    """State at release: at rest at (x0, y0), nothing dissipated yet."""
    return np.array([p["release.x0"], 0.0, p["release.y0"], 0.0, 0.0])


@dataclass
class Trajectory:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : numpy.ndarray
        The requested time grid [s].
    states : numpy.ndarray
        States on the grid, shape ``(len(t), 5)``.
    peak_time : float
        Time of the highest y from release [s] (exact, from a vy = 0 event).
    peak_displacement : float
        Highest y − y0 [m].
    """

    t: np.ndarray
    states: np.ndarray
    peak_time: float
    peak_displacement: float


def _stretch_event(p, line, taut, threshold):
    """Terminal event at the next change of tautness of ``line`` (0, 1 or 2).

    The event fires where the stretch crosses ``threshold`` (0, or within 1e-18 m of it for a
    line whose tautness just changed, so that the event function starts strictly on the new
    side and a short excursion back within the first step is still found).
    """
    def event(_t, s):
        return stretches(p, s[0], s[2])[line] - threshold
    event.terminal = True
    event.direction = -1.0 if taut[line] else 1.0
    return event


#: Offset [m] of the event threshold of a line whose tautness just changed.
_RESTART_OFFSET = 1e-18


def _peak_event(_t, s):
    """vy crossing zero downward: a maximum of y."""
    return s[3]


_peak_event.direction = -1.0


def _integrate_segments(p, t0, t1, rtol, atol, max_segments):
    """Integrate from release to ``t1``, restarting at every change of tautness.

    Yields the dense solution of each segment with its time span and the y-maxima found in it.
    """
    state = initial_state(p)
    taut = stretches(p, state[0], state[2]) > 0.0
    thresholds = np.zeros(3)
    t = t0
    for _ in range(max_segments):
        events = [_stretch_event(p, line, taut, thresholds[line]) for line in range(3)]
        frozen = taut.astype(float)
        sol = solve_ivp(lambda _t, s: rhs(p, s, frozen), (t, t1), state, method="DOP853",
                        rtol=rtol, atol=atol, events=events + [_peak_event], dense_output=True)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        yield sol.sol, (t, sol.t[-1]), sol.t_events[3], sol.y_events[3]
        if sol.status == 0:
            return
        line = next(i for i in range(3) if sol.t_events[i].size)
        t, state = sol.t_events[line][0], sol.y_events[line][0]
        taut = taut.copy()
        taut[line] = not taut[line]
        thresholds = np.zeros(3)
        offset = _RESTART_OFFSET if taut[line] else -_RESTART_OFFSET
        thresholds[line] = stretches(p, state[0], state[2])[line] - offset
    raise RuntimeError(f"more than {max_segments} tautness changes")


#: Absolute tolerances per state: metres, m/s, metres, m/s, joules.
ATOL = np.array([1e-16, 1e-14, 1e-16, 1e-14, 1e-20])


def simulate(p, t_grid, rtol=1e-12, atol=ATOL, max_segments=10000):
    """Integrate the model with DOP853, stepping onto every change of line tautness.

    The spider holds still at (x0, y0) until ``release.time``. Between changes of tautness the
    Θ factors are frozen, so every integration step sees a smooth right-hand side.

    Parameters
    ----------
    p : dict
        Model parameters.
    t_grid : array_like
        Increasing output times [s].
    rtol : float, optional
        Relative tolerance of solve_ivp.
    atol : array_like, optional
        Absolute tolerances per state.
    max_segments : int, optional
        Bound on the number of tautness changes.

    Returns
    -------
    Trajectory
        States on ``t_grid`` and the y-peak.
    """
    t_grid = np.asarray(t_grid, dtype=float)
    t0 = max(p["release.time"], t_grid[0])
    states = np.tile(initial_state(p), (t_grid.size, 1))
    peak_time, peak_y = np.nan, -np.inf
    for dense, (ta, tb), t_max, y_max in _integrate_segments(p, t0, t_grid[-1], rtol, atol,
                                                             max_segments):
        inside = (t_grid >= ta) & (t_grid <= tb)
        if inside.any():
            states[inside] = dense(t_grid[inside]).T
        for tm, ym in zip(t_max, y_max):
            if ym[2] > peak_y:
                peak_time, peak_y = tm, ym[2]
    return Trajectory(t_grid, states, peak_time - p["release.time"],
                      peak_y - p["release.y0"])


def jacobian_fd(p, state, steps):
    """Central finite-difference Jacobian of :func:`rhs` w.r.t. (x, vx, y, vy).

    Parameters
    ----------
    p : dict
        Model parameters.
    state : array_like
        ``(x, vx, y, vy, energy.dissipated)``.
    steps : array_like
        Difference steps for x, vx, y, vy (keep them well inside the current tautness regime).

    Returns
    -------
    numpy.ndarray
        Shape ``(5, 4)``: rows are the five derivatives, columns the four mechanical states.
    """
    state = np.asarray(state, dtype=float)
    jac = np.empty((5, 4))
    for j, h in enumerate(steps):
        e = np.zeros(5)
        e[j] = h
        jac[:, j] = (rhs(p, state + e) - rhs(p, state - e)) / (2.0 * h)
    return jac


def _roots(f, ta, tb, samples):
    """Every root of f (vectorised) on [ta, tb]: sign changes on `samples` points, then brentq."""
    from scipy.optimize import brentq

    t = np.linspace(ta, tb, samples)
    v = f(t)
    roots = []
    for k in np.flatnonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0):
        roots.append(brentq(f, t[k], t[k + 1], xtol=1e-17, rtol=1e-15, maxiter=200))
    roots += [x for x, fx in zip(t, v) if fx == 0.0]
    return sorted(roots)


def step_metrics_by_events(p, stop=0.2, final_value=0.0, rise_limits=(0.1, 0.9),
                           settling_band=0.02, absolute_band=1.75e-3, rtol=1e-12):
    """Step-response metrics of a launch from events on the DOP853 dense output.

    The same definitions as slingctl's metrics, found independently: first upward crossings of
    the rise limits, extrema at vy = 0, the last crossings of the settling-band edges and the
    paper's first extremum after the main peak inside the absolute band. Times from release.

    Returns
    -------
    dict
        ``rise_time``, ``peak``, ``peak_time``, ``overshoot``, ``settling_time_relative``,
        ``settling_time_absolute``, ``settling_time_paper`` (NaN where they do not exist).
    """
    y0 = p["release.y0"]
    step = final_value - y0
    release = p["release.time"]
    segments = list(_integrate_segments(p, release, stop, rtol, ATOL, 10000))
    bands = (settling_band, absolute_band / abs(step))
    levels = {"low": rise_limits[0], "high": rise_limits[1]}
    for b, band in enumerate(bands):
        levels[f"edge{b}-"] = 1.0 - band
        levels[f"edge{b}+"] = 1.0 + band
    crossings = {name: [] for name in levels}
    extrema = []  # (time, r)
    r_end = 0.0
    for dense, (ta, tb), _, _ in segments:
        if tb <= ta:
            continue
        samples = max(64, int(200 * (tb - ta) / 1e-3))

        def r(t, dense=dense):
            return (dense(t)[2] - y0) / step

        def vy(t, dense=dense):
            return dense(t)[3]
        for name, level in levels.items():
            crossings[name] += _roots(lambda t, level=level: r(t) - level, ta, tb, samples)
        extrema += [(t, r(t)) for t in _roots(vy, ta, tb, samples)
                    if ta < t < tb or (t == tb and tb < stop)]
        r_end = r(tb)
    candidates = [(release, 0.0)] + extrema + [(stop, r_end)]
    peak_time, r_peak = max(candidates, key=lambda c: (c[1], -c[0]))
    rise_start = min(crossings["low"], default=np.nan)
    rise_end = min(crossings["high"], default=np.nan)
    settling = []
    for b, band in enumerate(bands):
        last = max(crossings[f"edge{b}-"] + crossings[f"edge{b}+"], default=release)
        settling.append(np.nan if abs(r_end - 1.0) >= band else last)
    paper = next((t for t, value in sorted(extrema) if t > peak_time and abs(value - 1.0) < bands[1]),
                 np.nan)
    return {"rise_time": rise_end - rise_start, "peak": r_peak * step,
            "peak_time": peak_time - release, "overshoot": max(0.0, r_peak - 1.0),
            "settling_time_relative": settling[0] - release,
            "settling_time_absolute": settling[1] - release,
            "settling_time_paper": paper - release}
