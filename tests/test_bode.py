"""Tests of slingctl.frequency, slingctl.sinetest and `slingctl bode`: the linear frequency
response against the nonlinear FMU driven by sinusoids, resonance and bandwidth against the
second-order formulas, loop margins against a hand-solved crossover, bad input."""

import json
import math

import numpy as np
import pytest
from matplotlib.image import imread

from slingctl.cli import main
from slingctl.errors import SlingctlError
from slingctl.frequency import loop_margins, pair_response, parse_controller, pid
from slingctl.iomodel import linearise_io
from slingctl.linearise import linearise
from slingctl.sinetest import measure, preloaded_point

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
    bandwidth = wn * math.sqrt(1 - 2 * zeta**2 + math.sqrt(4 * zeta**4 - 4 * zeta**2 + 2))
    assert r.bandwidth == pytest.approx(bandwidth, rel=1e-9)
    w = r.omega
    np.testing.assert_allclose(r.phase_deg, np.degrees(np.arctan2(-2 * zeta * wn * w,
                                                                  wn**2 - w**2)), atol=1e-8)


def test_channels_the_input_cannot_reach(sim1_models):
    """While the tension line is slack, reeling it does nothing; below the rest point the
    y-stiffness nearly vanishes, so the DC gain of the force is enormous."""
    slack = pair_response(sim1_models["release"], "input.tensionRestLengthChange", "position.y")
    assert slack.dc_gain == 0.0 and math.isnan(slack.peak_gain) and "does not act" in slack.note
    below = pair_response(sim1_models["below rest"], "input.force.y", "position.y")
    assert below.dc_gain > 1e5 and below.peak_frequency == 0.0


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
    assert math.isinf(margins.gain_margin) and margins.stable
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
    assert all(m["stable"] for m in out["margins"])
    image = imread(plot)
    assert image.shape[0] > 300 and image.shape[1] > 500


@pytest.mark.parametrize("argv, message", [
    (["--input", "input.force.z"], "unknown input input.force.z"),
    (["--output", "position.q"], "unknown output position.q"),
    (["--controller", "kp=1,gain=3"], "controller terms are"),
    (["--point", "nowhere"], "unknown operating point nowhere"),
    (["--preload", "-1"], "pre-load force must be a positive"),
    (["--plot", "bode.txt"], "a figure is written as"),
])
def test_bode_bad_input_is_one_line_exit_2_and_writes_nothing(fmu_paths, capsys, tmp_path,
                                                              monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    extra = [] if "--plot" in argv else ["--plot", str(tmp_path / "bode.png")]
    assert main(["bode", "--fmu", str(fmu_paths[2])] + argv + extra) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("slingctl bode: error: ")
    assert message in lines[0]
    assert list(tmp_path.iterdir()) == []
