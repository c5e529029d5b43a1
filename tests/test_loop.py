"""Loop analysis of the tension-line loop (`slingctl loop`, slingctl.loopanalysis) and the
sampled PID of `bode --controller ... ts=`:

- every number against python-control on matrices computed here from central differences of
  the FMU through fmpy (tests/fd_plant.py), for random continuous PIDs (hypothesis) at an
  on-axis snapshot, a trim point and an off-axis arrest point: margins, delay margin, disk
  margin, Ms, Mt, the Nyquist count against the closed loop's poles;
- the sampled PID's loop against its own transcription of pid.c here (frequency response of
  the difference equations, zero-order hold, one-sample delay), and against the nonlinear
  co-simulation (web FMU + controller FMU) at the pre-loaded equilibrium: the linear closed
  loop's response, and the gain margin (0.85 x decays, 1.15 x grows);
- the command: --help, --json with units, the four figures, one-line errors with nothing
  written.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from fd_plant import FdWeb
from slingctl import closedloop as cl
from slingctl import parameters as params
from slingctl.cli import main
from slingctl.frequency import SAMPLED_MEASURED, SampledPID, loop_margins, parse_controller, pid
from slingctl.iomodel import io_model_at, linearise_io
from slingctl.loopanalysis import analyse_loop
from slingctl.master import run_system
from slingctl.sinetest import preloaded_point

LINE = "input.tensionRestLengthChange"
PRELOAD = 2e-4
#: README's sampled PID (slingctl closedloop's design) and the sample period.
KP, TD, TF, TS = 0.2, 77.7e-3, 5e-4, 5e-4
#: Dense grid of the independent checks, rad/s.
DENSE = np.logspace(0.0, 5.5, 40001)


@pytest.fixture(scope="module")
def sim1(fmu_paths):
    return params.resolve(fmu_paths[2], "sim1")


@pytest.fixture(scope="module")
def points(fmu_paths, sim1, tmp_path_factory):
    """name -> (slingctl's IOModel, FD A, FD b, on the launch axis) at three taut points."""
    models = {m.name: (m, sim1) for m in linearise_io(sim1, fmu=fmu_paths[2], inputs=(LINE,),
                                                      outputs=SAMPLED_MEASURED)}
    values, state = preloaded_point(sim1, PRELOAD, fmu=fmu_paths[2])
    models["pre-loaded"] = (io_model_at(state, values, fmu=fmu_paths[2], inputs=(LINE,),
                                        outputs=SAMPLED_MEASURED, name="pre-loaded"), values)
    found = {}
    for name in ("above rest", "pre-loaded", "arrest, radials taut"):
        model, values = models[name]
        web = FdWeb(fmu_paths[2], values, tmp_path_factory.mktemp("fd"))
        A, b = web.plant(model.state)
        web.close()
        found[name] = (model, A, b, model.state[0] == 0.0)
    return found


def independent_plant(A, b, on_axis: bool, outputs=(2,)) -> control.StateSpace:
    """The plant from the line: on the launch axis the y-block of the FD matrices (the line
    pulls along y only there), off it the whole FD model."""
    keep = [2, 3] if on_axis else [0, 1, 2, 3]
    C = np.eye(4)[list(outputs)][:, keep]
    return control.ss(A[np.ix_(keep, keep)], b[keep, None], C, np.zeros((len(outputs), 1)))


def _close(a, b, rel):
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * abs(b)


controllers = st.fixed_dictionaries({
    "kp": st.floats(0.05, 5.0), "ki": st.sampled_from([0.0, 5.0, 40.0]),
    "kd": st.floats(0.0, 0.05), "tf": st.floats(2e-4, 2e-3)})


@settings(max_examples=12, deadline=None, database=None, phases=[Phase.explicit, Phase.reuse, Phase.generate],
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(gains=controllers, name=st.sampled_from(["above rest", "pre-loaded",
                                                  "arrest, radials taut"]))
def test_loop_numbers_are_python_controls_on_fd_matrices(points, gains, name):
    model, A, b, on_axis = points[name]
    K = pid(**gains)
    ours = analyse_loop(model, K)
    L = control.series(independent_plant(A, b, on_axis), control.ss(K))
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(L)
    closed = np.linalg.eigvals(control.feedback(L, 1).A)
    assert ours.closed_loop_unstable == int(np.sum(closed.real > 0)), "Z = N + P"
    if ours.closed_loop_unstable:
        return
    # the gain margin: where k L's closed loop turns unstable (python-control's own gm here
    # also lists the asymptotic "crossing" of a relative-degree-2 loop near 1e9 rad/s)
    gain = ours.margins.gain_margin
    for k, stable in (((0.99 * gain, True), (1.01 * gain, False)) if math.isfinite(gain)
                      else ((10.0, True), (1e3, True))):
        poles = np.linalg.eigvals(control.feedback(k * L, 1).A)
        assert bool(np.all(poles.real < 0)) == stable, (k, gain)
    assert ours.margins.phase_margin == pytest.approx(pm, abs=1e-3)
    _, pms, _, _, wgcs, _ = control.stability_margins(L, returnall=True)
    if not np.isfinite(wgc):    # |L| < 1 everywhere: no crossover, no delay limit
        assert math.isnan(ours.margins.gain_crossover) and ours.delay_margin == math.inf
        return
    assert ours.margins.gain_crossover == pytest.approx(wgc, rel=1e-5)
    assert ours.delay_margin == pytest.approx(min(math.radians(p % 360.0) / w for p, w in
                                                  zip(pms, wgcs)), rel=1e-4)
    assert ours.ms == pytest.approx(1.0 / sm, rel=1e-4)
    values = L(1j * DENSE).reshape(-1)
    T = np.abs(values / (1 + values))
    assert ours.mt == pytest.approx(max(T.max(), abs(control.dcgain(L) / (1 + control.dcgain(L)))
                                        if np.isfinite(control.dcgain(L)) else 1.0), rel=1e-3)
    alpha = np.min(1.0 / np.abs(1.0 / (1.0 + values) - 0.5))     # balanced disk, skew 0
    assert ours.disk_margin == pytest.approx(alpha, rel=2e-3)


def test_delay_margin_at_k_1_above_rest(points):
    """Issue 27's number: PM/wc = 2.834 ms at K = 1 on the "above rest" snapshot."""
    model, A, b, on_axis = points["above rest"]
    assert analyse_loop(model, pid(kp=1.0)).delay_margin == pytest.approx(2.834e-3, abs=1e-6)


def _sampled_loop_response(A, b, on_axis, omega, kp, ti, td, tf, ts):
    """L(e^{j omega Ts}) of pid.c's difference equations on the ZOH plant, one sample late."""
    plant = control.c2d(independent_plant(A, b, on_axis, outputs=(2, 3)), ts, "zoh")
    z = np.exp(1j * omega * ts)
    P = np.asarray(plant(z)).reshape(2, -1)          # (y, vy) per unit line
    a = math.exp(-ts / tf) if tf > 0 else 0.0
    integral = kp * ts / ti / (1.0 - 1.0 / z) if ti > 0 else 0.0
    # u = -(kp + integral) y - (1 - a) kp td / (1 - a/z) vy; L = -u/line, one sample late
    return ((kp + integral) * P[0] + (1.0 - a) * kp * td / (1.0 - a / z) * P[1]) / z


@pytest.mark.parametrize("ti", [0.0, 0.05])
@pytest.mark.parametrize("name", ["above rest", "pre-loaded"])
def test_sampled_pid_loop_is_pid_c_with_hold_and_delay(points, name, ti):
    model, A, b, on_axis = points[name]
    controller = SampledPID(KP, ti, TD, TF, TS)
    ours = analyse_loop(model, controller)
    omega = np.logspace(0.0, math.log10(0.999 * math.pi / TS), 40001)
    values = _sampled_loop_response(A, b, on_axis, omega, KP, ti, TD, TF, TS)
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(control.frd(values, omega))
    assert ours.margins.gain_margin == pytest.approx(gm, rel=1e-3)
    assert ours.margins.phase_margin == pytest.approx(pm, abs=0.02)
    assert ours.delay_margin == pytest.approx(math.radians(pm) / wgc, rel=1e-3)
    assert ours.ms == pytest.approx(np.abs(1 / (1 + values)).max(), rel=1e-3)
    assert ours.disk_margin == pytest.approx(np.min(1 / np.abs(1 / (1 + values) - 0.5)),
                                             rel=2e-3)
    assert ours.locus_crossings[0] == pytest.approx(gm, rel=1e-3)


def test_sampled_pid_margins_are_closedloops_design_margins(points, sim1):
    """The README's design: 13.2 dB and 70 deg, as `slingctl closedloop` reports them."""
    model = points["above rest"][0]
    gm_db, pm = cl.margins(cl.arrest(sim1), KP, TD, TF, TS)
    m = loop_margins(model, parse_controller("kp=0.2,td=77.7ms,tf=0.5ms,ts=0.5ms")[1])
    assert m.gain_margin_db == pytest.approx(gm_db, rel=1e-9)
    assert m.phase_margin == pytest.approx(pm, rel=1e-9)


def _cosimulate(fmu_paths, values, y_eq, kp, offset=2e-5, stop=0.2):
    web = {**values, "release.y0": y_eq + offset}
    controller = cl.unsaturated({"controller.kp": kp, "controller.td": TD, "controller.tf": TF,
                                 "controller.samplePeriod": TS, "controller.setpoint": y_eq})
    result = run_system(cl.system(web, controller, stop_time=stop), TS,
                        record={"web": ["position.y"], "controller": ["output"]})
    return result.time, result["web.position.y"] - y_eq


def _linear_closed_loop(A, b, kp, n, offset=2e-5):
    """pid.c's law on the ZOH y-plant, its output applied one sample late, from y0 = offset."""
    plant = control.c2d(control.ss(A[2:, 2:], b[2:, None], np.eye(2), 0), TS, "zoh")
    phi, gamma = np.asarray(plant.A), np.asarray(plant.B).reshape(-1)
    a = math.exp(-TS / TF)
    x, d, held, ys = np.array([offset, 0.0]), 0.0, 0.0, []
    for _ in range(n):
        ys.append(x[0])
        d = a * d - (1 - a) * kp * TD * x[1]
        u = -kp * x[0] + d
        x, held = phi @ x + gamma * held, u
    return np.array(ys)


@pytest.fixture(scope="module")
def preload(fmu_paths, sim1, points):
    values, state = preloaded_point(sim1, PRELOAD, fmu=fmu_paths[2])
    return values, state[2]


def test_sampled_linear_closed_loop_is_the_nonlinear_co_simulation(fmu_paths, points, preload):
    """At the pre-loaded equilibrium, 20 um off it: the web FMU and the controller FMU in
    slingctl's master follow the sampled linear loop to 1 % of the offset."""
    values, y_eq = preload
    model, A, b, _ = points["pre-loaded"]
    t, y = _cosimulate(fmu_paths, values, y_eq, KP)
    linear = _linear_closed_loop(A, b, KP, len(y))
    assert np.abs(y - linear[:len(y)]).max() < 0.01 * 2e-5


@pytest.mark.parametrize("factor, grows", [(0.85, False), (1.15, True)])
def test_the_gain_margin_holds_on_the_nonlinear_web(fmu_paths, points, preload, factor, grows):
    """k = 0.85 x the gain margin decays, 1.15 x grows: in the co-simulation of both FMUs."""
    values, y_eq = preload
    gm = analyse_loop(points["pre-loaded"][0], SampledPID(KP, 0.0, TD, TF, TS)).locus_crossings[0]
    t, y = _cosimulate(fmu_paths, values, y_eq, factor * gm * KP, offset=2e-6, stop=0.1)
    early, late = np.abs(y[t < 0.02]).max(), np.abs(y[t > 0.08]).max()
    assert (late > early) == grows, (early, late)


def test_loop_command_json_figures(fmu_paths, capsys, tmp_path):
    figures = {name: tmp_path / f"{name}.png" for name in
               ("rlocus", "nyquist", "nichols", "sensitivity")}
    argv = ["loop", "--point", "above rest", "--point", "release", "--controller",
            "kp=0.2,td=77.7ms,tf=0.5ms,ts=0.5ms", "--json"]
    for name, path in figures.items():
        argv += [f"--{name}", str(path)]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["units"]["delay_margin"] == "s" and data["units"]["disk_gain_margin_db"] == "dB"
    by_point = {a["point"]: a for a in data["analyses"]}
    assert by_point["release"]["open"] and not by_point["above rest"]["open"]
    assert by_point["above rest"]["gain_margin_db"] == pytest.approx(13.23, abs=0.01)
    assert by_point["above rest"]["plane"] == "z"
    for path in figures.values():
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_loop_help(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["loop", "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for option in ("--rlocus", "--nyquist", "--nichols", "--sensitivity", "--json", "--gains"):
        assert option in out


@pytest.mark.parametrize("argv, says", [
    (["--gains", "5:1"], "--gains"),
    (["--controller", "kp=1,td=3"], "ts="),
    (["--controller", "kp=1,kd=3,ts=1ms"], "sampled"),
    (["--point", "nowhere"], "unknown operating point"),
    (["--point", "release"], "slack at every point"),
])
def test_loop_bad_input_is_one_line_exit_2_nothing_written(fmu_paths, capsys, tmp_path, argv,
                                                           says):
    figure = tmp_path / "n.png"
    assert main(["loop", *argv, "--nyquist", str(figure)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("slingctl loop: error: ") and says in err[-1]
    assert not figure.exists() and not list(tmp_path.iterdir())


def test_bode_takes_the_sampled_pid(fmu_paths, capsys):
    assert main(["bode", "--point", "above rest", "--output", "position.y", "--input", LINE,
                 "--controller", "kp=0.2,td=77.7ms,tf=0.5ms,ts=0.5ms", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["controller"] == {"kp": 0.2, "td": 0.0777, "tf": 0.0005, "ts": 0.0005}
    assert data["margins"][0]["gain_margin_db"] == pytest.approx(13.23, abs=0.01)


def _reads(value, text: str) -> None:
    """`value` printed to the digits of `text` is `text`."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    assert f"{value:.{decimals}f}" == text, (value, text)


def test_the_numbers_readme_and_docs_quote(points):
    """README "Loop analysis, sampled controllers, structure" and docs/linear-models.md."""
    above, pre = points["above rest"][0], points["pre-loaded"][0]
    k1 = analyse_loop(above, pid(kp=1.0))
    _reads(k1.margins.phase_margin, "36.9")
    _reads(k1.margins.gain_crossover, "227")
    _reads(k1.delay_margin * 1e3, "2.834")
    _reads(k1.disk_margin, "0.596")
    _reads(k1.ms, "1.98")
    continuous = analyse_loop(above, pid(kp=0.2, kd=1.554e-2, tf=5e-4))
    _reads(continuous.margins.phase_margin, "84.8")
    _reads(continuous.delay_margin * 1e3, "3.04")
    _reads(continuous.disk_margin, "1.51")
    _reads(continuous.disk_gain_margin_db, "17.0")
    _reads(continuous.disk_phase_margin, "73.9")
    _reads(continuous.ms, "1.13")
    sampled = analyse_loop(above, SampledPID(KP, 0.0, TD, TF, TS))
    _reads(sampled.margins.gain_margin_db, "13.2")
    _reads(sampled.margins.phase_margin, "69.6")
    _reads(sampled.delay_margin * 1e3, "2.49")
    _reads(sampled.ms, "1.42")
    _reads(sampled.locus_crossings[0], "4.59")
    at_preload = analyse_loop(pre, SampledPID(KP, 0.0, TD, TF, TS))
    _reads(at_preload.margins.gain_margin_db, "13.9")
    _reads(at_preload.locus_crossings[0], "4.93")
