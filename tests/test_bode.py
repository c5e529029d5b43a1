"""Tests of slingctl.frequency, slingctl.sinetest and `slingctl bode`: the linear frequency
response against the nonlinear FMU driven by sinusoids, resonance and bandwidth against the
second-order formulas, loop margins against a hand-solved crossover, bad input."""

import json
import math

import control
import numpy as np
import pytest
from matplotlib.image import imread

from slingctl.cli import main
from slingctl.errors import SlingctlError
from slingctl.frequency import loop_margins, pair_response, parse_controller, pid
from slingctl.iomodel import linearise_io
from slingctl.linearise import linearise
from slingctl.sinetest import measure, preloaded_point

SIM1 = {}  # the sim1 preset sets nothing: the FMU's defaults
PRELOAD = 2e-4  # N: lifts the spider about 4.3 mm above the rest point, every line taut
GAIN_TOL = 0.03
PHASE_TOL_DEG = 3.0
#: Frequencies around the resonance, as multiples of the linear model's peak frequency.
MULTIPLES = (0.6, 0.85, 0.95, 1.0, 1.05, 1.2, 1.6)


@pytest.fixture(scope="module")
def preloaded(fmu_paths):
    return preloaded_point({}, PRELOAD, fmu=fmu_paths[2])


@pytest.fixture(scope="module")
def sim1_models(fmu_paths):
    return {m.name: m for m in linearise_io(preset="sim1", fmu=fmu_paths[2])}


@pytest.mark.parametrize("input_name, amplitude", [("input.force.y", 0.01 * PRELOAD),
                                                   ("input.tensionRestLengthChange", 4e-5)])
def test_linear_model_matches_the_sinusoidally_driven_fmu(fmu_paths, preloaded, input_name,
                                                          amplitude):
    """At the pre-loaded taut equilibrium, the steady response of the nonlinear co-simulation
    to a small sinusoid has the linear model's gain within 3 % and phase within 3 deg at seven
    frequencies from 0.6 to 1.6 times the resonance, and no line goes slack."""
    values, state = preloaded
    from slingctl.iomodel import io_model_at
    model = io_model_at(state, values, fmu=fmu_paths[2])
    peak = pair_response(model, input_name, "position.y").peak_frequency
    assert 150.0 < peak < 200.0
    points = measure(values, state, input_name, "position.y", [m * peak for m in MULTIPLES],
                     amplitude, fmu=fmu_paths[2])
    assert len(points) == len(MULTIPLES)
    for p in points:
        assert p.always_taut
        assert abs(p.gain_error) < GAIN_TOL, p
        assert abs(p.phase_error_deg) < PHASE_TOL_DEG, p
    # the phase sweeps through -90 deg at resonance: the points do straddle it
    phases = [p.phase_deg for p in points]
    assert phases[0] > -60.0 and phases[-1] < -140.0


def test_preload_holds_every_line_taut(fmu_paths, preloaded):
    values, state = preloaded
    assert values["input.force.y"] == PRELOAD and values["release.x0"] == 0.0
    assert 4e-3 < state[2] < 4.5e-3  # about F / Kt, Kt = 0.0458 N/m, less the radials' share
    from slingctl.iomodel import io_model_at
    model = io_model_at(state, values, fmu=fmu_paths[2])
    assert model.regime == "arrest: radials taut, tension taut"


def test_resonance_and_bandwidth_follow_the_second_order_formulas(sim1_models, fmu_paths):
    """Above the rest point on the axis the y-channel is a second-order system with the
    y-mode's wn and zeta: DC gain 1/(m wn^2), peak at wn sqrt(1 - 2 zeta^2) with height
    1/(2 zeta sqrt(1 - zeta^2)) times DC, and the -3 dB bandwidth formula."""
    point = {p.name: p for p in linearise(preset="sim1", fmu=fmu_paths[2])}["above rest"]
    wn, zeta = point.mode("y").wn, point.mode("y").zeta
    r = pair_response(sim1_models["above rest"], "input.force.y", "position.y")
    assert r.dc_gain == pytest.approx(1.0 / (1.6e-6 * wn**2), rel=1e-9)
    assert r.peak_frequency == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2), rel=1e-6)
    assert r.resonance_ratio == pytest.approx(1 / (2 * zeta * math.sqrt(1 - zeta**2)), rel=1e-9)
    # |G| = DC r at the bandwidth, r = 10^(-3/20) (-3 dB): (1 - u^2)^2 + (2 zeta u)^2 = 1/r^2
    r2 = 10 ** (-3 / 10)
    bandwidth = wn * math.sqrt(1 - 2 * zeta**2 + math.sqrt((1 - 2 * zeta**2) ** 2 + 1 / r2 - 1))
    assert r.bandwidth == pytest.approx(bandwidth, rel=1e-9)
    w = r.omega
    np.testing.assert_allclose(r.phase_deg, np.degrees(np.arctan2(-2 * zeta * wn * w,
                                                                  wn**2 - w**2)), atol=1e-8)


def test_bandwidth_is_python_controls_minus_3_db(sim1_models, fmu_paths):
    """Issue 25 item 4: the 1/sqrt(2) point (253.46 rad/s above rest) is not python-control's
    or MATLAB's -3 dB bandwidth (253.36). Every pair with a finite nonzero DC gain at every
    operating point has control.bandwidth's value, computed on the finite-difference Jacobian."""
    from slingctl.linearise import finite_difference_jacobian
    compared = 0
    for model in sim1_models.values():
        A = finite_difference_jacobian(fmu_paths[2], SIM1, model.state)
        for i, name in enumerate(model.inputs):
            for o, output in enumerate(model.outputs):
                r = pair_response(model, name, output)
                if not (math.isfinite(r.dc_gain) and r.dc_gain != 0.0):
                    continue
                # python-control compares with the signed DC gain: give it a positive one
                sign = math.copysign(1.0, r.dc_gain)
                theirs = control.bandwidth(control.ss(A, sign * model.B[:, [i]], model.C[[o]],
                                                      sign * model.D[[o]][:, [i]]), dbdrop=-3)
                assert r.bandwidth == pytest.approx(float(theirs), rel=1e-5), (model.name, name)
                compared += 1
    assert compared >= 10
    above = pair_response(sim1_models["above rest"], "input.force.y", "position.y")
    assert above.bandwidth == pytest.approx(253.36, abs=0.01)


def test_a_pole_at_the_origin_within_the_tolerance_gives_infinite_dc_gain(sim1_models,
                                                                          fmu_paths):
    """Issue 25 item 4: below the rest point the README said there is no bandwidth where the
    DC gain is infinite; the tool reported 9.29e5 m/N and 0.0089 rad/s. The finite-difference
    Jacobian's slow pole there lies within AXIS_TOLERANCE of the largest pole magnitude of the
    origin, so the DC gain is infinite and there is no bandwidth."""
    from slingctl.linearise import finite_difference_jacobian
    from slingctl.stability import AXIS_TOLERANCE
    model = sim1_models["below rest"]
    poles = np.linalg.eigvals(finite_difference_jacobian(fmu_paths[2], SIM1, model.state))
    slow = poles[np.argmin(np.abs(poles))]
    assert abs(slow) <= AXIS_TOLERANCE * np.abs(poles).max()
    below = pair_response(model, "input.force.y", "position.y")
    assert math.isinf(below.dc_gain) and math.isnan(below.bandwidth)
    assert "pole at the origin" in below.note


def test_channels_the_input_cannot_reach(sim1_models):
    """While the tension line is slack, reeling it does nothing."""
    slack = pair_response(sim1_models["release"], "input.tensionRestLengthChange", "position.y")
    assert slack.dc_gain == 0.0 and math.isnan(slack.peak_gain) and "does not act" in slack.note


def test_margins_of_a_proportional_loop_solved_by_hand(sim1_models):
    """Above rest, G = b / (s^2 + 2 zeta wn s + wn^2) from the rest-length change to y; with
    K = kp, |L| = 1 where (wn^2 - w^2)^2 + (2 zeta wn w)^2 = (kp b)^2: the phase margin is
    180 deg + arg L there, the gain margin infinite (the phase never reaches -180 deg), and
    the closed-loop poles solve s^2 + 2 zeta wn s + wn^2 + kp b = 0."""
    model = sim1_models["above rest"]
    A, b = model.A, model.B[3, 2]
    k, c = -A[3, 2], -A[3, 3]  # wn^2 and 2 zeta wn of the y-channel
    kp = 1.5
    w2 = np.roots([1.0, c**2 - 2 * k, k**2 - (kp * b) ** 2])
    wgc = math.sqrt(max(w2.real))
    phase = math.degrees(math.atan2(-c * wgc, k - wgc**2))
    margins = loop_margins(model, pid(kp))
    assert margins.gain_crossover == pytest.approx(wgc, rel=1e-6)
    assert margins.phase_margin == pytest.approx(180.0 + phase, abs=1e-4)
    assert math.isinf(margins.gain_margin)
    expected = np.roots([1.0, c, k + kp * b])
    for pole in expected:
        assert np.min(np.abs(margins.closed_loop_poles - pole)) < 1e-6 * abs(pole)


def test_a_pid_with_filter_has_finite_gain_margin_and_the_slack_loop_is_open(sim1_models):
    gains, controller = parse_controller("kp=0.5,ki=200,kd=2e-3,tf=2e-3")
    assert gains == {"kp": 0.5, "ki": 200.0, "kd": 2e-3, "tf": 2e-3}
    above = loop_margins(sim1_models["above rest"], controller)
    assert math.isfinite(above.phase_margin) and 0 < above.phase_margin < 180
    release = loop_margins(sim1_models["release"], controller)
    assert "slack" in release.note and math.isinf(release.phase_margin)
    # the reference formulation's anti-damped x-mode stays in the loop's closed-loop poles
    assert not release.stable and "anti-damped" in release.note


@pytest.mark.parametrize("text", ["kp=1,kq=2", "kp=1,kp=2", "kp=x", "kd=1", "tf=-1"])
def test_bad_controllers_raise(text):
    with pytest.raises(SlingctlError):
        parse_controller(text)


def test_bode_json_and_plot(fmu_paths, capsys, tmp_path):
    plot = tmp_path / "bode.png"
    assert main(["bode", "--fmu", str(fmu_paths[2]), "--json", "--output", "position.y",
                 "--preload", str(PRELOAD), "--point", "above rest", "--point", "pre-loaded",
                 "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {r["point"] for r in out["responses"]} == {"above rest", "pre-loaded"}
    assert len(out["responses"]) == 2 * 3
    assert {m["point"] for m in out["margins"]} == {"above rest", "pre-loaded"}
    verdicts = {m["point"]: m["stability"] for m in out["margins"]}
    # the snapshot's x-mode (-0.0133 +- 204j) is within the axis tolerance: marginal
    assert verdicts == {"above rest": "marginally stable", "pre-loaded": "stable"}
    kinds = {p["name"]: p["kind"] for p in out["points"]}
    assert kinds == {"above rest": "snapshot", "pre-loaded": "equilibrium"}
    image = imread(plot)
    assert image.shape[0] > 300 and image.shape[1] > 500


@pytest.mark.parametrize("argv, message", [
    (["--input", "input.force.z"], "unknown input input.force.z"),
    (["--output", "position.q"], "unknown output position.q"),
    (["--controller", "kp=1,gain=3"], "controller terms are"),
    (["--point", "nowhere"], "unknown operating point 'nowhere'"),
    (["--preload", "-1"], "pre-load force must be a positive"),
    (["--plot", "bode.txt"], "a figure is written as"),
    (["--trim", "input.force.z=1"], "unknown parameter 'input.force.z'"),
    (["--trim", "release.y0=1mm"], "unknown input 'release.y0' for a trim"),
    (["--trim", "input.force.y=-5"], "no equilibrium within 1 m"),
    (["--sine", "1e-6"], "--sine drives the FMU at an equilibrium"),
    (["--trim", "input.force.y=2e-4", "--sine=-1e-6"], "--sine takes positive numbers"),
])
def test_bode_bad_input_is_one_line_exit_2_and_writes_nothing(fmu_paths, capsys, tmp_path,
                                                              monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    extra = [] if "--plot" in argv else ["--plot", str(tmp_path / "bode.png")]
    assert main(["bode", "--fmu", str(fmu_paths[2])] + argv + extra) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = [line for line in captured.err.strip().splitlines()
             if not line.endswith(" ...")]                     # progress lines before the work
    assert len(lines) == 1 and lines[0].startswith("slingctl bode: error: ")
    assert message in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_an_undamped_closed_loop_is_marginally_stable_not_stable(sim1_models, fmu_paths):
    """Issue 25 item 2: with K = 1 at the rest point the closed loop has poles 0 +- 144.29j
    (the reference formulation's x-mode, undamped there) and `bode` said "stable: yes". The
    closed-loop state matrix A - kp B C, built here from the finite-difference Jacobian, has
    poles within the stated tolerance of the imaginary axis and none right of it: marginally
    stable. Python-control's own feedback of the same plant agrees."""
    from slingctl.linearise import finite_difference_jacobian
    from slingctl.stability import AXIS_TOLERANCE
    model = sim1_models["equilibrium"]
    i, o = model.inputs.index("input.tensionRestLengthChange"), model.outputs.index("position.y")
    A = finite_difference_jacobian(fmu_paths[2], SIM1, model.state)
    closed = np.linalg.eigvals(A - 1.0 * model.B[:, [i]] @ model.C[[o]])
    tolerance = AXIS_TOLERANCE * np.abs(closed).max()
    assert np.any(np.abs(closed.real) <= tolerance) and np.all(closed.real <= tolerance)
    assert np.min(np.abs(closed - 144.29j)) < 0.01
    margins = loop_margins(model, pid(kp=1.0))
    assert margins.stability.verdict == "marginally stable" and not margins.stable
    assert "marginally stable" in margins.stability.describe()
    theirs = control.poles(control.feedback(control.ss(A, model.B[:, [i]], model.C[[o]], 0), 1))
    for pole in margins.closed_loop_poles:
        assert np.min(np.abs(theirs - pole)) < 1e-4 * max(abs(pole), 1.0)


def test_bode_never_calls_a_marginal_loop_stable(fmu_paths, capsys):
    """The same in the command's text: no 'stable' verdict for the rest point's sides."""
    assert main(["bode", "--fmu", str(fmu_paths[2]), "--point", "equilibrium", "--output",
                 "position.y", "--input", "input.tensionRestLengthChange"]) == 0
    text = capsys.readouterr().out
    rows = text[text.index("\nloop "):].strip().splitlines()[2:]
    assert len(rows) == 2 and all("  marginally stable (" in row for row in rows), rows
    assert not any("  stable (" in row for row in rows)


def test_the_rest_point_is_reported_as_its_sides_and_the_fmu_follows_one(fmu_paths, capsys):
    """Issue 25 item 1: `bode --point equilibrium` reported 43.65 m/N from the mean of the two
    one-sided Jacobians, a model of no real web. The FMU released at the rest point and driven
    by a 1 uN sinusoid at 60 rad/s settles just below it and answers like the y < 0 side
    (108 m/N, -128 deg); the command reports each side with where it applies, and the side the
    FMU settles on has the FMU's gain within 2 % and phase within 2 deg."""
    from slingctl import parameters as params
    from slingctl.simulator import Simulator
    from slingctl.sinetest import sine_response
    assert main(["bode", "--fmu", str(fmu_paths[2]), "--json", "--point", "equilibrium",
                 "--output", "position.y", "--input", "input.force.y"]) == 0
    out = json.loads(capsys.readouterr().out)
    sides = {p["name"]: p for p in out["points"]}
    assert set(sides) == {"equilibrium, y > 0", "equilibrium, y < 0"}
    assert all(p["kind"] == "one-sided" and "holds while the motion stays at" in p["note"]
               for p in sides.values())
    values = {**params.resolve(fmu_paths[2], "sim1"), "release.x0": 0.0, "release.y0": 0.0,
              "release.time": 0.0}
    with Simulator(fmu_paths[2]) as sim:
        run = sine_response(sim, values, "input.force.y", "position.y", 60.0, 1e-6, 0.15)
    side = "equilibrium, y < 0" if run.mean_output < 0.0 else "equilibrium, y > 0"
    assert side == "equilibrium, y < 0"
    from slingctl.iomodel import linearise_io, one_sided_models
    mean = {m.name: m for m in linearise_io(preset="sim1", fmu=fmu_paths[2],
                                            inputs=("input.force.y",),
                                            outputs=("position.y",))}["equilibrium"]
    models = {m.name: m for m in one_sided_models(mean, params.resolve(fmu_paths[2], "sim1"),
                                                  fmu=fmu_paths[2])}
    g = complex(np.asarray(models[side].system(60j)).reshape(-1)[0])
    assert abs(run.response) == pytest.approx(abs(g), rel=0.02)
    assert math.degrees(np.angle(run.response)) == pytest.approx(math.degrees(np.angle(g)),
                                                                  abs=2.0)
    assert abs(run.response) == pytest.approx(108.0, rel=0.02)
    averaged = complex(np.asarray(mean.system(60j)).reshape(-1)[0])
    assert abs(abs(averaged) / abs(run.response) - 1.0) > 0.4   # the mean is neither side


def test_sine_test_per_amplitude_at_a_trim_point(fmu_paths, capsys):
    """Issue 25 item 5: how the arrest's gain changes with amplitude. At the equilibrium under
    0.2 mN the smallest sinusoid gives the linear model's gain (3 %); one large enough to let a
    line go slack gives a different gain, and says a line went slack."""
    assert main(["bode", "--fmu", str(fmu_paths[2]), "--json", "--trim", "input.force.y=0.2mN",
                 "--point", "trim input.force.y=0.0002", "--input", "input.force.y", "--output",
                 "position.y", "--sine", "2e-6", "--sine", "4e-4"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [p["kind"] for p in out["points"]] == ["equilibrium"]
    small, large = out["sine_tests"]
    assert (small["amplitude"], large["amplitude"]) == (2e-6, 4e-4)
    assert small["always_taut"] and abs(small["gain_error"]) < GAIN_TOL
    assert not large["always_taut"] and abs(large["gain_error"]) > 0.1
    response = out["responses"][0]
    assert small["omega"] == pytest.approx(response["peak_frequency"], rel=1e-12)
