"""Controller synthesis on the linearised arrest: PID loop shaping, pole placement and LQR,
each realised as gains of the controller FMU (:mod:`slingctl.closedloop`).

Every method works on the arrest plant of :func:`slingctl.closedloop.arrest` (states y, vy;
input the line's rest-length change) discretised with a zero-order hold at the sample period
``Ts``, and returns a :class:`Synthesis`: the controller FMU's gains, what the method itself
computed, and which parts of the result the FMU runs exactly and which it only approximates.

- :func:`tune_pid` shapes the loop as MATLAB's ``pidtune(sys, type, wc)`` does when it is given
  the crossover: the loop (controller, ZOH plant and the one sample of delay of the Jacobi
  master, :func:`slingctl.closedloop.loop_transfer`) crosses 0 dB at the requested ``wc`` with
  the requested phase margin. A PD or PI has two gains for those two conditions; a PID has a
  third, fixed here by ``ti = 4 td`` (:data:`PID_TI_PER_TD`) where pidtune uses its own
  robustness criterion. The phase is python-control's frequency response, unwrapped from low
  frequency.
- :func:`place_poles` (``control.place``) and :func:`lqr` (``control.dlqr``, Bryson's weights)
  compute a state feedback ``u[k] = -k1 y[k] - k2 vy[k]`` for the sampled plant. The controller
  FMU runs it exactly as a PD without filter (``kp = k1``, ``td = k2 / k1``, ``tf = 0``,
  ``ti = 0``) on the measured ``position.y`` and ``velocity.y``; what it does not run is the
  design's timing: the master delivers the line change one sample after the sample it was
  computed from, so the realised closed loop (the prediction) has the poles of the loop with
  that delay, not the ones placed. A state feedback with ``k2 / k1 < 0`` needs a negative
  derivative time, which the FMU refuses: such a design is an error.

Every method's linear loop is then predicted (:func:`slingctl.closedloop.predict`, limits
aside) and its margins read (:func:`slingctl.closedloop.margins`); the nonlinear check is the
co-simulation (:func:`slingctl.closedloop.co_simulate`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from . import closedloop as cl
from .errors import SlingctlError

#: Integral time per derivative time of a tuned PID (the classical Ziegler-Nichols ratio: the
#: unfiltered controller's two zeros coincide).
PID_TI_PER_TD = 4.0
#: Forms of :func:`tune_pid` and the controller term their one free time constant sets.
FORMS = ("pd", "pid", "pi")
#: Range of the free time constant searched by :func:`tune_pid`, s (log-spaced grid).
TIME_CONSTANT_RANGE = (1e-6, 10.0)
TIME_CONSTANT_GRID = 81
#: The controller FMU's range of kp (variables.h).
KP_RANGE = (-1e3, 1e3)


@dataclass(frozen=True)
class Synthesis:
    """A controller computed on the linear arrest, as the controller FMU's gains.

    Attributes
    ----------
    method : str
        ``"pidtune"``, ``"place"`` or ``"lqr"``.
    kp, ti, td, tf, sample_period : float
        The controller FMU's gains (m/m; s, ``ti = 0``: no integral term).
    design : dict
        What the method computed (requested values, gains, placed poles, weights), plain data.
    realised : tuple of str
        What the controller FMU runs exactly, and what it approximates.
    gain_margin_db, phase_margin_deg : float
        Of the realised linear loop (python-control ``stability_margins``).
    realised_poles_s : list of [float, float]
        The realised linear closed loop's poles (python-control ``feedback`` of the loop
        transfer), ``ln z / Ts`` as [re, im] in rad/s; the delay's pole at z = 0 has none.
    open_loop, closed_loop : slingctl.closedloop.LinearPrediction
        The linear arrest without and with the controller.
    """

    method: str
    kp: float
    ti: float
    td: float
    tf: float
    sample_period: float
    design: dict
    realised: tuple
    gain_margin_db: float
    phase_margin_deg: float
    realised_poles_s: list
    open_loop: cl.LinearPrediction
    closed_loop: cl.LinearPrediction

    def controller_parameters(self, travel: float = cl.TRAVEL,
                              rate: float = cl.RATE_LIMIT) -> dict:
        """The controller FMU's parameter values for this controller and these limits."""
        return {"controller.kp": self.kp, "controller.ti": self.ti, "controller.td": self.td,
                "controller.tf": self.tf, "controller.samplePeriod": self.sample_period,
                "controller.outputMin": -travel, "controller.outputMax": travel,
                "controller.rateLimit": rate}


def _plant(model: cl.Arrest, sample_period: float) -> control.StateSpace:
    if not sample_period > 0.0:
        raise SlingctlError(f"the sample period must be positive, not {sample_period:g} s")
    return control.c2d(model.plant, sample_period, "zoh")


def _finish(method: str, model: cl.Arrest, gains: dict, sample_period: float, design: dict,
            realised: tuple) -> Synthesis:
    """The Synthesis of `gains` (kp, ti, td, tf): checked against the FMU's ranges, predicted
    and its margins read."""
    kp, ti, td, tf = (gains[k] for k in ("kp", "ti", "td", "tf"))
    if not (math.isfinite(kp) and KP_RANGE[0] <= kp <= KP_RANGE[1]):
        raise SlingctlError(f"the {method} design needs kp = {kp:.4g}, outside the controller "
                            f"FMU's range [{KP_RANGE[0]:g}, {KP_RANGE[1]:g}]: ask for a slower "
                            "closed loop")
    prediction = cl.predict(model, kp, td, tf, sample_period, ti)
    if prediction.stability != "stable":
        raise SlingctlError(f"the {method} design kp = {kp:.4g}, td = {td:.4g} s, ti = "
                            f"{ti:.4g} s is {prediction.stability} once the controller runs "
                            "as the FMU does (sampled, one sample of delay): ask for a slower "
                            "closed loop or a shorter sample period")
    gm, pm = cl.margins(model, kp, td, tf, sample_period, ti)
    return Synthesis(method, kp, ti, td, tf, sample_period, design, realised, gm, pm,
                     realised_poles(model, gains, sample_period),
                     cl.predict(model, 0.0, 0.0, 0.0, sample_period), prediction)


def realised_poles(model: cl.Arrest, gains: dict, sample_period: float) -> list:
    """The s-plane poles (``ln z / Ts``, [re, im] in rad/s) of the closed loop of `gains`
    (kp, ti, td, tf) as the controller FMU and the master run it; poles at z = 0 have none."""
    loop = _loop(_plant(model, sample_period), gains, sample_period)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        z = np.asarray(control.poles(control.feedback(loop, 1, sign=-1)), dtype=complex)
    z = z[np.abs(z) > 1e-12]
    return _complex_list(np.log(z) / sample_period)


# ---- PID loop shaping ------------------------------------------------------------------------


def _pid_gains(form: str, tau: float, kp: float, tf: float) -> dict:
    """The gains of `form` with its free time constant `tau` (module docstring)."""
    if form == "pd":
        return {"kp": kp, "ti": 0.0, "td": tau, "tf": tf}
    if form == "pid":
        return {"kp": kp, "ti": PID_TI_PER_TD * tau, "td": tau, "tf": tf}
    return {"kp": kp, "ti": tau, "td": 0.0, "tf": 0.0}


def _loop(plant_d, gains: dict, sample_period: float) -> control.StateSpace:
    return cl.loop_transfer(plant_d, gains["kp"], gains["td"], gains["tf"], sample_period,
                            gains["ti"])


def loop_response(plant_d, gains: dict, sample_period: float, frequency: float) -> complex:
    """The loop's frequency response at `frequency` (rad/s), python-control's."""
    with warnings.catch_warnings():   # scipy's conditioning note on the loop's polynomial form
        warnings.simplefilter("ignore")
        response = control.frequency_response(_loop(plant_d, gains, sample_period), [frequency])
    return complex(np.asarray(response.complex).ravel()[0])


def _phase_error(response: complex, target: float) -> float:
    """How far the phase of `response` lies above `target` (deg), wrapped to [-180, 180)."""
    return (math.degrees(np.angle(response)) - target + 180.0) % 360.0 - 180.0


def tune_pid(model: cl.Arrest, crossover: float, phase_margin: float = 60.0, *,
             form: str = "pd", tf: float | None = None,
             sample_period: float = cl.SAMPLE_PERIOD) -> Synthesis:
    """The PD, PID or PI whose loop crosses 0 dB at `crossover` with `phase_margin`.

    Parameters
    ----------
    model : slingctl.closedloop.Arrest
        The arrest regime.
    crossover : float
        Gain crossover frequency, rad/s (below the Nyquist frequency ``pi / Ts``).
    phase_margin : float
        Phase margin at the crossover, degrees (0 to 180).
    form : str
        ``"pd"`` (``ti = 0``), ``"pid"`` (``ti = 4 td``) or ``"pi"`` (``td = 0``).
    tf : float, optional
        Derivative filter time constant, s (default the sample period; unused for a PI).
    sample_period : float
        Ts, s.

    Returns
    -------
    Synthesis
        ``design`` holds the requested and the achieved crossover and phase margin.

    Raises
    ------
    SlingctlError
        For a crossover at or above the Nyquist frequency, a phase margin outside (0, 180),
        an unknown form, or a phase margin the form cannot reach at this crossover (the
        message gives the range it can).
    """
    if form not in FORMS:
        raise SlingctlError(f"unknown controller form '{form}' (forms: {', '.join(FORMS)})")
    plant_d = _plant(model, sample_period)
    nyquist = math.pi / sample_period
    if not 0.0 < crossover < nyquist:
        raise SlingctlError(f"the crossover {crossover:g} rad/s must lie between 0 and the "
                            f"Nyquist frequency pi/Ts = {nyquist:.4g} rad/s")
    if not 0.0 < phase_margin < 180.0:
        raise SlingctlError(f"the phase margin must lie between 0 and 180 deg, not "
                            f"{phase_margin:g}")
    tf = sample_period if tf is None else tf
    if tf < 0.0:
        raise SlingctlError(f"the derivative filter time constant must be 0 or more, not {tf:g} s")
    target = phase_margin - 180.0

    def error(tau: float) -> float:
        return _phase_error(loop_response(plant_d, _pid_gains(form, tau, 1.0, tf),
                                          sample_period, crossover), target)

    taus = np.geomspace(*TIME_CONSTANT_RANGE, TIME_CONSTANT_GRID)
    errors = np.array([error(t) for t in taus])
    # a root where the wrapped error changes sign continuously, not where it wraps
    crossings = np.flatnonzero((np.sign(errors[1:]) != np.sign(errors[:-1]))
                               & (np.abs(np.diff(errors)) < 180.0))
    if crossings.size == 0:
        margins = errors + phase_margin
        raise SlingctlError(
            f"a {form.upper()} at Ts = {sample_period:g} s reaches phase margins from "
            f"{margins.min():.1f} to {margins.max():.1f} deg at {crossover:g} rad/s, not "
            f"{phase_margin:g}: ask for one in that range, another crossover or another form")
    k = int(crossings[0])
    tau = brentq(error, taus[k], taus[k + 1], xtol=1e-12, rtol=1e-10)
    magnitude = abs(loop_response(plant_d, _pid_gains(form, tau, 1.0, tf), sample_period,
                                  crossover))
    gains = _pid_gains(form, tau, 1.0 / magnitude, tf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, pm_all, _, _, wgc_all, _ = control.stability_margins(
            _loop(plant_d, gains, sample_period), returnall=True, method="frd")
    design = {"form": form, "crossover_rad_s": crossover, "phase_margin_deg": phase_margin,
              "gain_crossovers_rad_s": [float(w) for w in np.atleast_1d(wgc_all)],
              "phase_margins_deg": [float(p) for p in np.atleast_1d(pm_all)]}
    if form == "pid":
        design["ti_per_td"] = PID_TI_PER_TD
    realised = ("the controller FMU runs this law exactly (sampled PID with its derivative "
                "filter, one sample of delay in the master): the loop the crossover and phase "
                "margin were shaped on",)
    return _finish("pidtune", model, gains, sample_period, design, realised)


# ---- state feedback --------------------------------------------------------------------------


def _state_feedback(method: str, model: cl.Arrest, gain: np.ndarray, sample_period: float,
                    design: dict) -> Synthesis:
    """The state feedback ``u = -gain (y, vy)`` as the controller FMU's PD without filter."""
    k1, k2 = (float(g) for g in np.ravel(gain))
    if k1 == 0.0 or k2 / k1 < 0.0:
        a = np.asarray(model.plant.A)
        raise SlingctlError(f"the {method} state feedback u = -({k1:.4g} y + {k2:.4g} vy) "
                            "needs a negative derivative time td = k2/k1 or none; the "
                            "controller FMU runs td >= 0 only (k1, k2 of one sign): ask for "
                            "poles that add both stiffness and damping to the arrest (wn above "
                            f"its {math.sqrt(-a[1, 0]):.4g} rad/s and zeta wn above its "
                            f"{-a[1, 1] / 2:.4g} 1/s) or take both away")
    plant_d = _plant(model, sample_period)
    poles = np.linalg.eigvals(plant_d.A - plant_d.B @ np.atleast_2d(gain))
    design = {**design, "gain": [k1, k2], "design_poles_z": _complex_list(poles),
              "design_poles_s": _complex_list(np.log(poles.astype(complex)) / sample_period)}
    realised = ("exact: the state feedback u = -k1 position.y - k2 velocity.y on the sampled "
                "measurements is the controller FMU's PD with kp = k1, td = k2/k1, no filter "
                "(tf = 0) and no integral (ti = 0)",
                "approximated: the design assumes the line change acts from the sample it was "
                "computed at; the master delivers it one sample later, so the realised loop's "
                "poles (the prediction) are not the design's")
    return _finish(method, model, {"kp": k1, "ti": 0.0, "td": k2 / k1, "tf": 0.0},
                   sample_period, design, realised)


def _complex_list(values) -> list:
    """Poles as [re, im] pairs (JSON has no complex numbers), sorted by imaginary part."""
    return [[float(v.real), float(v.imag)] for v in sorted(np.asarray(values, complex),
                                                          key=lambda v: (v.imag, v.real))]


def poles_from(zeta: float, wn: float) -> np.ndarray:
    """The s-plane pole pair of damping ratio `zeta` and natural frequency `wn` (rad/s).

    Examples
    --------
    >>> poles_from(0.6, 100.0)
    array([-60.+80.j, -60.-80.j])
    """
    if not (zeta > 0.0 and wn > 0.0):
        raise SlingctlError(f"a pole pair needs zeta > 0 and wn > 0, not zeta = {zeta:g}, "
                            f"wn = {wn:g} rad/s")
    root = np.sqrt(complex(1.0 - zeta ** 2))
    return np.array([wn * (-zeta + 1j * root), wn * (-zeta - 1j * root)])


def place_poles(model: cl.Arrest, poles, sample_period: float = cl.SAMPLE_PERIOD) -> Synthesis:
    """State feedback placing the sampled arrest's poles at `poles` (s-plane, rad/s).

    Parameters
    ----------
    model : slingctl.closedloop.Arrest
        The arrest regime.
    poles : sequence of complex
        Two closed-loop poles, real or a conjugate pair, in the left half-plane; mapped to
        ``z = exp(s Ts)`` and placed by ``control.place`` (``control.acker`` for a double pole,
        which ``place`` does not take for one input).
    sample_period : float
        Ts, s.

    Returns
    -------
    Synthesis
        ``design`` holds the requested poles, the gain and the poles it places.
    """
    s = np.asarray(poles, dtype=complex).ravel()
    if s.size != 2 or not np.all(s.real < 0.0) or not np.isclose(
            np.sort_complex(s), np.sort_complex(s.conj())).all():
        raise SlingctlError("pole placement on the arrest takes two poles in the left "
                            "half-plane, real or a conjugate pair (e.g. zeta=0.7,wn=300 or "
                            "-200+200j,-200-200j)")
    plant_d = _plant(model, sample_period)
    z = np.exp(s * sample_period)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        repeated = np.isclose(z[0], z[1], rtol=1e-9, atol=0.0)
        gain = (control.acker if repeated else control.place)(plant_d.A, plant_d.B, z)
    design = {"requested_poles_s": _complex_list(s),
              "algorithm": "control.acker" if repeated else "control.place"}
    return _state_feedback("place", model, np.asarray(gain, dtype=float), sample_period, design)


def bryson_weights(max_y: float, max_vy: float, max_line: float) -> tuple[np.ndarray, np.ndarray]:
    """Q and R of Bryson's rule: each state and the input weighted by one over its largest
    acceptable value squared.

    Examples
    --------
    >>> Q, R = bryson_weights(1e-3, 0.5, 2e-3)
    >>> Q.diagonal().tolist(), R.tolist()
    ([1000000.0, 4.0], [[250000.0]])
    """
    for name, value in (("y", max_y), ("vy", max_vy), ("line", max_line)):
        if not (math.isfinite(value) and value > 0.0):
            raise SlingctlError(f"Bryson's weight of {name} needs a positive largest value, "
                                f"not {value:g}")
    return np.diag([max_y ** -2, max_vy ** -2]), np.array([[max_line ** -2]])


def lqr(model: cl.Arrest, *, max_y: float, max_vy: float, max_line: float,
        sample_period: float = cl.SAMPLE_PERIOD) -> Synthesis:
    """The discrete LQR of the sampled arrest with Bryson's weights (``control.dlqr``).

    Parameters
    ----------
    model : slingctl.closedloop.Arrest
        The arrest regime.
    max_y, max_vy, max_line : float
        Largest acceptable height (m), speed (m/s) and line change (m):
        :func:`bryson_weights`.
    sample_period : float
        Ts, s.

    Returns
    -------
    Synthesis
        ``design`` holds Q, R, the gain, the Riccati solution's poles.
    """
    Q, R = bryson_weights(max_y, max_vy, max_line)
    plant_d = _plant(model, sample_period)
    gain, _, _ = control.dlqr(plant_d.A, plant_d.B, Q, R)
    design = {"max_y_m": max_y, "max_vy_m_s": max_vy, "max_line_m": max_line,
              "Q": Q.tolist(), "R": R.tolist()}
    return _state_feedback("lqr", model, np.asarray(gain, dtype=float), sample_period, design)


# ---- the figure ------------------------------------------------------------------------------


def _bode(ax_mag, ax_phase, model: cl.Arrest, synthesis: Synthesis) -> None:
    """The realised loop's Bode plot up to the Nyquist frequency, crossover and margin marked."""
    from .figures import _label

    ts = synthesis.sample_period
    gains = {"kp": synthesis.kp, "ti": synthesis.ti, "td": synthesis.td, "tf": synthesis.tf}
    omega = np.logspace(0.0, math.log10(0.99 * math.pi / ts), 600)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        response = control.frequency_response(_loop(_plant(model, ts), gains, ts), omega)
    values = np.asarray(response.complex).ravel()
    ax_mag.semilogx(omega, 20.0 * np.log10(np.abs(values)), color="tab:red")
    ax_mag.axhline(0.0, color="grey", lw=0.6)
    ax_phase.semilogx(omega, np.degrees(np.unwrap(np.angle(values))), color="tab:red")
    ax_phase.axhline(-180.0, color="grey", lw=0.6)
    wc, pm = synthesis.design["crossover_rad_s"], synthesis.design["phase_margin_deg"]
    for ax in (ax_mag, ax_phase):
        ax.axvline(wc, color="tab:green", ls="--", lw=0.8, label=f"crossover {wc:g} rad/s")
    ax_phase.annotate(f"PM {pm:g} deg", (wc, pm - 180.0), textcoords="offset points",
                      xytext=(6, 6), fontsize=8, color="tab:green")
    ax_phase.plot([wc, wc], [-180.0, pm - 180.0], color="tab:green", lw=2.0)
    _label(ax_mag, "", "|L| (dB)", f"Loop (tuned {synthesis.design['form'].upper()}, sampled, "
           "one-sample delay)")
    _label(ax_phase, "frequency (rad/s)", "phase (deg)", "")


def _pole_map(ax, model: cl.Arrest, synthesis: Synthesis) -> None:
    """Open-loop, design and realised poles of the arrest (s-plane)."""
    from .figures import _label

    def plot(poles, marker, colour, label):
        p = np.asarray(poles, dtype=float).reshape(-1, 2)
        ax.scatter(p[:, 0], p[:, 1], marker=marker, color=colour, s=50, label=label,
                   facecolors="none" if marker == "o" else None, zorder=3)

    open_poles = np.linalg.eigvals(np.asarray(model.plant.A))
    plot([[p.real, p.imag] for p in open_poles], "x", "tab:blue", "open loop")
    plot(synthesis.design["design_poles_s"], "o", "tab:green", "design (no delay)")
    realised = [p for p in synthesis.realised_poles_s
                if abs(complex(*p)) < 3.0 * max(abs(complex(*q))
                                                for q in synthesis.design["design_poles_s"])]
    plot(realised, "+", "tab:red", "realised (one-sample delay)")
    ax.axvline(0.0, color="grey", lw=0.6)
    ax.axhline(0.0, color="grey", lw=0.6)
    _label(ax, "real (1/s)", "imaginary (rad/s)", f"Arrest poles ({synthesis.method})")


def figure(model: cl.Arrest, synthesis: Synthesis, runs: cl.Runs):
    """The design (loop Bode plot for pidtune, pole map for state feedback) beside the
    co-simulations: open loop, closed loop, closed loop without limits.

    Parameters
    ----------
    model : slingctl.closedloop.Arrest
        The arrest regime the design was made on.
    synthesis : Synthesis
        The design.
    runs : slingctl.closedloop.Runs
        Its co-simulations.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .figures import _figure

    fig = _figure((11.0, 5.0))
    grid = fig.add_gridspec(2, 2, width_ratios=(1, 1.3), height_ratios=(2, 1))
    if synthesis.method == "pidtune":
        _bode(fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0]), model, synthesis)
    else:
        _pole_map(fig.add_subplot(grid[:, 0]), model, synthesis)
    top = fig.add_subplot(grid[0, 1])
    bottom = fig.add_subplot(grid[1, 1], sharex=top)
    cl.plot_runs(top, bottom, ((runs.open_loop, "open loop (line held)", "tab:blue", "-"),
                               (runs.closed_loop, "closed loop, the spider's limits",
                                "tab:red", "-"),
                               (runs.unlimited, "closed loop, no limits", "tab:red", "--")),
                 runs.body_length)
    return fig
