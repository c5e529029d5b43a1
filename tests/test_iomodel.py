"""Tests of slingctl.iomodel: B, C, D from the FMU's directional derivatives against central
differences in every regime, the physics they must carry, names, and `slingctl damping --json`."""

import json

import numpy as np
import pytest

import reference_model as rm
from slingctl.cli import main
from slingctl.errors import SlingctlError
from slingctl.iomodel import INPUTS, OUTPUTS, io_model_at, io_models, linearise_io
from slingctl.linearise import linearise
from slingctl.parameters import PRESETS
from test_linearise import FD_TOL, FORMULATIONS, REGIMES, _random_state

#: Outputs with analytic rows today: positions, a velocity, the accelerations, the power.
MANY_OUTPUTS = ("position.x", "position.y", "velocity.y", "acceleration.x", "acceleration.y",
                "power.dissipation")
MASS = 1.6e-6


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("regime", REGIMES)
def test_b_c_d_match_finite_differences_in_every_regime(fmu_paths, formulation, regime):
    """At random states of each regime every block of [[A, B], [C, D]] equals central
    differences of the FMU's derivatives and outputs to 1e-6 (row-wise, scaled)."""
    values = FORMULATIONS[formulation]
    rng = np.random.default_rng(sum(map(ord, formulation + regime)))
    state = _random_state(rm.parameters(values), regime, rng)
    model = io_model_at(state, values, fmu=fmu_paths[2], outputs=MANY_OUTPUTS)
    assert model.B.shape == (4, 3) and model.C.shape == (6, 4) and model.D.shape == (6, 3)
    for block in "ABCD":
        assert model.fd_max_rel_error[block] < FD_TOL, block


def test_matrices_carry_the_physics(fmu_paths):
    """B: a force enters the acceleration as 1/m; the rest-length input acts only while the
    tension line is taut. C/D of the accelerations are A's and B's velocity rows; positions
    are picked out of the state with no feedthrough."""
    models = {m.name: m for m in linearise_io(preset="sim1", fmu=fmu_paths[2],
                                               outputs=MANY_OUTPUTS)}
    for m in models.values():
        assert m.B[1, 0] == pytest.approx(1.0 / MASS, rel=1e-12)
        assert m.B[3, 1] == pytest.approx(1.0 / MASS, rel=1e-12)
        assert m.B[0].tolist() == [0.0] * 3 and m.B[2].tolist() == [0.0] * 3
        np.testing.assert_array_equal(m.C[:2], [[1, 0, 0, 0], [0, 0, 1, 0]])
        np.testing.assert_array_equal(m.D[:3], np.zeros((3, 3)))
        np.testing.assert_allclose(m.C[3:5], m.A[[1, 3]], rtol=1e-14)
        np.testing.assert_allclose(m.D[3:5], m.B[[1, 3]], rtol=1e-14)
        if m.name != "equilibrium":
            tension_taut = m.regime.endswith("tension taut")
            assert (abs(m.B[3, 2]) > 0.0) == tension_taut, m.name
    # above the rest point: paying out line (+) lets the spider rise, y'' = +Kt/m per metre
    above = models["above rest"]
    kt = 0.04581  # tension.stiffness of the reference (MODEL.md section 3), N/m
    assert above.B[3, 2] == pytest.approx(kt / MASS, rel=2e-3)
    # at the rest point the line's Heaviside term is 1/2: half of it
    assert models["equilibrium"].B[3, 2] == pytest.approx(0.5 * above.B[3, 2], rel=2e-3)


def test_models_follow_the_operating_points_of_linearise(fmu_paths):
    points = linearise(preset="sim2", fmu=fmu_paths[2])
    values = dict(PRESETS["sim2"])
    models = io_models(points, values, fmu=fmu_paths[2])
    assert [m.name for m in models] == [p.name for p in points]
    for p, m in zip(points, models):
        np.testing.assert_array_equal(m.A, p.A)
        np.testing.assert_array_equal(m.state, p.state)
        assert m.inputs == INPUTS and m.outputs == OUTPUTS
        assert m.system.ninputs == 3 and m.system.noutputs == 2
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(m.system.A)),
                                   np.sort_complex(p.poles), rtol=1e-12)


def test_a_preload_input_holds_at_its_value(fmu_paths):
    """An input in the values is the operating input: finite differences step around it,
    and it is restored afterwards (the same model twice)."""
    values = {"release.x0": 0.0, "input.force.y": 2e-3}
    state = np.array([0.0, 0.0, 4e-3, 0.0])
    first = io_model_at(state, values, fmu=fmu_paths[2])
    again = io_model_at(state, values, fmu=fmu_paths[2])
    np.testing.assert_array_equal(first.B, again.B)
    assert max(first.fd_max_rel_error.values()) < FD_TOL


def test_pair_picks_one_input_and_output(fmu_paths):
    model = io_model_at([0.0, 0.0, 1e-4, 0.0], {}, fmu=fmu_paths[2])
    siso = model.pair("input.tensionRestLengthChange", "position.y")
    assert (siso.ninputs, siso.noutputs) == (1, 1)
    assert siso.B[3, 0] == model.B[3, 2]
    with pytest.raises(SlingctlError, match="unknown output 'velocity.x'"):
        model.pair("input.force.x", "velocity.x")


@pytest.mark.parametrize("inputs, outputs, message", [
    (INPUTS, ("position.z",), "unknown output position.z"),
    (("input.torque",), OUTPUTS, "unknown input input.torque"),
    (INPUTS, ("position.y", "position.y"), "named twice"),
    (INPUTS, (), "at least one output"),
])
def test_bad_names_raise(fmu_paths, inputs, outputs, message):
    with pytest.raises(SlingctlError, match=message):
        io_model_at([0.0, 0.0, -1e-3, 0.0], {}, fmu=fmu_paths[2], inputs=inputs,
                    outputs=outputs)


def test_damping_json_carries_the_io_models(fmu_paths, capsys):
    assert main(["damping", "--fmu", str(fmu_paths[2]), "--json", "--output", "position.y",
                 "--output", "acceleration.y"]) == 0
    out = json.loads(capsys.readouterr().out)
    for point in out["operating_points"]:
        io = point["io"]
        assert io["name"] == point["name"] and io["A"] == point["A"]
        assert io["inputs"] == list(INPUTS) and io["outputs"] == ["position.y", "acceleration.y"]
        assert np.shape(io["B"]) == (4, 3) and np.shape(io["C"]) == (2, 4)
        assert np.shape(io["D"]) == (2, 3)
        assert max(io["fd_max_rel_error"].values()) < FD_TOL


def test_damping_unknown_output_is_one_line_exit_2(fmu_paths, capsys):
    assert main(["damping", "--fmu", str(fmu_paths[2]), "--json", "--output", "pos.y"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("slingctl damping: error: unknown output pos.y")


def test_fmi3_gives_the_same_io_models(fmu_paths):
    outputs = ("position.y", "acceleration.y")
    three = linearise_io(preset="sim2", fmu=fmu_paths[3], outputs=outputs)
    two = linearise_io(preset="sim2", fmu=fmu_paths[2], outputs=outputs)
    for a, b in zip(three, two):
        for matrix in "ABCD":
            np.testing.assert_allclose(getattr(a, matrix), getattr(b, matrix), rtol=1e-13,
                                       atol=0)
