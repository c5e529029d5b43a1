"""Tests of slingctl.linearise: MODEL.md section 7 poles, analytic vs finite-difference
Jacobians in every regime, mode labelling, per-pole damping against python-control's damp on
finite-difference Jacobians, the kind of each point (snapshot, switching point), and the
anti-damped x-mode of the reference."""

import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reference_model as rm
from slingctl.errors import SlingctlError
from slingctl.linearise import (SNAPSHOT, STATES, SWITCHING, analytic_jacobian, classify_modes,
                                finite_difference_jacobian, linearise, relative_difference)
from slingctl.parameters import PRESETS
from slingctl.simulator import Simulator

FORMULATIONS = {"reference": {}, "consistent": PRESETS["consistent"]}
#: Regimes as (radial 1, radial 2, tension taut).
REGIMES = {"launch": (True, True, False), "arrest": (True, True, True),
           "radial1-slack": (False, True, False), "radial2-slack": (True, False, False),
           "radial2-slack-arrest": (True, False, True)}
#: Random states keep every stretch this far from 0 (m), a hundred position steps.
SWITCH_MARGIN = 1e-6
FD_TOL = 1e-6
POINT_NAMES = ("release", "mid-launch", "above rest", "below rest", "equilibrium")


def two_digits(value):
    """`value` rounded to 2 significant digits."""
    return float(f"{value:.2g}")


@pytest.fixture(scope="module")
def sim1(fmu_paths):
    """Sim 1 launch and its operating points, by name."""
    with Simulator(fmu_paths[2]) as sim:
        trajectory = sim.launch(preset="sim1")
    points = linearise(trajectory=trajectory, fmu=fmu_paths[2])
    return trajectory, {p.name: p for p in points}


@pytest.fixture(scope="module")
def consistent(fmu_paths):
    return linearise(preset="consistent", fmu=fmu_paths[2])


def test_release_reproduces_model_md(sim1):
    """Release: y-mode wn 290 rad/s, zeta 0.12; x-mode with negative zeta (MODEL.md 7)."""
    release = sim1[1]["release"]
    y, x = release.mode("y"), release.mode("x")
    assert (y.label, two_digits(y.wn), two_digits(y.zeta)) == ("y-like", 290.0, 0.12)
    assert x.label == "x-like" and x.zeta < 0.0 and x.anti_damped


def test_rest_points_reproduce_model_md(sim1):
    """Just above the rest point: y-mode 170 (169) rad/s, zeta 0.22; just below: real
    y-poles near -75 s^-1 and 0."""
    above, below = sim1[1]["above rest"].mode("y"), sim1[1]["below rest"].mode("y")
    assert (above.label, two_digits(above.wn), two_digits(above.zeta)) == ("y-like", 170.0, 0.22)
    assert above.wn == pytest.approx(169.0, abs=0.5)
    assert below.label == "real" and below.zeta == 1.0  # each real pole's, as control.damp
    slow, fast = sorted((p.real for p in below.poles), key=abs)
    assert fast == pytest.approx(-75.0, abs=1.5)
    assert abs(slow) < 0.1
    assert all(p.imag == 0.0 for p in below.poles)


def test_rest_points_sit_on_the_launch_axis_at_the_crossing_speed(sim1):
    trajectory, points = sim1
    y, vy, t = trajectory.y, trajectory["velocity.y"], trajectory.time
    k = int(np.flatnonzero(y >= 0.0)[0])
    for name, sign in (("above rest", 1.0), ("below rest", -1.0)):
        p = points[name]
        assert p.state[0] == 0.0 and p.state[1] == 0.0
        assert p.state[2] == pytest.approx(sign * 1e-3 * 0.012, rel=1e-12)
        assert min(vy[k - 1], vy[k]) <= p.state[3] <= max(vy[k - 1], vy[k])
        assert t[k - 1] <= p.time <= t[k]
    assert points["above rest"].taut == (True, True, True)
    assert points["below rest"].taut == (True, True, False)


def test_operating_points_cover_every_regime_of_the_launch(sim1):
    trajectory, points = sim1
    assert list(points)[:5] == list(POINT_NAMES)
    visited = set(zip(*(trajectory[f"taut.{n}"] for n in ("radial1", "radial2", "tension"))))
    from_trajectory = [p for name, p in points.items() if name not in POINT_NAMES[2:]]
    assert {p.taut for p in from_trajectory} == {tuple(bool(b) for b in r) for r in visited}
    assert "launch, radial 2 slack" in points
    for p in from_trajectory:  # each point is a sample of the launch, in the regime it names
        k = int(np.argmin(np.abs(trajectory.time - p.time)))
        np.testing.assert_array_equal(p.state, [trajectory[n][k] for n in STATES])
        assert p.taut == tuple(bool(trajectory[f"taut.{n}"][k])
                               for n in ("radial1", "radial2", "tension"))
    assert points["mid-launch"].state[2] >= -0.006 > trajectory.y[
        int(np.argmin(np.abs(trajectory.time - points["mid-launch"].time))) - 1]
    assert math.isnan(points["equilibrium"].time)
    np.testing.assert_array_equal(points["equilibrium"].state, np.zeros(4))
    assert points["equilibrium"].kind == SWITCHING
    assert any("switching point" in note for note in points["equilibrium"].notes)


def test_only_the_rest_point_is_not_a_snapshot(sim1, fmu_paths):
    """Issue 25 item 5: the launch's points are frozen-time Jacobians of a moving web, not
    operating points. The FMU's own derivatives there (read again through a fresh Model
    Exchange evaluation) are far from zero at every point but the rest point, and each snapshot
    says so in its first note, with the speed and the acceleration it moves with."""
    from slingctl.linearise import _instance
    me = _instance(fmu_paths[2])
    for name, p in sim1[1].items():
        with me.lock:
            me.prepare(sim1[0].parameters)
            me.set_state(p.state)
            derivatives = me.derivatives()
        np.testing.assert_array_equal(p.derivatives, derivatives)
        moving = abs(p.state[3]) > 1e-3 or abs(derivatives[3]) > 1.0
        assert (p.kind == SNAPSHOT) == moving, name
        if p.kind == SNAPSHOT:
            assert p.notes[0].startswith("snapshot (frozen-time) linearisation"), name
            assert f"{p.state[3]:.3g} m/s" in p.notes[0]
    assert sim1[1]["release"].derivatives[3] == pytest.approx(356.0, abs=1.0)


def test_point_matrices_poles_and_fd_errors(sim1):
    """Poles are A's eigenvalues, and the analytic Jacobian agrees with finite differences at
    every point."""
    for p in sim1[1].values():
        np.testing.assert_allclose(np.sort_complex(p.poles),
                                   np.sort_complex(np.linalg.eigvals(p.A)), rtol=1e-9)
        np.testing.assert_array_equal(p.A[0], [0, 1, 0, 0])
        np.testing.assert_array_equal(p.A[2], [0, 0, 0, 1])
        assert p.fd_max_rel_error < FD_TOL, p.name


def test_anti_damped_x_mode_noted_in_reference_absent_in_consistent(sim1, consistent):
    release = sim1[1]["release"]
    notes = [n for n in release.notes if "anti-damped" in n]
    assert len(notes) == 1
    assert "dragOpposesVelocity" in notes[0] and "MODEL.md" in notes[0]
    assert release.A[1, 1] > 0.0  # the positive x-velocity feedback the note names
    for p in consistent:
        assert not any(m.anti_damped for m in p.modes), p.name
        assert not any("anti-damped" in n for n in p.notes), p.name
    by_name = {p.name: p for p in consistent}
    assert by_name["release"].mode("x").zeta > 0.0
    assert two_digits(by_name["above rest"].mode("y").wn) == 170.0


def _random_state(p, regime, rng):
    """A state of `regime` whose stretches are all at least SWITCH_MARGIN from 0."""
    while True:
        x, y = rng.uniform(-2e-3, 2e-3), rng.uniform(-10e-3, 6e-3)
        d = rm.stretches(p, x, y)
        if tuple(d > 0.0) == REGIMES[regime] and np.abs(d).min() > SWITCH_MARGIN:
            return np.array([x, rng.uniform(-0.5, 0.5), y, rng.uniform(-1.5, 1.5)])


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("regime", REGIMES)
def test_analytic_jacobian_matches_finite_differences(fmu_paths, formulation, regime):
    """At random states of each regime the analytic Jacobian equals central differences of
    the FMU's derivatives and of the independent reference model to 1e-6 (row-wise)."""
    values = FORMULATIONS[formulation]
    p = rm.parameters(values)
    rng = np.random.default_rng(sum(map(ord, formulation + regime)))
    for _ in range(2):
        state = _random_state(p, regime, rng)
        analytic = analytic_jacobian(fmu_paths[2], values, state)
        fd = finite_difference_jacobian(fmu_paths[2], values, state)
        assert relative_difference(analytic, fd) < FD_TOL
        steps = [1e-8, 1e-6, 1e-8, 1e-6]
        independent = rm.jacobian_fd(p, np.r_[state, 0.0], steps)[:4]
        assert relative_difference(analytic, independent) < FD_TOL


def test_fmi3_gives_the_same_jacobian(fmu_paths):
    state = np.array([3e-4, 0.1, -4e-3, 0.9])
    np.testing.assert_allclose(analytic_jacobian(fmu_paths[3], {}, state),
                               analytic_jacobian(fmu_paths[2], {}, state), rtol=1e-13, atol=0)


def test_parameter_sets_switch_on_the_reused_instance(fmu_paths):
    """The cached instance is re-initialised when the parameters change: with the consistent
    drag (independent of the position) and the tension line slack, the position columns of the
    acceleration rows are radial stiffness alone and double with it."""
    state = np.array([3e-4, 0.1, -4e-3, 0.9])
    values = FORMULATIONS["consistent"]
    base = analytic_jacobian(fmu_paths[2], values, state)
    stiff = analytic_jacobian(fmu_paths[2], {**values, "radial.stiffnessScale": 2.0}, state)
    np.testing.assert_allclose(stiff[1::2, ::2], 2.0 * base[1::2, ::2], rtol=1e-12)
    np.testing.assert_array_equal(stiff[1::2, 1::2], base[1::2, 1::2])
    np.testing.assert_array_equal(analytic_jacobian(fmu_paths[2], values, state), base)


def test_classify_modes_by_eigenvector_direction():
    """Decoupled x oscillator (wn 100, zeta 0.1) and overdamped y (poles -1, -50)."""
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1] = [-100.0**2, -2 * 0.1 * 100.0, 0, 0]
    A[3] = [0, 0, -50.0, -51.0]
    x, y = classify_modes(A)
    assert (x.label, x.axis) == ("x-like", "x")
    assert x.wn == pytest.approx(100.0, rel=1e-12) and x.zeta == pytest.approx(0.1, rel=1e-12)
    assert (y.label, y.axis) == ("real", "y")
    assert sorted(p.real for p in y.poles) == pytest.approx([-50.0, -1.0], rel=1e-12)
    # per pole, as control.damp: wn = |p|, zeta = 1 for each decaying real pole; the mode's
    # own are the slower pole's
    assert [d[0] for d in y.damp] == pytest.approx([1.0, 50.0], rel=1e-12)
    assert [d[1] for d in y.damp] == [1.0, 1.0]
    assert y.wn == pytest.approx(1.0, rel=1e-12) and y.zeta == 1.0
    assert y.time_constant == pytest.approx(1.0) and not (x.anti_damped or y.anti_damped)
    swapped = A[[2, 3, 0, 1]][:, [2, 3, 0, 1]]  # y is now the oscillator
    assert [(m.label, m.axis) for m in classify_modes(swapped)] == [("real", "x"), ("y-like", "y")]


def test_classify_modes_marks_growth_and_a_pole_at_zero():
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1] = [-400.0, 2.0, 0, 0]  # negative damping
    A[3] = [0, 0, 0.0, -75.0]   # no stiffness: poles 0 and -75
    x, y = classify_modes(A)
    assert x.anti_damped and x.zeta == pytest.approx(-0.05)
    assert x.time_constant == pytest.approx(1.0)
    assert y.label == "real" and y.wn == 0.0 and math.isnan(y.zeta)
    assert y.time_constant == math.inf and not y.anti_damped and y.stability == "marginal"


def test_bad_input_raises_slingctl_error(fmu_paths):
    with pytest.raises(SlingctlError, match="four finite numbers"):
        analytic_jacobian(fmu_paths[2], {}, [0.0, 0.0, 0.0])
    with pytest.raises(SlingctlError, match="positive"):
        finite_difference_jacobian(fmu_paths[2], {}, [0.0, 0.0, -1e-3, 0.0], step=-1.0)
    with pytest.raises(SlingctlError, match="4x4"):
        classify_modes(np.eye(3))
    with pytest.raises(SlingctlError, match="unknown parameter 'radial.nope'"):
        analytic_jacobian(fmu_paths[2], {"radial.nope": 1.0}, [0.0, 0.0, -1e-3, 0.0])
    with pytest.raises(SlingctlError, match="outside its valid range"):
        analytic_jacobian(fmu_paths[2], {"radial.E": -1.0}, [0.0, 0.0, -1e-3, 0.0])
    with pytest.raises(SlingctlError, match="unknown preset"):
        linearise(preset="nope", fmu=fmu_paths[2])


def test_concurrent_callers_of_every_public_function_that_touches_an_fmu(fmu_paths):
    """Issue 13 item 1: linearise's cached co-simulation Simulator had no lock, and four threads
    alternating sim1 and sim2 failed 39 calls of 40. Four threads now call every public function
    that drives a shared FMU instance (linearise, the two Jacobians, the input/output models,
    the pre-loaded point, one shared Simulator's launch and calculated parameters), alternating
    two parameter sets; every result equals the one computed alone, bit for bit."""
    from concurrent.futures import ThreadPoolExecutor

    from slingctl.iomodel import io_model_at, linearise_io
    from slingctl.sinetest import preloaded_point

    fmu = fmu_paths[2]
    shared = Simulator(fmu)
    state = np.array([-4e-4, 0.1, -0.011, 0.5])
    sets = {"sim1": {}, "sim2": dict(PRESETS["sim2"])}
    calls = {
        "linearise": lambda p: [q.A for q in linearise(preset=p, fmu=fmu)],
        "analytic_jacobian": lambda p: analytic_jacobian(fmu, sets[p], state),
        "finite_difference_jacobian": lambda p: finite_difference_jacobian(fmu, sets[p], state),
        "io_model_at": lambda p: io_model_at(state, sets[p], fmu=fmu).D,
        "linearise_io": lambda p: [m.C for m in linearise_io(preset=p, fmu=fmu)],
        "preloaded_point": lambda p: preloaded_point(sets[p], 1e-4, fmu=fmu)[1],
        "Simulator.launch": lambda p: shared.launch(preset=p, stop_time=0.05).y,
        "Simulator.calculated_parameters": lambda p: list(shared.calculated_parameters(
            sets[p], ["radial.stiffness"]).values()),
    }
    jobs = [(name, preset) for _ in range(10) for name in calls for preset in sets]
    try:
        alone = {(name, preset): np.asarray(calls[name](preset), dtype=float)
                 for name in calls for preset in sets}
        with ThreadPoolExecutor(max_workers=4) as pool:
            together = list(pool.map(lambda job: np.asarray(calls[job[0]](job[1]), dtype=float),
                                     jobs))
    finally:
        shared.close()
    mismatched = [job for job, result in zip(jobs, together)
                  if result.tobytes() != alone[job].tobytes()]
    assert not mismatched, mismatched


def _damp_of_fd_jacobian(fmu, values, state):
    """python-control's damp of the finite-difference Jacobian: {pole: (wn, zeta)}."""
    A = finite_difference_jacobian(fmu, values, state)
    wn, zeta, poles = control.damp(control.ss(A, np.zeros((4, 1)), np.eye(4)[:1], 0),
                                   doprint=False)
    return list(zip(poles, wn, zeta))


def _assert_damp_matches(point_modes, reference, fd_rel):
    for mode in point_modes:
        dominant = min(reference, key=lambda r: abs(r[0] - mode.poles[0]))
        assert mode.zeta == pytest.approx(dominant[2], abs=fd_rel * max(1.0, 1.0 / mode.wn))
        for pole, (wn, zeta) in zip(mode.poles, mode.damp):
            ref_pole, ref_wn, ref_zeta = min(reference, key=lambda r: abs(r[0] - pole))
            assert abs(ref_pole - pole) <= fd_rel * max(abs(pole), 1.0)
            assert wn == pytest.approx(ref_wn, rel=fd_rel, abs=fd_rel)
            # zeta = -Re p/|p|: its error is the pole's error over |p|
            assert zeta == pytest.approx(ref_zeta, abs=fd_rel * max(1.0, 1.0 / max(wn, 1e-12)))


def test_damping_per_pole_is_python_controls_damp_at_every_point(sim1, fmu_paths):
    """Issue 25 item 3: a real pole pair had zeta = -(p1+p2)/(2 sqrt(p1 p2)), 46.1 below the
    rest point; python-control's and MATLAB's damp give each real pole zeta = 1. Every pole's
    (wn, zeta) equals control.damp of the finite-difference Jacobian at every operating point."""
    trajectory, points = sim1
    for name, p in points.items():
        reference = _damp_of_fd_jacobian(fmu_paths[2], trajectory.parameters, p.state)
        _assert_damp_matches(p.modes, reference, 1e-4)
    below = points["below rest"].mode("y")
    assert [d[1] for d in below.damp] == [1.0, 1.0]


@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(regime=st.sampled_from(sorted(REGIMES)),
       formulation=st.sampled_from(sorted(FORMULATIONS)), seed=st.integers(0, 2**31 - 1))
def test_damping_per_pole_matches_damp_at_random_states(fmu_paths, regime, formulation, seed):
    """The same at random states of every regime and both formulations."""
    values = FORMULATIONS[formulation]
    state = _random_state(rm.parameters(values), regime, np.random.default_rng(seed))
    modes = classify_modes(analytic_jacobian(fmu_paths[2], values, state))
    _assert_damp_matches(modes, _damp_of_fd_jacobian(fmu_paths[2], values, state), 1e-4)


@pytest.mark.parametrize("version", [2, 3])
def test_a_refused_jacobian_leaves_the_next_one_right(fmu_paths, version):
    """At a radial anchor the outputs are undefined and the FMU refuses; the refusal leaves its
    cached Model Exchange instance in the FMI error state (FMI 2 Error, FMI 3 Terminated), and
    the next Jacobian, at a state inside the web, must come from an instance initialised again:
    it equals the one a first query gives."""
    inside = [0.0, 0.0, 1e-3, 0.0]
    expected = analytic_jacobian(fmu_paths[version], {}, inside)
    with pytest.raises(SlingctlError, match="line anchor"):
        analytic_jacobian(fmu_paths[version], {}, [-0.03395, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(analytic_jacobian(fmu_paths[version], {}, inside), expected)
