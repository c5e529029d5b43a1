"""Synthesis on the arrest (issue 27 item 4): PID loop shaping, pole placement, LQR.

Each design is checked against python-control on matrices computed here, not by slingctl:
the arrest's (A, B) by central differences of the web FMU's own derivatives (fmpy, Model
Exchange), discretised with a zero-order hold by a matrix exponential. The loop shaping is
checked by evaluating the loop by hand at ``z = exp(j wc Ts)``; the prediction of each design
against the linear arrest closed through the controller FMU itself; the nonlinear claims
against the co-simulation, and one against libcosim running the written SSP.
"""

from __future__ import annotations

import ctypes
import json
import math
import warnings

import control
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model
from hypothesis import given, settings, strategies as st
from scipy.linalg import expm, solve_discrete_are

from slingctl import closedloop as cl
from slingctl import synthesis as sy
from slingctl.cli import main
from slingctl.errors import SlingctlError
from slingctl.linearise import REST_OFFSET
from test_closedloop import own_linear_arrest_loop, run_libcosim, web_values  # noqa: F401

TS = cl.SAMPLE_PERIOD
LINE = "input.tensionRestLengthChange"


@pytest.fixture(scope="module")
def model(web_values):
    return cl.arrest(web_values)


def own_arrest_jacobian(fmu, values, state, line_step=1e-9, steps=(1e-9, 1e-7)):
    """(A, B) of (y, vy) from central differences of the FMU's derivatives at `state`
    (x, vx, y, vy), B for the line's rest-length change."""
    md = read_model_description(str(fmu))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    folder = extract(str(fmu))
    model = FMU2Model(guid=md.guid, unzipDirectory=folder,
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="fd")
    n = md.numberOfContinuousStates
    model.instantiate()
    try:
        model.setupExperiment(startTime=0.0)
        for name, value in values.items():
            model.setReal([vrs[name]], [float(value)])
        model.enterInitializationMode()
        model.exitInitializationMode()
        while model.newDiscreteStates()[0]:
            pass
        model.enterContinuousTimeMode()
        model.setTime(1e-3)   # after the release: the spider is free

        def derivative(s, line):
            model.setReal([vrs[LINE]], [line])
            model.setContinuousStates((ctypes.c_double * n)(*s, 0.0), n)
            out = (ctypes.c_double * n)()
            model.getDerivatives(out, n)
            return np.array(out[2:4])

        A = np.empty((2, 2))
        for j, h in zip((2, 3), steps):
            up, down = np.array(state, float), np.array(state, float)
            up[j] += h
            down[j] -= h
            A[:, j - 2] = (derivative(up, 0.0) - derivative(down, 0.0)) / (2 * h)
        B = (derivative(state, line_step) - derivative(state, -line_step)) / (2 * line_step)
        return A, B.reshape(2, 1)
    finally:
        model.terminate()
        model.freeInstance()


@pytest.fixture(scope="module")
def own(fmu_paths, web_values, model):
    """The arrest by own finite differences, and its ZOH discretisation at TS."""
    state = [0.0, 0.0, REST_OFFSET * model.release_distance, model.speed]
    A, B = own_arrest_jacobian(fmu_paths[2], web_values, state)
    M = expm(np.block([[A, B], [np.zeros((1, 3))]]) * TS)
    return {"A": A, "B": B, "phi": M[:2, :2], "gamma": M[:2, 2:]}


def test_the_arrest_plant_is_the_fmus_own_finite_differences(model, own):
    for mine, theirs in ((own["A"], model.plant.A), (own["B"], model.plant.B)):
        scale = np.abs(theirs).max(axis=1, keepdims=True)
        assert np.abs(mine - theirs).max() / scale.max() < 1e-5, (mine, theirs)


def own_loop_at(own, kp, td, tf, ti, omega):
    """The loop broken at the controller output (controller FMU law, ZOH plant, one sample of
    delay), evaluated by hand at z = exp(j omega Ts)."""
    z = np.exp(1j * omega * TS)
    p = np.linalg.solve(z * np.eye(2) - own["phi"], own["gamma"]).ravel()   # (y, vy) per u
    a = math.exp(-TS / tf) if tf > 0 else 0.0
    c_y = -kp - (kp * TS / ti * z / (z - 1) if ti > 0 else 0.0)
    c_v = -(1 - a) * kp * td * z / (z - a)
    return -(c_y * p[0] + c_v * p[1]) / z


@settings(max_examples=6, deadline=None)
@given(crossover=st.floats(250.0, 450.0), margin=st.floats(35.0, 65.0),
       form=st.sampled_from(["pd", "pid"]))
def test_pidtune_crosses_over_where_asked_with_the_margin_asked(model, own, crossover, margin,
                                                                form):
    s = sy.tune_pid(model, crossover, margin, form=form)
    L = own_loop_at(own, s.kp, s.td, s.tf, s.ti, crossover)
    assert abs(L) == pytest.approx(1.0, rel=1e-4)
    assert (math.degrees(np.angle(L)) + 180.0) == pytest.approx(margin, abs=0.02)
    if form == "pid":
        assert s.ti == pytest.approx(sy.PID_TI_PER_TD * s.td, rel=1e-12)
    else:
        assert s.ti == 0.0
    # python-control's margins of the loop built by hand from the same numbers
    loop = control.ss(*_own_loop_ss(own, s), TS)
    with warnings.catch_warnings():   # scipy's note on the loop's polynomial form
        warnings.simplefilter("ignore")
        gm, pm, _, _, wgc, _ = control.stability_margins(loop, method="frd")
    assert wgc == pytest.approx(crossover, rel=1e-3) and pm == pytest.approx(margin, abs=0.05)
    assert s.phase_margin_deg == pytest.approx(pm, abs=0.05)


def _own_loop_ss(own, s):
    """The loop as a state space built here: plant (phi, gamma), the controller FMU's filter
    and integral states, one sample of delay on the controller output."""
    a = math.exp(-TS / s.tf) if s.tf > 0 else 0.0
    g, gi = (1 - a) * s.kp * s.td, (s.kp * TS / s.ti if s.ti > 0 else 0.0)
    # states: plant (y, vy), filter D[k-1], integral I[k-1], delayed output; input: u
    A = np.zeros((5, 5))
    B = np.zeros((5, 1))
    A[:2, :2], B[:2, 0] = own["phi"], own["gamma"][:, 0]
    A[2, :2], A[2, 2] = [0.0, -g], a
    A[3, :2], A[3, 3] = [-gi, 0.0], 1.0 if s.ti > 0 else 0.0
    A[4, :2], A[4, 2], A[4, 3] = [-s.kp - gi, -g], a, 1.0 if s.ti > 0 else 0.0
    C = np.zeros((1, 5))
    C[0, 4] = -1.0   # negative feedback convention
    return A, B, C, np.zeros((1, 1))


@pytest.mark.parametrize("form, crossover, margin, words", [
    ("pd", 150.0, 45.0, "reaches phase margins from"),
    ("pi", 300.0, 60.0, "reaches phase margins from"),
    ("pd", 7000.0, 60.0, "Nyquist frequency")])
def test_pidtune_refuses_what_its_form_cannot_reach(model, form, crossover, margin, words):
    with pytest.raises(SlingctlError, match=words):
        sy.tune_pid(model, crossover, margin, form=form)


def _state_gain(s):
    return np.array([[s.kp, s.kp * s.td]])


def _realised_poles(own, K):
    """The state feedback with the master's one sample of delay: (y, vy, u held)."""
    A = np.block([[own["phi"], own["gamma"]], [-K, np.zeros((1, 1))]])
    z = np.linalg.eigvals(A)
    return np.sort_complex(np.log(z[np.abs(z) > 1e-12].astype(complex)) / TS)


@settings(max_examples=6, deadline=None)
@given(zeta=st.floats(0.4, 0.95), wn=st.floats(250.0, 600.0))
def test_place_puts_the_sampled_poles_where_asked(model, own, zeta, wn):
    s = sy.place_poles(model, sy.poles_from(zeta, wn))
    poles = np.array([complex(*p) for p in s.design["requested_poles_s"]])
    K_own = control.place(own["phi"], own["gamma"], np.exp(poles * TS))
    np.testing.assert_allclose(_state_gain(s), K_own, rtol=1e-4)
    z = np.linalg.eigvals(own["phi"] - own["gamma"] @ _state_gain(s))
    np.testing.assert_allclose(np.sort_complex(z), np.sort_complex(np.exp(poles * TS)),
                               atol=1e-5)
    assert s.tf == 0.0 and s.ti == 0.0
    realised = np.sort_complex(np.array([complex(*p) for p in s.realised_poles_s]))
    np.testing.assert_allclose(realised, _realised_poles(own, _state_gain(s)), rtol=1e-4)


def test_a_double_pole_is_placed_too(model, own):
    s = sy.place_poles(model, [-300.0, -300.0])
    z = np.linalg.eigvals(own["phi"] - own["gamma"] @ _state_gain(s))
    np.testing.assert_allclose(z, np.exp(-300.0 * TS), atol=1e-4)
    assert s.design["algorithm"] == "control.acker"


@settings(max_examples=5, deadline=None)
@given(max_y=st.floats(0.5e-3, 5e-3), max_vy=st.floats(0.1, 2.0),
       max_line=st.floats(1e-3, 1e-2))
def test_lqr_is_the_discrete_riccati_solution(model, own, max_y, max_vy, max_line):
    s = sy.lqr(model, max_y=max_y, max_vy=max_vy, max_line=max_line)
    Q, R = np.diag([max_y ** -2, max_vy ** -2]), np.array([[max_line ** -2]])
    phi, gamma = own["phi"], own["gamma"]
    P = solve_discrete_are(phi, gamma, Q, R)
    K_own = np.linalg.solve(R + gamma.T @ P @ gamma, gamma.T @ P @ phi)
    np.testing.assert_allclose(_state_gain(s), K_own, rtol=1e-4)
    np.testing.assert_allclose(_state_gain(s), control.dlqr(phi, gamma, Q, R)[0], rtol=1e-4)


def test_a_placement_the_delay_destabilises_is_refused(model, own):
    """Poles at 1500 rad/s are placed for the sampled plant, but with the master's one sample
    of delay the loop is unstable (own delayed closed loop: a pole outside the unit circle)."""
    poles = sy.poles_from(0.7, 1500.0)
    K = control.place(own["phi"], own["gamma"], np.exp(poles * TS))
    A = np.block([[own["phi"], own["gamma"]], [-K, np.zeros((1, 1))]])
    assert np.abs(np.linalg.eigvals(A)).max() > 1.0
    with pytest.raises(SlingctlError, match="is unstable once the controller runs as the FMU"):
        sy.place_poles(model, poles)


def test_a_state_feedback_the_fmu_cannot_run_is_refused(model):
    with pytest.raises(SlingctlError, match="td >= 0 only"):
        sy.place_poles(model, sy.poles_from(0.7, 169.0))


@pytest.mark.parametrize("method", ["pidtune-pid", "lqr"])
def test_the_prediction_is_the_linear_arrest_through_the_controller_fmu(model, tmp_path,
                                                                        method):
    """The linear column of each design equals the linear arrest closed through the
    controller FMU itself (limits removed), the PID's integral term included."""
    s = (sy.tune_pid(model, 300.0, 60.0, form="pid") if method == "pidtune-pid"
         else sy.lqr(model, max_y=1.75e-3, max_vy=model.speed, max_line=cl.TRAVEL))
    ys = own_linear_arrest_loop(model, cl.unsaturated(s.controller_parameters()), tmp_path)
    assert s.closed_loop.overshoot == pytest.approx(ys.max() / model.release_distance,
                                                    abs=1e-9)


def test_closedloop_predicts_the_integral_term_it_runs(fmu_paths, web_values, capsys, tmp_path):
    """`closedloop --controller-set controller.ti=...`: its linear column models the integral
    term the controller FMU runs (it left it out)."""
    gains = {"controller.kp": 0.6, "controller.td": 3e-3, "controller.tf": 5e-4,
             "controller.ti": 0.02}
    argv = ["closedloop", "--no-design", "--json", "--stop-time", "0.05",
            *(x for n, v in gains.items() for x in ("--controller-set", f"{n}={v}"))]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    model = cl.arrest(web_values)
    ys = own_linear_arrest_loop(model, cl.unsaturated({**out["controller"], **gains}), tmp_path)
    assert out["table"]["closed, linear"]["overshoot"] == pytest.approx(
        ys.max() / model.release_distance, abs=1e-9)


# ---- the command: the nonlinear web -------------------------------------------------------


def test_synth_lqr_on_the_nonlinear_web_and_in_libcosim(fmu_paths, model, capsys, tmp_path):
    """`slingctl synth lqr`: its gains are the library's, its SSP runs in libcosim to the
    achieved numbers it reports, and the claims it makes about the web hold: without limits
    the law damps the arrest (less overshoot than the open loop); with them the line sits at
    its limits."""
    ssp, png = tmp_path / "lqr.ssp", tmp_path / "lqr.png"
    assert main(["synth", "lqr", "--json", "--ssp", str(ssp), "--figure", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    s = sy.lqr(model, max_y=1.75e-3, max_vy=model.speed, max_line=cl.TRAVEL)
    assert out["synthesis"]["kp"] == pytest.approx(s.kp, rel=1e-12)
    assert out["controller"] == s.controller_parameters()
    table = out["table"]
    rows = run_libcosim(ssp)   # (y, x, output) after each step
    t = TS * np.arange(len(rows) + 1)
    y = np.r_[-model.release_distance, rows[:, 0]]
    line = np.r_[0.0, rows[:, 2]]
    theirs = cl.achieved(t, y, line, 1.75e-3, sample_period=TS,
                         limits=cl.Limits.of(s.controller_parameters()))
    assert theirs.overshoot == pytest.approx(table["closed, achieved"]["overshoot"], abs=1e-9)
    assert theirs.time_at_travel_limit == pytest.approx(
        table["closed, achieved"]["time_at_travel_limit"], abs=1e-12)
    assert table["closed, no limits"]["overshoot"] < table["open, achieved"]["overshoot"] - 0.1
    assert table["closed, achieved"]["time_at_rate_limit"] > 0.0
    assert out["synthesis"]["realised"][1].startswith("approximated")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, words", [
    (["place", "--poles", "zeta=0.7"], "--poles 'zeta=0.7'"),
    (["place", "--poles", "zeta=0.7,wn=169"], "td >= 0 only"),
    (["pidtune", "--crossover", "300", "--form", "pi"], "reaches phase margins from"),
    (["pidtune", "--crossover", "9000"], "Nyquist frequency"),
    (["lqr", "--require", "overshoot<10%"], "without --monte-carlo N"),
    (["lqr", "--monte-carlo", "2", "--require", "peak<1mm"], "not peak"),
    (["lqr", "--max-line", "0"], "positive largest value"),
    (["lqr", "--step", "2e-4", "--sample-period", "5e-4"], "is not a multiple")])
def test_synth_bad_input_is_one_line_exit_2_nothing_written(fmu_paths, capsys, tmp_path, argv,
                                                            words):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    writes = ["--ssp", str(out_dir / "x.ssp"), "--figure", str(out_dir / "x.png")]
    try:
        status = main(["synth", *argv, *writes])
    except SystemExit as exc:   # a usage error of the option's type
        status = exc.code
    assert status == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert lines[-1].startswith("slingctl synth") and ": error: " in lines[-1], captured.err
    assert words in lines[-1], captured.err
    assert all(line.startswith("slingctl synth") for line in lines)   # progress, then the error
    assert captured.out == "" and list(out_dir.iterdir()) == []
