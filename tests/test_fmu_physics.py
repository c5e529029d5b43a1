"""Physics of the SlingshotWeb FMUs (FMI 2.0 and 3.0) against the independent reference model.

Tolerances are absolute in metres for trajectories, relative for peaks; force, energy and
Jacobian checks are relative to a stated scale (see each helper). ``solver.tolerance`` is the
FMU's internal relative tolerance and is also passed to fmpy as the experiment tolerance.
"""

import ctypes
from functools import lru_cache

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import reference_model as rm

FMI_VERSIONS = (2, 3)
SIMULATIONS = {"sim1": (), "sim2": tuple(rm.SIMULATION_2.items())}
CONSISTENT = tuple(rm.CONSISTENT.items())
NO_DRAG = (("web.dragScale", 0.0), ("spider.dragCoefficient", 0.0))
SINGLE_SWITCHES = {
    "trueTensionDirection": (("formulation.trueTensionDirection", True),),
    "dragOpposesVelocity": (("formulation.dragOpposesVelocity", True),),
    "signedQuadraticDrag": (("formulation.signedQuadraticDrag", True),),
    "xFactor1": (("radial.xFactor", 1.0),),
}
#: Radial 1 carries 1.3 Kr/2 and radial 2 0.7 Kr/2 (not a switch of MODEL.md section 4: the
#: field analysis's asymmetric radials, `slingctl analysis models`).
ASYMMETRIC = (("radial.stiffnessAsymmetry", 0.3),)
#: Radials of their own rest lengths (the field analysis's rest-length changes): radial 1 1 mm
#: longer than Lre (slack at the rest point), radial 2 1 mm shorter (taut there); every regime
#: of REGIMES lies in _random_state's box.
REST_LENGTHS = (("radial1.restLengthChange", 1e-3), ("radial2.restLengthChange", -1e-3))
STATES = ("position.x", "velocity.x", "position.y", "velocity.y", "energy.dissipated")
DERIVATIVES = tuple(f"der({name})" for name in STATES)
OUTPUTS = STATES + ("acceleration.x", "acceleration.y") + rm.FORCE_NAMES + (
    "energy.kinetic", "energy.elastic", "power.dissipation")
PEAKS_MM = {"sim1": 15.07, "sim2": 14.81}
TRAJECTORY_TOL = 1e-12  # m; measured at most 1.5e-13 m (solver.tolerance 1e-12), the README's number
PEAK_RTOL = 1e-6


# ---------------------------------------------------------------------------------------------
# running the FMU and the reference


@lru_cache(maxsize=None)
def _cs(path, overrides=(), tolerance=1e-12, step=1e-4, stop=0.2):
    """Co-simulation run of the FMU at ``path``; outputs sampled every ``step``."""
    start = dict(overrides) | {"solver.tolerance": tolerance}
    return simulate_fmu(str(path), fmi_type="CoSimulation", start_values=start,
                        relative_tolerance=tolerance, output_interval=step, stop_time=stop,
                        output=list(OUTPUTS))


@lru_cache(maxsize=None)
def _reference(overrides=(), step=1e-4, stop=0.2):
    """Reference run on the grid k·step, k = 0 .. stop/step."""
    grid = np.arange(int(round(stop / step)) + 1) * step
    return rm.simulate(rm.parameters(dict(overrides)), grid)


def _states(result):
    """The five states of an fmpy result as an array of shape (n, 5)."""
    return np.column_stack([result[name] for name in STATES])


def _peak(t, y, vy, y0):
    """Peak of y − y0 on the grid (sampled maximum) and its time.

    The time is where vy crosses zero downward next to the sampled maximum, by linear
    interpolation between the two samples.
    """
    k = int(np.argmax(y))
    k = k if vy[k] > 0.0 else k - 1
    time = t[k] + (t[k + 1] - t[k]) * vy[k] / (vy[k] - vy[k + 1])
    return y[k:k + 2].max() - y0, time


def _fmu_peak(result, y0=rm.DEFAULTS["release.y0"]):
    return _peak(result["time"], result["position.y"], result["velocity.y"], y0)


def _reference_peak(run, y0=rm.DEFAULTS["release.y0"]):
    return _peak(run.t, run.states[:, 2], run.states[:, 3], y0)


def _max_position_error(result, run):
    """Largest |x − x_ref| or |y − y_ref| over the output points [m]."""
    assert np.allclose(result["time"], run.t, rtol=0.0, atol=1e-12)
    return np.abs(_states(result)[:, [0, 2]] - run.states[:, [0, 2]]).max()


# ---------------------------------------------------------------------------------------------
# trajectories and peaks (co-simulation)


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("sim", SIMULATIONS)
def test_cs_trajectory_matches_reference(fmu_paths, fmi, sim):
    result = _cs(fmu_paths[fmi], SIMULATIONS[sim])
    assert _max_position_error(result, _reference(SIMULATIONS[sim])) < TRAJECTORY_TOL


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("sim", SIMULATIONS)
def test_cs_peak_matches_reference_and_model_md(fmu_paths, fmi, sim):
    peak, time = _fmu_peak(_cs(fmu_paths[fmi], SIMULATIONS[sim]))
    ref_peak, ref_time = _reference_peak(_reference(SIMULATIONS[sim]))
    assert peak == pytest.approx(ref_peak, rel=PEAK_RTOL)
    assert time == pytest.approx(ref_time, rel=PEAK_RTOL)
    assert peak * 1e3 == pytest.approx(PEAKS_MM[sim], abs=0.01)


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("switch", SINGLE_SWITCHES)
def test_cs_each_formulation_switch_matches_reference(fmu_paths, fmi, switch):
    overrides = SINGLE_SWITCHES[switch]
    result = _cs(fmu_paths[fmi], overrides)
    assert _max_position_error(result, _reference(overrides)) < TRAJECTORY_TOL


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("overrides", [ASYMMETRIC, CONSISTENT + ASYMMETRIC, REST_LENGTHS,
                                       CONSISTENT + ASYMMETRIC + REST_LENGTHS],
                         ids=["reference", "consistent", "rest lengths",
                              "consistent rest lengths"])
def test_cs_asymmetric_radials_match_reference(fmu_paths, fmi, overrides):
    result = _cs(fmu_paths[fmi], SIMULATIONS["sim2"] + overrides)
    assert _max_position_error(result, _reference(SIMULATIONS["sim2"] + overrides)) < TRAJECTORY_TOL


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
def test_cs_consistent_formulation_matches_reference(fmu_paths, fmi):
    result = _cs(fmu_paths[fmi], CONSISTENT)
    assert _max_position_error(result, _reference(CONSISTENT)) < TRAJECTORY_TOL


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("release", [0.01, 0.01005])
def test_cs_spider_holds_still_until_release(fmu_paths, fmi, release):
    """Before release.time the state is (x0, 0, y0, 0, 0); after it the reference is followed,
    also when the release falls inside a communication step."""
    overrides = (("release.time", release),)
    result = _cs(fmu_paths[fmi], overrides, stop=0.05)
    run = _reference(overrides, stop=0.05)
    held = result["time"] <= release
    initial = rm.initial_state(rm.parameters(dict(overrides)))
    assert np.array_equal(_states(result)[held], np.tile(initial, (held.sum(), 1)))
    assert _max_position_error(result, run) < TRAJECTORY_TOL


# ---------------------------------------------------------------------------------------------
# energy


def _initial_elastic_energy(overrides):
    p = rm.parameters(dict(overrides))
    return rm.elastic_energy(p, rm.initial_state(p))


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
def test_energy_audit_consistent_formulation(fmu_paths, fmi):
    """kinetic + elastic + dissipated stays the initial elastic energy E0.

    Bound: 1e3 · solver.tolerance · E0 (global error accumulated over 200 ms and amplified in
    the stretch Δ = l − L, which is ~20 times smaller than the line length).
    """
    tolerance = 1e-10
    result = _cs(fmu_paths[fmi], CONSISTENT, tolerance=tolerance)
    e0 = _initial_elastic_energy(CONSISTENT)
    total = result["energy.kinetic"] + result["energy.elastic"] + result["energy.dissipated"]
    assert np.abs(total - e0).max() < 1e3 * tolerance * e0
    assert result["energy.dissipated"][-1] > 0.9 * e0


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
def test_energy_conserved_without_drag(fmu_paths, fmi):
    """With Cw = Cs = 0: kinetic + elastic conserved to 1e3 · solver.tolerance · E0."""
    tolerance = 1e-10
    overrides = CONSISTENT + NO_DRAG
    result = _cs(fmu_paths[fmi], overrides, tolerance=tolerance)
    e0 = _initial_elastic_energy(overrides)
    total = result["energy.kinetic"] + result["energy.elastic"]
    assert np.abs(total - e0).max() < 1e3 * tolerance * e0
    assert np.abs(result["energy.dissipated"]).max() < tolerance * e0


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("overrides", [(), CONSISTENT, ASYMMETRIC, ASYMMETRIC + REST_LENGTHS],
                         ids=["reference", "consistent", "asymmetric", "rest lengths"])
def test_energy_outputs_match_reference_at_fmu_states(fmu_paths, fmi, overrides):
    """energy.kinetic, energy.elastic to 1e-12 · E0; power.dissipation to 1e-12 of its peak."""
    result = _cs(fmu_paths[fmi], overrides)
    p = rm.parameters(dict(overrides))
    e0 = _initial_elastic_energy(overrides)
    states = _states(result)
    kinetic = np.array([rm.kinetic_energy(p, s) for s in states])
    elastic = np.array([rm.elastic_energy(p, s) for s in states])
    power = np.array([rm.rhs(p, s)[4] for s in states])
    assert np.abs(result["energy.kinetic"] - kinetic).max() < 1e-12 * e0
    assert np.abs(result["energy.elastic"] - elastic).max() < 1e-12 * e0
    assert np.abs(result["power.dissipation"] - power).max() < 1e-12 * np.abs(power).max()


# ---------------------------------------------------------------------------------------------
# forces


def _force_sums(result, axis):
    """Sum and sum of magnitudes of the force outputs along ``axis`` at every output point."""
    names = [n for n in rm.FORCE_NAMES if n.endswith("." + axis)]
    forces = np.column_stack([result[n] for n in names])
    return forces.sum(axis=1), np.abs(forces).sum(axis=1)


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("overrides", [(), CONSISTENT], ids=["reference", "consistent"])
def test_mass_times_acceleration_is_sum_of_forces(fmu_paths, fmi, overrides):
    """|m a − Σ F| ≤ 1e-12 · Σ |F| at every output point, for x and y."""
    result = _cs(fmu_paths[fmi], overrides)
    mass = rm.parameters(dict(overrides))["spider.mass"]
    for axis in ("x", "y"):
        total, magnitude = _force_sums(result, axis)
        residual = np.abs(mass * result["acceleration." + axis] - total)
        assert np.all(residual <= 1e-12 * magnitude), axis


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("overrides", [(), CONSISTENT, ASYMMETRIC, ASYMMETRIC + REST_LENGTHS],
                         ids=["reference", "consistent", "asymmetric", "rest lengths"])
def test_force_outputs_match_reference_at_fmu_states(fmu_paths, fmi, overrides):
    """Every force output equals the reference force at the FMU's state to 1e-10 · Σ|F|."""
    result = _cs(fmu_paths[fmi], overrides)
    p = rm.parameters(dict(overrides))
    reference = [rm.forces(p, s) for s in _states(result)]
    scale = _force_sums(result, "x")[1] + _force_sums(result, "y")[1]
    for name in rm.FORCE_NAMES:
        expected = np.array([f[name] for f in reference])
        assert np.all(np.abs(result[name] - expected) <= 1e-10 * scale), name


# ---------------------------------------------------------------------------------------------
# communication step


#: 1 ms and 0.01 ms communication steps at the default tolerance: the internal steps do not
#: follow the communication points, so only rounding differs (measured at most 1.1e-17 m).
COMMUNICATION_STEP_TOL = 1e-15


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("overrides", [(), (("release.x0", -1.8e-3),)], ids=["sim1", "sim2"])
def test_result_independent_of_communication_step(fmu_paths, fmi, overrides):
    """1 ms and 0.01 ms steps at the default solver.tolerance (1e-8) agree at the common points
    to COMMUNICATION_STEP_TOL, the README's number."""
    coarse = _states(_cs(fmu_paths[fmi], overrides, tolerance=1e-8, step=1e-3))
    fine = _states(_cs(fmu_paths[fmi], overrides, tolerance=1e-8, step=1e-5))[::100]
    assert coarse.shape == fine.shape
    assert np.abs(coarse[:, [0, 2]] - fine[:, [0, 2]]).max() < COMMUNICATION_STEP_TOL


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
def test_no_staircase_with_tiny_communication_steps(fmu_paths, fmi):
    """With 1 µs steps over the first 25 ms, x and y change at every step and follow the
    reference to TRAJECTORY_TOL."""
    result = _cs(fmu_paths[fmi], step=1e-6, stop=0.025)
    assert np.all(np.diff(result["position.x"]) != 0.0)
    assert np.all(np.diff(result["position.y"]) != 0.0)
    assert _max_position_error(result, _reference(step=1e-6, stop=0.025)) < TRAJECTORY_TOL


# ---------------------------------------------------------------------------------------------
# model exchange


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("sim", SIMULATIONS)
def test_me_cvode_peak_matches_cs(fmu_paths, fmi, sim):
    me = simulate_fmu(str(fmu_paths[fmi]), fmi_type="ModelExchange", solver="CVode",
                      relative_tolerance=1e-10, output_interval=1e-4, stop_time=0.2,
                      start_values=dict(SIMULATIONS[sim]), output=list(STATES),
                      record_events=False)
    me_peak, _ = _fmu_peak(me)
    cs_peak, _ = _fmu_peak(_cs(fmu_paths[fmi], SIMULATIONS[sim]))
    assert me_peak == pytest.approx(cs_peak, rel=PEAK_RTOL)


# ---------------------------------------------------------------------------------------------
# directional derivatives (model exchange, low level)

#: State scales (m, m/s, m, m/s) weighting Jacobian columns in the comparison.
STATE_SCALES = np.array([1e-3, 1.0, 1e-3, 1.0])
#: Central-difference steps for x, vx, y, vy.
FD_STEPS = np.array([1e-8, 1e-6, 1e-8, 1e-6])
#: Stretches must be this far from zero so the differences stay in one regime [m].
REGIME_MARGIN = 1e-6
#: Regimes as (radial 1 taut, radial 2 taut, tension taut).
REGIMES = {
    "launch": (True, True, False),
    "arrest": (True, True, True),
    "radial1-slack": (False, True, False),
    "radial2-slack-arrest": (True, False, True),
}
FORMULATIONS = {"reference": (), "consistent": CONSISTENT,
                "signedQuadratic": SINGLE_SWITCHES["signedQuadraticDrag"],
                "rest lengths": ASYMMETRIC + REST_LENGTHS}
ME_TIME = 0.05


def _random_state(p, regime, seed):
    """A random state (x, vx, y, vy, 0) in ``regime``, stretches at least REGIME_MARGIN from 0
    and velocity components at least 0.01 m/s from 0."""
    rng = np.random.default_rng(seed)
    while True:
        x, y = rng.uniform(-2e-3, 2e-3), rng.uniform(-10e-3, 6e-3)
        vx, vy = rng.uniform(-0.5, 0.5), rng.uniform(-1.5, 1.5)
        d = rm.stretches(p, x, y)
        if (tuple(d > 0.0) == REGIMES[regime] and np.abs(d).min() > REGIME_MARGIN
                and min(abs(vx), abs(vy)) > 0.01):
            return np.array([x, vx, y, vy, 0.0])


class _ModelExchange:
    """A low-level ME instance of an FMU (FMI 2 or 3) in continuous-time mode."""

    def __init__(self, path, unzipdir, overrides):
        self.md = read_model_description(str(path))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        cls = FMU3Model if self.fmi3 else FMU2Model
        self.fmu = cls(guid=self.md.guid, unzipDirectory=unzipdir,
                       modelIdentifier=self.md.modelExchange.modelIdentifier,
                       instanceName="jacobian")
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu.instantiate()
        if not self.fmi3:
            self.fmu.setupExperiment(startTime=0.0)
        self._set_parameters(dict(overrides))
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self._update_discrete_states()
        self.fmu.enterContinuousTimeMode()

    def _set_parameters(self, values):
        types = {v.name: v.type for v in self.md.modelVariables}
        for name, value in values.items():
            vr = [self.vr[name]]
            if types[name] == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif types[name] in ("Integer", "Int32"):
                (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)(vr, [int(value)])
            else:
                (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(vr, [float(value)])

    def _update_discrete_states(self):
        update = self.fmu.updateDiscreteStates if self.fmi3 else self.fmu.newDiscreteStates
        while update()[0]:
            pass

    def set_state(self, time, state, event_update=True):
        """Set time and continuous states; optionally let the FMU update its regime in an
        event iteration (it may freeze relations in continuous-time mode)."""
        self.fmu.setTime(time)
        self.fmu.setContinuousStates((ctypes.c_double * 5)(*state), 5)
        if event_update:
            self.fmu.enterEventMode()
            self._update_discrete_states()
            self.fmu.enterContinuousTimeMode()

    def derivatives(self):
        dx = (ctypes.c_double * 5)()
        get = self.fmu.getContinuousStateDerivatives if self.fmi3 else self.fmu.getDerivatives
        get(dx, 5)
        return np.array(dx)

    def jacobian(self):
        """Directional derivatives of der(...) w.r.t. the four mechanical states, (5, 4)."""
        unknowns = [self.vr[name] for name in DERIVATIVES]
        knowns = [self.vr[name] for name in STATES[:4]]
        columns = [self.fmu.getDirectionalDerivative(unknowns, knowns, list(seed))
                   for seed in np.eye(4)]
        return np.array(columns).T

    def jacobian_fd(self, state):
        """Central differences of the FMU's own derivatives (regime kept), (5, 4)."""
        jac = np.empty((5, 4))
        for j, h in enumerate(FD_STEPS):
            e = np.zeros(5)
            e[j] = h
            self.set_state(ME_TIME, state + e, event_update=False)
            plus = self.derivatives()
            self.set_state(ME_TIME, state - e, event_update=False)
            jac[:, j] = (plus - self.derivatives()) / (2.0 * h)
        self.set_state(ME_TIME, state, event_update=False)
        return jac

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="module")
def unzipdirs(fmu_paths, tmp_path_factory):
    """Extracted FMUs keyed by FMI version."""
    return {fmi: extract(str(path), unzipdir=str(tmp_path_factory.mktemp(f"fmi{fmi}")))
            for fmi, path in fmu_paths.items()}


@pytest.fixture
def model_exchange(fmu_paths, unzipdirs):
    """Factory of ME instances; closes them after the test."""
    instances = []

    def make(fmi, overrides):
        instances.append(_ModelExchange(fmu_paths[fmi], unzipdirs[fmi], overrides))
        return instances[-1]

    yield make
    for instance in instances:
        instance.close()


def _assert_jacobians_close(actual, expected, rtol):
    """Row-wise: |ΔJ_ij| s_j ≤ rtol · max_k |J_ik| s_k with s = STATE_SCALES."""
    scaled_err = np.abs(actual - expected) * STATE_SCALES
    row_scale = np.abs(expected * STATE_SCALES).max(axis=1, keepdims=True)
    assert np.all(scaled_err <= rtol * row_scale), (actual, expected)


def _rhs_scale(p, state):
    """Magnitude scale of each derivative: |v|, Σ|F|/m per axis, Σ over drag terms of |F v|."""
    f = rm.forces(p, state)
    m = p["spider.mass"]
    fx = sum(abs(f[n]) for n in rm.FORCE_NAMES if n.endswith(".x"))
    fy = sum(abs(f[n]) for n in rm.FORCE_NAMES if n.endswith(".y"))
    drag = sum(abs(f[f"force.{s}.{a}"] * state[i]) for s in ("webDrag", "spiderDrag")
               for a, i in (("x", 1), ("y", 3)))
    return np.array([abs(state[1]), fx / m, abs(state[3]), fy / m, drag])


@pytest.mark.parametrize("fmi", FMI_VERSIONS)
@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("regime", REGIMES)
@pytest.mark.parametrize("seed", range(3))
def test_derivatives_and_directional_derivatives(model_exchange, fmi, formulation, regime,
                                                 seed):
    """At a random state of each regime: der(...) equals the reference RHS to 1e-10 of its
    scale; getDirectionalDerivative equals central differences of the reference RHS and of the
    FMU's own derivatives to 1e-6 (row-wise relative, see _assert_jacobians_close)."""
    overrides = FORMULATIONS[formulation]
    p = rm.parameters(dict(overrides))
    state = _random_state(p, regime, seed)
    me = model_exchange(fmi, overrides)
    me.set_state(ME_TIME, state)
    residual = np.abs(me.derivatives() - rm.rhs(p, state))
    assert np.all(residual <= 1e-10 * _rhs_scale(p, state))
    jacobian = me.jacobian()
    _assert_jacobians_close(jacobian, rm.jacobian_fd(p, state, FD_STEPS), 1e-6)
    _assert_jacobians_close(jacobian, me.jacobian_fd(state), 1e-6)


#: Valid radial shapes (the fit ranges of `slingctl analysis models`): asymmetry a, rest-length
#: changes from 30 % prestrain to 10 % slack [m].
RADIAL_SHAPES = st.fixed_dictionaries({
    "radial.stiffnessAsymmetry": st.floats(-0.95, 0.95),
    "radial1.restLengthChange": st.floats(-0.03395 * 0.3 / 1.3, 0.1 * 0.03395),
    "radial2.restLengthChange": st.floats(-0.03395 * 0.3 / 1.3, 0.1 * 0.03395)})


@settings(max_examples=100, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(fmi=st.sampled_from(FMI_VERSIONS), consistent=st.booleans(), shape=RADIAL_SHAPES,
       seed=st.integers(0, 2**32 - 1))
def test_derivatives_of_random_radial_shapes_match_reference(fmu_paths, unzipdirs, fmi,
                                                             consistent, shape, seed):
    """Random stiffness asymmetry and rest-length changes, at a random state away from every
    kink: der(...) equals the reference RHS to 1e-10 of its scale, getDirectionalDerivative the
    reference's central differences to 1e-6 (as test_derivatives_and_directional_derivatives)."""
    overrides = (CONSISTENT if consistent else ()) + tuple(shape.items())
    p = rm.parameters(dict(overrides))
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(-2e-3, 2e-3), rng.uniform(-10e-3, 6e-3)
    state = np.array([x, rng.uniform(-0.5, 0.5), y, rng.uniform(-1.5, 1.5), 0.0])
    assume(np.abs(rm.stretches(p, x, y)).min() > REGIME_MARGIN)
    assume(min(abs(state[1]), abs(state[3])) > 0.01)
    me = _ModelExchange(fmu_paths[fmi], unzipdirs[fmi], overrides)
    try:
        me.set_state(ME_TIME, state)
        residual = np.abs(me.derivatives() - rm.rhs(p, state))
        assert np.all(residual <= 1e-10 * _rhs_scale(p, state))
        _assert_jacobians_close(me.jacobian(), rm.jacobian_fd(p, state, FD_STEPS), 1e-6)
    finally:
        me.close()


@settings(max_examples=20, deadline=None)
@given(fmi=st.sampled_from(FMI_VERSIONS), shape=RADIAL_SHAPES)
def test_cs_random_radial_shapes_match_reference(fmu_paths, fmi, shape):
    """A Simulation 2 launch (50 ms) with random stiffness asymmetry and rest-length changes:
    the FMU's positions equal the reference's to 1e-11 m."""
    overrides = SIMULATIONS["sim2"] + tuple(shape.items())
    result = _cs(fmu_paths[fmi], overrides, stop=0.05)
    assert _max_position_error(result, _reference(overrides, stop=0.05)) < 1e-11
