"""Tests of slingctl.trim: the equilibrium under constant inputs, checked against the
independent reference model's forces, and the operating point it makes (issue 25 item 5)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reference_model as rm
from slingctl.errors import SlingctlError
from slingctl.iomodel import io_model_at
from slingctl.linearise import EQUILIBRIUM
from slingctl.parameters import PRESETS
from slingctl.sinetest import preloaded_point
from slingctl.trim import trim

FORMULATIONS = {"reference": {}, "consistent": dict(PRESETS["consistent"])}
#: Forces of the trim tests, N: up to 20 times the weight-free pre-load of the README (0.2 mN)
#: upwards, and the radials' cubic stiffness holds a few tens of uN downwards within 1 m.
FORCE = st.floats(-4e-5, 4e-3).filter(lambda f: abs(f) > 1e-7)


@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(formulation=st.sampled_from(sorted(FORMULATIONS)), force_y=FORCE,
       force_x=st.one_of(st.just(0.0), st.floats(-2e-4, 2e-4)))
def test_the_trim_state_balances_the_reference_models_forces(fmu_paths, formulation, force_y,
                                                             force_x):
    """At the trim state the independent Python reference model's line and drag forces (at
    rest, only the lines) cancel the constant input force, both components, to 1e-9 of the
    force; the co-simulation's release values sit there."""
    values = FORMULATIONS[formulation]
    inputs = {"input.force.y": force_y} | ({"input.force.x": force_x} if force_x else {})
    held, state = trim(values, inputs, fmu=fmu_paths[2])
    assert state[1] == state[3] == 0.0
    assert (held["release.x0"], held["release.y0"]) == (state[0], state[2])
    assert held["release.time"] == 0.0 and held["input.force.y"] == force_y
    p = rm.parameters(values)
    forces = rm.rhs(p, np.r_[state, 0.0])[[1, 3]] * p["spider.mass"]
    scale = math.hypot(force_x, force_y)
    assert abs(forces[0] + force_x) <= 1e-9 * scale
    assert abs(forces[1] + force_y) <= 1e-9 * scale
    if force_x == 0.0:          # a sideways force larger than force_y may hold it below rest
        assert (state[2] > 0.0) == (force_y > 0.0)


def test_a_trim_point_is_an_equilibrium_and_the_pre_load_is_one(fmu_paths):
    """`preloaded_point` is the trim under input.force.y alone, and its model is an
    equilibrium (velocities zero, accelerations within the tolerance), not a snapshot."""
    values, state = preloaded_point({}, 2e-4, fmu=fmu_paths[2])
    held, trimmed = trim({"release.x0": 0.0}, {"input.force.y": 2e-4}, fmu=fmu_paths[2])
    np.testing.assert_array_equal(state, trimmed)
    assert values == held
    assert state[2] == pytest.approx(4.318e-3, abs=1e-6)
    model = io_model_at(state, values, fmu=fmu_paths[2])
    assert model.kind == EQUILIBRIUM and model.note == ""


def test_reeling_in_pulls_the_spider_down_by_about_the_line_it_reels(fmu_paths):
    """Reeling in 1 mm of a taut line lowers the rest point by nearly 1 mm (the tension line is
    the stiff spring near the rest point, the radials' y-stiffness only cubic)."""
    _, state = trim({}, {"input.tensionRestLengthChange": -1e-3}, fmu=fmu_paths[2])
    assert -1e-3 < state[2] < -0.95e-3


@pytest.mark.parametrize("inputs, message", [
    ({}, "at least one constant input"),
    ({"input.force.z": 1.0}, "unknown input 'input.force.z'"),
    ({"input.force.y": math.nan}, "must be a finite number"),
    ({"input.force.y": -5.0}, "no equilibrium within 1 m"),
])
def test_bad_trims_raise(fmu_paths, inputs, message):
    with pytest.raises(SlingctlError, match=message):
        trim({}, inputs, fmu=fmu_paths[2])
