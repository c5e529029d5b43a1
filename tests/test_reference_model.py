"""Checks of the independent reference model (tests/reference_model.py) against MODEL.md."""

import re
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import reference_model as rm

VARIABLES_H = Path(__file__).resolve().parents[1] / "fmu_src" / "variables.h"
GRID = np.arange(2001) * 1e-4  # 0.1 ms over 200 ms
NO_DRAG = {"web.dragScale": 0.0, "spider.dragCoefficient": 0.0}


@lru_cache(maxsize=None)
def _trajectory(overrides=()):
    """Reference run on GRID for the given override items (cached across tests)."""
    return rm.simulate(rm.parameters(dict(overrides)), GRID)


def _variables_h_starts():
    """Start values of the PARAMETER variables in fmu_src/variables.h, keyed by name."""
    pattern = re.compile(r'^VAR\(\s*\d+,\s*\w+,\s*"([^"]+)",\s*PARAMETER,\s*\w+,\s*\w+,'
                         r'\s*"[^"]*",\s*([^,]+),', re.MULTILINE)
    return {name: float(start) for name, start in pattern.findall(VARIABLES_H.read_text())}


def test_defaults_are_those_of_variables_h():
    starts = _variables_h_starts()
    assert set(rm.DEFAULTS) <= set(starts)
    for name, value in rm.DEFAULTS.items():
        assert float(value) == starts[name], name


@pytest.mark.parametrize("name, expected", [
    ("radial.stiffness", 0.833),
    ("tension.stiffness", 0.0458),
    ("web.dragCoefficient", 2.41e-4),
    ("spider.quadraticDragCoefficient", 8.30e-7),
])
def test_derived_coefficients_to_three_digits(name, expected):
    value = rm.derived(rm.parameters())[name]
    assert float(f"{value:.3g}") == pytest.approx(expected, rel=1e-12)


def test_heaviside_is_one_half_at_rest_length():
    assert np.array_equal(rm.tautness(rm.parameters(), 0.0, 0.0), [0.5, 0.5, 0.5])


@pytest.mark.parametrize("overrides, peak_mm, peak_ms, peak_ms_tol", [
    ((), 15.07, 21.67, 0.01),
    (tuple(rm.SIMULATION_2.items()), 14.81, 20.5, 0.05),
])
def test_peaks_reproduce_model_md(overrides, peak_mm, peak_ms, peak_ms_tol):
    run = _trajectory(overrides)
    assert run.peak_displacement * 1e3 == pytest.approx(peak_mm, abs=0.01)
    assert run.peak_time * 1e3 == pytest.approx(peak_ms, abs=peak_ms_tol)


def test_peak_event_agrees_with_grid_maximum():
    run = _trajectory()
    dy = run.states[:, 2] - rm.parameters()["release.y0"]
    # the grid misses the true maximum by at most ½ |ÿ| (Δt/2)², |ÿ| < 1e3 m/s² there
    assert 0.0 <= run.peak_displacement - dy.max() < 0.5 * 1e3 * (0.5e-4) ** 2


@pytest.mark.parametrize("overrides", [(), tuple(rm.SIMULATION_2.items()),
                                       tuple(rm.CONSISTENT.items())])
def test_reference_is_converged(overrides):
    """rtol 1e-10 and 1e-12 agree to 1e-11 m: 100 times below the FMU trajectory tolerance."""
    p = rm.parameters(dict(overrides))
    coarse = rm.simulate(p, GRID, rtol=1e-10, atol=rm.ATOL * 100)
    diff = np.abs(coarse.states - _trajectory(overrides).states)
    assert diff[:, [0, 2]].max() < 1e-11


@pytest.mark.parametrize("overrides", [(), tuple(rm.CONSISTENT.items())])
def test_event_stepping_agrees_with_plain_integration(overrides):
    """A plain DOP853 run over the kinks (rtol 1e-13) agrees with the event-stepped one."""
    p = rm.parameters(dict(overrides))
    sol = solve_ivp(lambda _t, s: rm.rhs(p, s), (GRID[0], GRID[-1]), rm.initial_state(p),
                    method="DOP853", rtol=1e-13, atol=rm.ATOL, t_eval=GRID)
    diff = np.abs(sol.y.T - _trajectory(overrides).states)
    assert diff[:, [0, 2]].max() < 1e-11


def _energy_residual(overrides, include_dissipated):
    """Max over GRID of |E_kin + E_el (+ E_diss) − E_el(0)| divided by E_el(0)."""
    p = rm.parameters(dict(overrides))
    e0 = rm.elastic_energy(p, rm.initial_state(p))
    total = np.array([rm.kinetic_energy(p, s) + rm.elastic_energy(p, s)
                      + (s[4] if include_dissipated else 0.0)
                      for s in _trajectory(overrides).states])
    return np.abs(total - e0).max() / e0


def test_consistent_formulation_balances_energy():
    assert _energy_residual(tuple(rm.CONSISTENT.items()), True) < 1e-10


def test_consistent_formulation_without_drag_conserves_energy():
    assert _energy_residual(tuple((rm.CONSISTENT | NO_DRAG).items()), False) < 1e-10


def test_drag_dissipates_a_finite_share():
    """With drag the run ends with most of the initial energy dissipated (not a vacuous sum)."""
    p = rm.parameters(rm.CONSISTENT)
    final = _trajectory(tuple(rm.CONSISTENT.items())).states[-1]
    assert final[4] > 0.9 * rm.elastic_energy(p, rm.initial_state(p))


@pytest.mark.parametrize("state", [(-3e-4, 0.2, -6e-3, 0.8), (2e-4, -0.1, 3e-3, -0.5),
                                   (-6e-4, 0.3, 2e-3, 0.4)])
def test_consistent_line_forces_are_minus_elastic_energy_gradient(state):
    p = rm.parameters(rm.CONSISTENT, NO_DRAG)
    s = np.array(state + (0.0,))
    f = rm.forces(p, s)
    h = 1e-9
    for axis, index in (("x", 0), ("y", 2)):
        e = np.zeros(5)
        e[index] = h
        grad = (rm.elastic_energy(p, s + e) - rm.elastic_energy(p, s - e)) / (2 * h)
        total = sum(f[n] for n in rm.FORCE_NAMES if n.endswith(axis))
        assert total == pytest.approx(-grad, rel=1e-6)


#: Valid radial shapes of the field analysis: asymmetry a, rest-length changes (m) of radials 1
#: and 2 (from 30 % prestrain to 10 % slack, the fit ranges of `slingctl analysis models`).
ASYMMETRY = st.floats(-0.95, 0.95)
REST_LENGTH_CHANGE = st.floats(-0.03395 * 0.3 / 1.3, 0.1 * 0.03395)


@settings(max_examples=40, deadline=None)
@given(a=ASYMMETRY, d1=REST_LENGTH_CHANGE, d2=REST_LENGTH_CHANGE,
       x=st.floats(-2e-3, 2e-3), y=st.floats(-10e-3, 6e-3))
def test_line_forces_of_own_rest_lengths_are_minus_elastic_energy_gradient(a, d1, d2, x, y):
    """Radials of their own stiffness and rest length (consistent formulation, no drag): the
    line forces are minus the gradient of the elastic energy, to 1e-6 of the largest force."""
    p = rm.parameters(rm.CONSISTENT, NO_DRAG, {"radial.stiffnessAsymmetry": a,
                                               "radial1.restLengthChange": d1,
                                               "radial2.restLengthChange": d2})
    h = 1e-9
    assume(np.abs(rm.stretches(p, x, y)).min() > 10 * h)  # one regime within the differences
    s = np.array([x, 0.1, y, 0.3, 0.0])
    f = rm.forces(p, s)
    scale = max(abs(v) for v in f.values())
    assume(scale > 0.0)
    for axis, index in (("x", 0), ("y", 2)):
        e = np.zeros(5)
        e[index] = h
        grad = (rm.elastic_energy(p, s + e) - rm.elastic_energy(p, s - e)) / (2 * h)
        total = sum(f[n] for n in rm.FORCE_NAMES if n.endswith(axis))
        assert abs(total + grad) <= 1e-6 * scale


@given(a=ASYMMETRY, d1=REST_LENGTH_CHANGE, d2=REST_LENGTH_CHANGE)
def test_radials_are_slack_exactly_beyond_their_own_rest_lengths(a, d1, d2):
    """At the rest point (0, 0) radial i is as long as Lre: its stretch is -d_i, its force
    (1 ± a) Kr/2 · Lre/(Lre + d_i) times that when taut, and 0 when slack."""
    p = rm.parameters({"radial.stiffnessAsymmetry": a, "radial1.restLengthChange": d1,
                       "radial2.restLengthChange": d2})
    l_re, kr = p["radial.restLength"], rm.derived(p)["radial.stiffness"]
    assert rm.stretches(p, 0.0, 0.0)[:2] == pytest.approx([-d1, -d2], rel=1e-12, abs=1e-18)
    f = rm.forces(p, np.zeros(5))
    for name, sign, d in (("force.radial1.x", -1.0, d1), ("force.radial2.x", 1.0, d2)):
        k = (1.0 - sign * a) * 0.5 * kr * l_re / (l_re + d)
        expected = sign * p["radial.xFactor"] * k * max(-d, 0.0)
        assert f[name] == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_reference_x_drag_anti_damps_below_rest_point():
    """MODEL.md 4: in the reference the x-drag is along +vx while y < 0."""
    f = rm.forces(rm.parameters(), (0.0, 0.3, -5e-3, 0.0))
    assert f["force.webDrag.x"] > 0.0 and f["force.spiderDrag.x"] > 0.0


@pytest.mark.parametrize("velocity", [(0.3, -0.7), (-0.5, 0.2)])
def test_drag_opposing_velocity_is_antiparallel(velocity):
    p = rm.parameters({"formulation.dragOpposesVelocity": True})
    vx, vy = velocity
    f = rm.forces(p, (1e-4, vx, -5e-3, vy))
    drag = np.array([f["force.webDrag.x"] + f["force.spiderDrag.x"],
                     f["force.webDrag.y"] + f["force.spiderDrag.y"]])
    c = rm.derived(p)
    speed = np.hypot(vx, vy)
    expected = -(0.5 * c["web.dragCoefficient"]
                 + c["spider.quadraticDragCoefficient"] * speed) * np.array(velocity)
    np.testing.assert_allclose(drag, expected, rtol=1e-14)


def test_signed_quadratic_drag_opposes_negative_velocity():
    state = (0.0, 0.0, 3e-3, -0.6)
    unsigned = rm.forces(rm.parameters(), state)["force.spiderDrag.y"]
    signed = rm.forces(rm.parameters({"formulation.signedQuadraticDrag": True}),
                       state)["force.spiderDrag.y"]
    assert unsigned < 0.0 < signed
    assert signed == pytest.approx(-unsigned, rel=1e-14)


def test_spider_holds_still_until_release_time():
    release = 0.01
    p = rm.parameters({"release.time": release})
    held = rm.simulate(p, GRID)
    before = GRID < release
    assert np.array_equal(held.states[before], np.tile(rm.initial_state(p), (before.sum(), 1)))
    shift = int(round(release / 1e-4))
    diff = np.abs(held.states[shift:] - _trajectory().states[:-shift])
    assert diff[:, [0, 2]].max() < 1e-12
    assert held.peak_time == pytest.approx(_trajectory().peak_time, abs=1e-9)


def _modes(state):
    """(ωn, ζ) of the eigenvalue pairs of the 4×4 mechanical Jacobian at ``state`` (Sim 1)."""
    jac = rm.jacobian_fd(rm.parameters(), state, (1e-10, 1e-8, 1e-10, 1e-8))[:4]
    eig = np.linalg.eigvals(jac)
    return eig, np.abs(eig), -eig.real / np.abs(eig)


def test_linearisation_at_release_matches_model_md():
    """MODEL.md 7: y-like mode ωn ≈ 290 rad/s, ζ ≈ 0.12; the x-like mode has ζ < 0."""
    _, wn, zeta = _modes(rm.initial_state(rm.parameters()))
    y_mode = np.argmin(np.abs(wn - 290.0))
    assert wn[y_mode] == pytest.approx(290.0, abs=1.0)
    assert zeta[y_mode] == pytest.approx(0.12, abs=0.005)
    assert np.sum(zeta < 0.0) == 2


def test_linearisation_above_rest_point_matches_model_md():
    """MODEL.md 7: just above the rest point the y-mode has ωn ≈ 169 rad/s, ζ ≈ 0.22."""
    _, wn, zeta = _modes((0.0, 0.0, 1e-5, 0.0, 0.0))
    y_mode = np.argmin(np.abs(wn - 169.0))
    assert wn[y_mode] == pytest.approx(169.0, abs=1.0)
    assert zeta[y_mode] == pytest.approx(0.22, abs=0.005)


def test_linearisation_below_rest_point_is_overdamped():
    """MODEL.md 7: just below the rest point the y-motion has real poles near −75 s⁻¹ and 0."""
    eig, _, _ = _modes((0.0, 0.0, -1e-5, 0.0, 0.0))
    real = np.sort(eig[np.abs(eig.imag) < 1e-9].real)
    assert real.size == 2
    assert real[0] == pytest.approx(-75.0, abs=1.0)
    assert abs(real[1]) < 1.0
