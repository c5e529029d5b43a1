"""Structure of the regimes' models (slingctl.structure, `slingctl structure`):

- at random states on the launch axis the line reaches only the y-mode and position.y sees
  only it; off the axis the x-mode is reached too (hypothesis), checked on the eigenvectors of
  finite-difference matrices of the FMU through fmpy (tests/fd_plant.py);
- the minimal realisation is the y-block of those matrices on the axis and has the whole
  model's transfer function everywhere;
- the naive conversion of the whole model gives the spurious gain margin the minimal one has
  not; the invariant zeros are the x-mode, the transmission zeros none;
- step responses against python-control's step_info on the FD matrices and against the
  nonlinear FMU stepped at the pre-loaded equilibrium; each snapshot's linear prediction
  against expm of the FD matrices and against the nonlinear launch;
- the command: --help, --json with units, the figure, one-line errors.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from fd_plant import FdWeb
from slingctl import parameters as params
from slingctl.cli import main
from slingctl.frequency import loop_margins, pid
from slingctl.iomodel import io_model_at, linearise_io
from slingctl.linearise import linearise
from slingctl.simulator import Simulator
from slingctl.sinetest import preloaded_point
from slingctl.structure import (RANK_TOLERANCE, launch_predictions, minimal_realisation, modes,
                                pair_structure)

LINE = "input.tensionRestLengthChange"
INPUTS = ("input.force.x", "input.force.y", LINE)
OUTPUTS = ("position.x", "position.y", "velocity.y")


@pytest.fixture(scope="module")
def sim1(fmu_paths):
    return params.resolve(fmu_paths[2], "sim1")


@pytest.fixture(scope="module")
def fd_web(fmu_paths, sim1, tmp_path_factory):
    web = FdWeb(fmu_paths[2], sim1, tmp_path_factory.mktemp("fd"))
    yield web
    web.close()


def _x_mode_measure(A, b):
    """|w^H b| / (|w| |b|) for the left eigenvector w of the mode moving most along x."""
    values, left = np.linalg.eig(A.T)
    shares = [abs(v[0]) ** 2 / (abs(v[0]) ** 2 + abs(v[2]) ** 2)
              for v in np.linalg.eig(A)[1].T]
    right_values = np.linalg.eig(A)[0]
    x_pole = right_values[int(np.argmax(shares))]
    w = left[:, int(np.argmin(np.abs(values - x_pole)))]
    return abs(w.conj() @ b) / (np.linalg.norm(w) * np.linalg.norm(b))


@settings(max_examples=15, deadline=None, database=None, phases=[Phase.explicit, Phase.reuse, Phase.generate],
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(y=st.floats(2e-5, 4e-3), vy=st.floats(-1.0, 1.0),
       x=st.one_of(st.just(0.0), st.floats(2e-4, 1e-3), st.floats(-1e-3, -2e-4)),
       omega=st.floats(1.0, 1e4))
def test_the_line_reaches_the_x_mode_only_off_the_axis(fmu_paths, sim1, fd_web, y, vy, x,
                                                       omega):
    state = np.array([x, 0.0, y, vy])
    model = io_model_at(state, sim1, fmu=fmu_paths[2], inputs=INPUTS, outputs=OUTPUTS)
    A, b = fd_web.plant(state)
    found = {m.axis: m for m in modes(model)}
    minimal = minimal_realisation(model, [LINE], ["position.y"])
    if x == 0.0:
        assert not found["x"].controllable(LINE) and not found["x"].observable("position.y")
        assert found["x"].controllable("input.force.x")
        assert found["y"].controllable(LINE) and found["y"].observable("position.y")
        assert _x_mode_measure(A, b) < 1e-9
        assert minimal.states == ("position.y", "velocity.y")
        np.testing.assert_allclose(minimal.system.A, A[2:, 2:], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(np.asarray(minimal.system.B).ravel(), b[2:], rtol=1e-6)
    else:
        assert found["x"].controllable(LINE) and found["x"].observable("position.y")
        assert _x_mode_measure(A, b) > 1e3 * RANK_TOLERANCE
        assert minimal.order == 4
    # a realisation of the same transfer function: the whole model's, at any frequency
    whole = complex(model.pair(LINE, "position.y")(1j * omega))
    assert complex(minimal.system(1j * omega)) == pytest.approx(whole, rel=1e-9)


@pytest.fixture(scope="module")
def sim1_models(fmu_paths, sim1):
    return {m.name: m for m in linearise_io(sim1, fmu=fmu_paths[2], inputs=INPUTS,
                                            outputs=OUTPUTS)}


def test_the_naive_conversion_gives_a_gain_margin_the_loop_has_not(sim1_models, fd_web):
    """At the rest point (a switching point) control.tf of the whole 4-state model keeps a
    1e-14 s^3 numerator term and the x-mode: python-control finds a gain margin of 0.88
    (-1.07 dB) for K = 1. The minimal realisation (and the FD y-block) has none."""
    model = sim1_models["equilibrium"]
    naive = control.stability_margins(pid(kp=1.0) * control.tf(model.pair(LINE, "position.y")))
    assert f"{naive[0]:.2f}" == "0.88" and f"{20 * math.log10(naive[0]):.2f}" == "-1.07"
    A, b = fd_web.plant(model.state)
    y_block = control.ss(A[2:, 2:], b[2:, None], [[1.0, 0.0]], [[0.0]])
    assert not np.isfinite(control.stability_margins(y_block)[0])
    assert loop_margins(model, pid(kp=1.0)).gain_margin == math.inf


def test_zeros_of_the_line_to_height(sim1_models, fd_web):
    model = sim1_models["above rest"]
    pair = pair_structure(model, LINE, "position.y")
    assert pair.transmission_zeros.size == 0
    A, _ = fd_web.plant(model.state)
    x_mode = np.linalg.eigvals(A[:2, :2])
    np.testing.assert_allclose(np.sort_complex(pair.invariant_zeros), np.sort_complex(x_mode),
                               rtol=1e-6)
    assert pair_structure(sim1_models["release"], LINE, "position.y").invariant_zeros.size == 0


@pytest.fixture(scope="module")
def preload(fmu_paths, sim1, tmp_path_factory):
    values, state = preloaded_point(sim1, 2e-4, fmu=fmu_paths[2])
    model = io_model_at(state, values, fmu=fmu_paths[2], inputs=INPUTS, outputs=OUTPUTS,
                        name="pre-loaded")
    web = FdWeb(fmu_paths[2], values, tmp_path_factory.mktemp("fd"))
    A, b = web.plant(state)
    web.close()
    return values, state, model, A, b


def test_step_response_is_python_controls_and_the_fmus(fmu_paths, preload):
    """At the pre-loaded equilibrium: step_info against python-control on the FD y-block, and
    the nonlinear FMU with the line paid out by 1 um from there follows the unit-step response
    to 1 % of its final value."""
    values, state, model, A, b = preload
    pair = pair_structure(model, LINE, "position.y")
    y_block = control.ss(A[2:, 2:], b[2:, None], [[1.0, 0.0]], [[0.0]])
    expected = control.step_info(y_block)
    for key in ("RiseTime", "SettlingTime", "Overshoot", "Peak", "SteadyStateValue"):
        assert pair.step[key] == pytest.approx(expected[key], rel=1e-4), key
    step = 1e-6
    with Simulator(fmu_paths[2]) as sim:
        launch = sim.launch({**values, LINE: step}, stop_time=0.1, output_interval=1e-4)
    linear = control.step_response(pair.minimal.system, launch.time).outputs.reshape(-1) * step
    moved = launch["position.y"] - state[2]
    assert np.abs(moved - linear).max() < 0.01 * pair.step["SteadyStateValue"] * step


@pytest.fixture(scope="module")
def sim1_launch(fmu_paths, sim1):
    with Simulator(fmu_paths[2]) as sim:
        trajectory = sim.launch(sim1, stop_time=0.2, output_interval=1e-4)
    return trajectory, linearise(sim1, trajectory, fmu=fmu_paths[2])


def test_launch_predictions_are_expm_of_the_fd_model_and_follow_the_launch(sim1_launch, fd_web):
    trajectory, points = sim1_launch
    predictions = {p.point: p for p in launch_predictions(points, trajectory)}
    assert "equilibrium" not in predictions        # a switching point: no launch passes it
    by_name = {p.name: p for p in points}
    for name in ("release", "above rest", "arrest, radial 2 slack"):
        p, point = predictions[name], by_name[name]
        A, _ = fd_web.plant(point.state)
        f = fd_web.derivatives(point.state)
        augmented = np.zeros((5, 5))
        augmented[:4, :4], augmented[:4, 4] = A, f
        tau = p.time[-1] - p.start
        expected = point.state[2] + (expm(augmented * tau) @ np.r_[np.zeros(4), 1.0])[2]
        assert p.position_y[-1] == pytest.approx(expected, abs=1e-6 * 12e-3)
    # the arrest's linear model from the rest point: the launch's peak within 5 % (the README
    # and docs/linear-models.md: 3.19 mm against 3.07 mm), the radial-2-slack one's to 0.01 mm
    arrest = predictions["above rest"]
    assert arrest.position_y.max() == pytest.approx(arrest.launch_y.max(), rel=0.05)
    assert f"{arrest.position_y.max() * 1e3:.2f}" == "3.19"
    assert f"{arrest.launch_y.max() * 1e3:.2f}" == "3.07"
    slack = predictions["arrest, radial 2 slack"]
    assert slack.position_y.max() == pytest.approx(slack.launch_y.max(), abs=1e-5)
    # the release's, for the first millisecond: within 1 % of the release distance
    release = predictions["release"]
    early = release.time < 1e-3
    assert np.abs(release.position_y - release.launch_y)[early].max() < 0.01 * 12e-3


def test_structure_command_json_and_figure(fmu_paths, capsys, tmp_path):
    figure = tmp_path / "structure.png"
    assert main(["structure", "--point", "above rest", "--point", "pre-loaded", "--preload",
                 "0.2mN", "--output", "position.y", "--plot", str(figure), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["units"]["poles"] == "1/s" and data["units"]["zeros"] == "1/s"
    points = {p["name"]: p for p in data["points"]}
    line = next(p for p in points["above rest"]["pairs"] if p["input"] == LINE)
    assert line["minimal"]["order"] == 2 and line["minimal"]["states"] == ["position.y",
                                                                           "velocity.y"]
    x_mode = next(m for m in points["above rest"]["modes"] if m["axis"] == "x")
    assert x_mode["controllable"][LINE] is False and x_mode["observable"]["position.y"] is False
    assert [p["point"] for p in data["launch_predictions"]] == ["above rest"]
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_structure_help(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["structure", "--help"])
    assert exit_.value.code == 0
    assert "--plot" in capsys.readouterr().out


@pytest.mark.parametrize("argv, says", [
    (["--horizon", "-1"], "--horizon"),
    (["--point", "nowhere"], "unknown operating point"),
    (["--output", "position.z"], "unknown output"),
])
def test_structure_bad_input_is_one_line_exit_2(fmu_paths, capsys, tmp_path, argv, says):
    figure = tmp_path / "s.png"
    assert main(["structure", *argv, "--plot", str(figure)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("slingctl structure: error: ") and says in err[-1]
    assert not list(tmp_path.iterdir())
