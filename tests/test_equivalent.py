"""Tests of slingctl.equivalent: exact recovery on synthetic second-order launches, the Sim 1
and field damping ratios of MODEL.md section 7, the bilinear estimate and the NaN notes."""

import math
import re

import control
import numpy as np
import pytest

from slingctl.equivalent import (CRITICAL_BAND, LEAST_SQUARES_MAX_ZETA, SecondOrderEstimate,
                                 _step_response_gradient, equivalent_second_order,
                                 second_order_step_response)
from slingctl.errors import SlingctlError
from slingctl.fielddata import default_field_data_path, load_field_data
from slingctl.linearise import linearise
from slingctl.simulator import Simulator
from slingctl.trajectory import Trajectory

METHODS = ["overshoot", "log-decrement", "least-squares", "bilinear"]
Y0 = -0.012
ZETA, WN = 0.35, 160.0


def synthetic_launch(zeta, wn, *, dt=1e-5, stop=0.2, release=0.0):
    """A launch from Y0 to 0 that is exactly the step response of a second-order system,
    computed by python-control (independent of slingctl.equivalent)."""
    t = np.arange(round(stop / dt) + 1) * dt
    _, s = control.step_response(control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2]), T=t)
    held = np.arange(round(release / dt)) * dt
    time = np.r_[held, release + t]
    y = np.r_[np.full(held.size, Y0), Y0 - Y0 * s]
    return Trajectory(time=time, values={"position.y": y}, release_time=release)


def by_method(estimates):
    assert [e.method for e in estimates] == METHODS
    return {e.method: e for e in estimates}


@pytest.mark.parametrize("zeta", [0.0, 0.5, 1.0, 2.5])
def test_step_response_matches_python_control(zeta):
    t = np.linspace(0.0, 0.1, 501)
    _, expected = control.step_response(control.tf([WN**2], [1.0, 2 * zeta * WN, WN**2]), T=t)
    np.testing.assert_allclose(second_order_step_response(t, zeta, WN), expected, atol=1e-12)


def test_overshoot_estimate_is_exact_on_a_second_order_launch():
    e = by_method(equivalent_second_order(synthetic_launch(ZETA, WN)))["overshoot"]
    assert e.zeta == pytest.approx(ZETA, rel=1e-6)
    assert e.wn == pytest.approx(WN, rel=1e-6)


@pytest.mark.parametrize("zeta", [0.0, 0.35, 1.0 - 0.3 * CRITICAL_BAND, 1.0,
                                  1.0 + 0.3 * CRITICAL_BAND, 1.0 + 3 * CRITICAL_BAND, 1.5])
def test_fit_gradient_matches_central_differences(zeta):
    """The fit's analytic gradient against central differences of the response itself, on
    each side of and inside the critically damped band (to 2e-6 of the column's largest entry,
    which covers the band's limit form)."""
    t, h = np.linspace(0.0, 0.05, 401), 1e-6
    numeric = np.column_stack([
        (second_order_step_response(t, zeta + h, WN) - second_order_step_response(t, zeta - h, WN))
        / (2 * h),
        (second_order_step_response(t, zeta, WN * (1 + h))
         - second_order_step_response(t, zeta, WN * (1 - h))) / (2 * WN * h)])
    analytic = _step_response_gradient(t, zeta, WN)
    for column in range(2):
        scale = np.abs(numeric[:, column]).max()
        np.testing.assert_allclose(analytic[:, column], numeric[:, column], rtol=0,
                                   atol=2e-6 * scale)


def test_fit_of_a_growing_oscillation_stops_at_zero_damping():
    """The unbounded optimum (zeta = -0.05) is not a damped system: the bounded fit's is at
    zeta = 0."""
    e = by_method(equivalent_second_order(synthetic_launch(-0.05, WN, stop=0.05)))
    assert e["least-squares"].zeta == pytest.approx(0.0, abs=1e-12)
    assert 0.5 * WN < e["least-squares"].wn < 2 * WN


def test_fit_of_a_first_order_lag_gives_its_time_constant_not_zeta():
    """A pure exponential creep is the limit zeta -> inf: the fit stops at its bound and
    reports the lag's time constant instead of an arbitrary zeta and wn."""
    tau = 0.02
    t = np.linspace(0.0, 0.2, 801)
    lag = Trajectory(time=t, values={"position.y": Y0 * np.exp(-t / tau)}, release_time=0.0)
    e = by_method(equivalent_second_order(lag))["least-squares"]
    assert math.isnan(e.zeta) and math.isnan(e.wn)
    shown = re.match(r"the record creeps like a first-order lag \(time constant ([\d.]+) ms\)",
                     e.note)
    assert float(shown.group(1)) == pytest.approx(tau * 1e3, rel=0.02)
    assert f"bound zeta = {LEAST_SQUARES_MAX_ZETA:g}" in e.note


def test_least_squares_fit_recovers_zeta_and_wn():
    e = by_method(equivalent_second_order(synthetic_launch(ZETA, WN)))["least-squares"]
    assert e.zeta == pytest.approx(ZETA, rel=1e-6)
    assert e.wn == pytest.approx(WN, rel=1e-6)
    assert "rms residual 0.00 %" in e.note


def test_samples_held_before_the_release_are_ignored():
    e = by_method(equivalent_second_order(synthetic_launch(ZETA, WN, release=0.01)))
    assert e["overshoot"].wn == pytest.approx(WN, rel=1e-6)
    assert e["least-squares"].zeta == pytest.approx(ZETA, rel=1e-6)


def test_log_decrement_recovers_zeta_over_several_cycles():
    e = by_method(equivalent_second_order(synthetic_launch(0.1, WN, stop=0.3)))["log-decrement"]
    assert e.zeta == pytest.approx(0.1, rel=1e-4)
    assert e.wn == pytest.approx(WN, rel=1e-4)


def test_overdamped_launch_has_no_overshoot_or_decrement_estimate():
    e = by_method(equivalent_second_order(synthetic_launch(1.5, WN)))
    for method in ("overshoot", "log-decrement"):
        assert math.isnan(e[method].zeta) and math.isnan(e[method].wn)
    assert "no overshoot" in e["overshoot"].note
    assert "only 0 peak(s)" in e["log-decrement"].note
    assert e["least-squares"].zeta == pytest.approx(1.5, rel=1e-6)


def test_bilinear_needs_operating_points():
    e = by_method(equivalent_second_order(synthetic_launch(ZETA, WN)))["bilinear"]
    assert math.isnan(e.zeta) and math.isnan(e.wn)
    assert "needs the operating points" in e.note and "measured record has none" in e.note


@pytest.fixture(scope="module")
def sim1(fmu_paths):
    with Simulator(fmu_paths[2]) as sim:
        trajectory = sim.launch(preset="sim1")
    return trajectory, linearise(trajectory=trajectory, fmu=fmu_paths[2])


def test_sim1_equivalent_damping(sim1):
    """Sim 1's ~25 % overshoot gives zeta ~ 0.40 (MODEL.md section 7); the bilinear estimate
    combines the mid-launch and above-rest y-modes."""
    trajectory, points = sim1
    e = by_method(equivalent_second_order(trajectory, operating_points=points))
    assert e["overshoot"].zeta == pytest.approx(0.40, abs=0.03)
    assert e["least-squares"].zeta == pytest.approx(0.40, abs=0.05)
    w1, w2 = (next(p for p in points if p.name == n).mode("y").wn
              for n in ("mid-launch", "above rest"))
    assert e["bilinear"].wn == pytest.approx(2 * w1 * w2 / (w1 + w2), rel=1e-12)
    assert 0.0 < e["bilinear"].zeta < 1.0
    assert all(isinstance(x, SecondOrderEstimate) and x.applies for x in e.values())


def test_field_data_equivalent_damping():
    """The field launch's 17.93 % overshoot gives zeta ~ 0.48 (final value: last sample)."""
    field = load_field_data(default_field_data_path())
    e = by_method(equivalent_second_order(field, final_value=None, convention="on-sample"))
    assert e["overshoot"].zeta == pytest.approx(0.4798, abs=5e-4)
    assert "17.93 %" in e["overshoot"].note
    assert math.isfinite(e["log-decrement"].zeta)


def test_least_squares_rms_is_the_fits_residual(sim1):
    """The least-squares estimate carries its fit's rms residual (a fraction of the step),
    recomputed here from python-control's step response of the fitted system; the other
    methods have none."""
    trajectory, points = sim1
    e = by_method(equivalent_second_order(trajectory, operating_points=points))
    fit = e["least-squares"]
    free = trajectory.time >= trajectory.release_time
    t, y = trajectory.time[free] - trajectory.release_time, trajectory.y[free]
    _, s = control.step_response(control.tf([fit.wn**2], [1.0, 2 * fit.zeta * fit.wn,
                                                          fit.wn**2]), T=t)
    residual = (y[0] - y[0] * s - y) / abs(y[0])
    assert fit.rms == pytest.approx(math.sqrt(np.mean(residual**2)), rel=1e-6)
    assert 0.0 < fit.rms < 0.2
    assert all(math.isnan(e[m].rms) for m in ("overshoot", "log-decrement", "bilinear"))


def test_bad_input_raises_slingctl_error():
    with pytest.raises(SlingctlError, match="Trajectory or FieldTrajectory"):
        equivalent_second_order(np.zeros(10))
    with pytest.raises(SlingctlError, match="finite"):
        equivalent_second_order(synthetic_launch(ZETA, WN), final_value=math.inf)
