"""Tests of slingctl.metrics: analytic second-order values, agreement with
control.step_info, the field launch of MODEL.md section 5, NaN reasons."""

import math
from dataclasses import FrozenInstanceError, fields
from pathlib import Path

import control
import numpy as np
import pytest
from scipy.optimize import brentq

from slingctl.fielddata import load_field_data
from slingctl.metrics import (
    CONVENTIONS,
    StepMetrics,
    log_decrement_zeta,
    second_order_overshoot,
    second_order_peak_time,
    step_metrics,
    zeta_from_overshoot,
)

DATA_DIR = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
FIELD_FILES = ("TCR71A_kinematics.csv", "TCR71A_Kinematics.mat")


def second_order_step(t, zeta, wn):
    """Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), 0 < zeta < 1."""
    wd = wn * math.sqrt(1.0 - zeta**2)
    phi = math.acos(zeta)
    return 1.0 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1.0 - zeta**2)


def assert_reasons_match_nans(m):
    """Every NaN field has a reason and every reason belongs to a NaN field."""
    nan_fields = {f.name for f in fields(m)
                  if isinstance(getattr(m, f.name), float) and math.isnan(getattr(m, f.name))}
    assert set(m.reasons) == nan_fields
    assert all(isinstance(text, str) and text for text in m.reasons.values())


def assert_printed(value, printed):
    """``value`` rounds to the printed number (half a unit of its last digit)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    assert abs(value - float(printed)) <= 0.5 * 10.0**-decimals + 1e-12, (value, printed)


# --- analytic second-order helpers -------------------------------------------------

def test_second_order_overshoot_values():
    assert second_order_overshoot(0.5) == pytest.approx(math.exp(-math.pi / math.sqrt(3)),
                                                        rel=1e-15)
    assert second_order_overshoot(0.0) == 1.0
    assert second_order_overshoot(1.0) == 0.0
    assert second_order_overshoot(2.0) == 0.0
    np.testing.assert_allclose(second_order_overshoot([0.5, 1.5]),
                               [math.exp(-math.pi / math.sqrt(3)), 0.0], rtol=1e-15)


def test_second_order_peak_time_values():
    assert second_order_peak_time(0.6, 10.0) == pytest.approx(math.pi / 8.0, rel=1e-15)
    assert second_order_peak_time(1.0, 10.0) == math.inf
    with pytest.raises(ValueError, match="wn"):
        second_order_peak_time(0.5, 0.0)
    with pytest.raises(ValueError, match="zeta"):
        second_order_overshoot(-0.1)


@pytest.mark.parametrize("zeta", [0.01, 0.12, 0.4, 0.48, 0.7, 0.99])
def test_zeta_from_overshoot_inverts_overshoot(zeta):
    assert zeta_from_overshoot(second_order_overshoot(zeta)) == pytest.approx(zeta, rel=1e-12)


def test_zeta_from_overshoot_field_and_limits():
    assert zeta_from_overshoot(0.1793) == pytest.approx(0.48, abs=0.005)  # MODEL.md 7
    assert zeta_from_overshoot(0.0) == 1.0
    for bad in (-0.1, 1.0, 1.5):
        with pytest.raises(ValueError, match="overshoot"):
            zeta_from_overshoot(bad)


@pytest.mark.parametrize("zeta", [0.05, 0.2, 0.48])
def test_log_decrement_recovers_zeta(zeta):
    wn = 3.0
    wd = wn * math.sqrt(1 - zeta**2)
    extrema_times = np.arange(1, 7) * math.pi / wd  # peak, trough, peak, ...
    amplitudes = np.abs(second_order_step(extrema_times, zeta, wn) - 1.0)
    assert log_decrement_zeta(amplitudes[::2]) == pytest.approx(zeta, rel=1e-9)
    assert log_decrement_zeta(amplitudes, half_period=True) == pytest.approx(zeta, rel=1e-9)


def test_log_decrement_growing_oscillation_is_negative_and_bad_input_raises():
    assert log_decrement_zeta([1.0, 2.0]) < 0
    with pytest.raises(ValueError, match="at least 2"):
        log_decrement_zeta([1.0])
    with pytest.raises(ValueError, match="positive"):
        log_decrement_zeta([1.0, 0.0])


# --- dense analytic responses -------------------------------------------------------

@pytest.mark.parametrize("zeta, wn", [(0.12, 290.0), (0.3, 1.0), (0.48, 150.0), (0.7, 20.0)])
def test_interpolated_matches_analytic_second_order(zeta, wn):
    tp = math.pi / (wn * math.sqrt(1 - zeta**2))
    t = np.linspace(0.0, 12.0 / (zeta * wn), 400_001)  # past the 2 % settling time
    y = second_order_step(t, zeta, wn)
    m = step_metrics(t, y, final_value=1.0, settling_band=0.02, convention="interpolated")

    assert m.peak_time == pytest.approx(second_order_peak_time(zeta, wn), rel=1e-6)
    assert m.overshoot == pytest.approx(second_order_overshoot(zeta), rel=1e-6)
    assert m.peak == pytest.approx(1.0 + second_order_overshoot(zeta), rel=1e-6)

    def f(level):
        return lambda s: second_order_step(np.array(s), zeta, wn) - level
    t10, t90 = brentq(f(0.1), 0.0, tp), brentq(f(0.9), 0.0, tp)
    assert m.rise_start_time == pytest.approx(t10, rel=1e-6)
    assert m.rise_time == pytest.approx(t90 - t10, rel=1e-6)

    # settling: last exit from the 2 % band, refined on the exact response
    outside = np.flatnonzero(np.abs(y - 1.0) >= 0.02)[-1]
    edge = math.copysign(0.02, y[outside] - 1.0)
    ts = brentq(f(1.0 + edge), t[outside], t[outside + 1])
    assert m.settling_time_relative == pytest.approx(ts, rel=1e-6)
    assert_reasons_match_nans(m)


def test_on_sample_dense_within_one_sample_of_analytic():
    zeta, wn = 0.48, 150.0
    t = np.linspace(0.0, 0.5, 1_000_001)
    h = t[1] - t[0]
    m = step_metrics(t, second_order_step(t, zeta, wn), final_value=1.0, convention="on-sample")
    assert abs(m.peak_time - second_order_peak_time(zeta, wn)) <= h
    assert m.overshoot == pytest.approx(second_order_overshoot(zeta), rel=1e-6)


def test_paper_rule_takes_first_extremum_inside_band():
    # zeta = 0.3: extrema after the peak at 1 - OS^2 = 0.862 and 1 + OS^3 = 1.051;
    # with a band of 0.1 the trough is outside, the second peak (3 tp) inside.
    zeta, wn = 0.3, 2.0
    tp = second_order_peak_time(zeta, wn)
    t = np.linspace(0.0, 30.0, 300_001)
    y = second_order_step(t, zeta, wn)
    m = step_metrics(t, y, final_value=1.0, absolute_band=0.1)
    assert m.settling_time_paper == pytest.approx(3 * tp, rel=1e-6)
    m = step_metrics(t, y, final_value=1.0, absolute_band=0.2)
    assert m.settling_time_paper == pytest.approx(2 * tp, rel=1e-6)


def test_offset_negative_step_and_t0():
    # Model-run style: released at y0 = -0.012, rest point 0; then mirrored.
    zeta, wn = 0.4, 170.0
    t = np.linspace(-0.01, 0.2, 100_001)
    shape = second_order_step(np.clip(t, 0.0, None), zeta, wn)
    up = step_metrics(t, -0.012 + 0.012 * shape, final_value=0.0, t0=0.0)
    down = step_metrics(t, 0.5 - 0.012 * shape, final_value=0.5 - 0.012, t0=0.0)
    assert up.step == pytest.approx(0.012, rel=1e-12)
    assert up.initial_value == -0.012 and up.final_value == 0.0
    assert up.peak == pytest.approx(0.012 * (1 + second_order_overshoot(zeta)), rel=1e-6)
    assert up.peak_time == pytest.approx(second_order_peak_time(zeta, wn), rel=1e-6)
    assert down.step == pytest.approx(-0.012, rel=1e-12)
    assert down.peak == pytest.approx(-up.peak, rel=1e-12)
    for name in ("rise_time", "peak_time", "overshoot", "settling_time_relative",
                 "settling_time_absolute", "settling_time_paper"):
        assert getattr(down, name) == pytest.approx(getattr(up, name), rel=1e-9), name


# --- conventions on a hand-computed record -----------------------------------------

HAND_T = np.arange(7.0)
HAND_Y = np.array([0.0, 0.05, 0.5, 0.95, 1.2, 1.05, 1.0])


def test_on_sample_convention_by_hand():
    m = step_metrics(HAND_T, HAND_Y, convention="on-sample", absolute_band=0.1)
    assert (m.rise_start_time, m.rise_end_time, m.rise_time) == (2.0, 3.0, 1.0)
    assert (m.peak, m.peak_time) == (1.2, 4.0)
    assert m.overshoot == pytest.approx(0.2, abs=1e-15)
    assert m.overshoot_percent == pytest.approx(20.0, abs=1e-12)
    assert m.settling_time_relative == 6.0  # first sample after the last one outside 2 %
    assert m.settling_time_absolute == 5.0  # 1.2 is outside +-0.1, 1.05 inside
    assert math.isnan(m.settling_time_paper)  # no extremum after the peak
    assert "no local extremum" in m.reasons["settling_time_paper"]


def test_interpolated_convention_by_hand():
    m = step_metrics(HAND_T, HAND_Y, convention="interpolated")
    assert m.rise_start_time == pytest.approx(1 + 0.05 / 0.45, abs=1e-12)
    assert m.rise_end_time == pytest.approx(2 + 0.4 / 0.45, abs=1e-12)
    assert m.peak_time == pytest.approx(4.125, abs=1e-12)  # vertex of the parabola
    assert m.peak == pytest.approx(1.203125, abs=1e-12)
    assert m.settling_time_relative == pytest.approx(5.6, abs=1e-12)  # 0.05 -> 0 crosses 0.02


def test_sample_on_band_edge_counts_as_outside():
    # |y - y_eq| == band exactly (binary-exact numbers): outside, as in step_info
    t, y = np.arange(5.0), np.array([0.0, 1.25, 1.0, 1.0, 1.0])
    m = step_metrics(t, y, settling_band=0.25, convention="on-sample")
    assert m.settling_time_relative == 2.0
    assert control.step_info(y, T=t, SettlingTimeThreshold=0.25)["SettlingTime"] == 2.0


def test_paper_rule_plateau_extremum_is_its_first_sample():
    t, y = np.arange(7.0), np.array([0.0, 1.5, 1.2, 0.9, 0.9, 1.0, 1.0])
    m = step_metrics(t, y, absolute_band=0.2, convention="on-sample")
    assert m.settling_time_paper == 3.0


# --- agreement with control.step_info ----------------------------------------------

SYSTEMS = {
    "second order zeta 0.3": control.tf([4.0], [1.0, 1.2, 4.0]),
    "second order zeta 0.7": control.tf([100.0], [1.0, 14.0, 100.0]),
    "third order with zero": control.tf([2.0, 4.0], [1.0, 1.8, 5.6, 4.0]),
    "negative gain": control.tf([-3.0], [1.0, 1.0, 1.0]),
    "non-minimum phase": control.tf([-1.0, 1.0], [1.0, 1.0, 1.0]),
}


@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("given_final", [False, True])
def test_on_sample_agrees_with_control_step_info(name, given_final):
    sys = SYSTEMS[name]
    t, y = control.step_response(sys, T=np.linspace(0.0, 30.0, 30_001))
    final = float(sys.dcgain()) if given_final else None
    ref = control.step_info(y, T=t, yfinal=final)  # response data: yfinal default y[-1]
    m = step_metrics(t, y, final_value=final, convention="on-sample")
    tol = dict(rel=1e-12, abs=1e-12)
    assert m.rise_time == pytest.approx(ref["RiseTime"], **tol)
    assert abs(m.peak) == pytest.approx(ref["Peak"], **tol)  # step_info: max |y|
    assert m.peak_time == pytest.approx(ref["PeakTime"], **tol)
    assert m.overshoot_percent == pytest.approx(ref["Overshoot"], **tol)
    assert m.undershoot_percent == pytest.approx(ref["Undershoot"], **tol)
    assert m.settling_time_relative == pytest.approx(ref["SettlingTime"], **tol)
    assert m.final_value == pytest.approx(ref["SteadyStateValue"], **tol)


def test_step_info_times_are_absolute_our_times_from_t0():
    # step_info reports PeakTime and SettlingTime as entries of T, not from T[0];
    # step_metrics measures from t0 (default t[0]), so pass t0 = 0 to compare.
    sys = SYSTEMS["second order zeta 0.3"]
    t, y = control.step_response(sys, T=np.linspace(0.0, 30.0, 30_001))
    shifted = t + 1.0
    ref = control.step_info(y, T=shifted)
    absolute = step_metrics(shifted, y, convention="on-sample", t0=0.0)
    relative = step_metrics(shifted, y, convention="on-sample")
    assert absolute.peak_time == pytest.approx(ref["PeakTime"], rel=1e-12)
    assert absolute.settling_time_relative == pytest.approx(ref["SettlingTime"], rel=1e-12)
    assert relative.peak_time == pytest.approx(ref["PeakTime"] - 1.0, rel=1e-12)
    assert relative.rise_time == pytest.approx(ref["RiseTime"], rel=1e-12)


# --- the field launch (MODEL.md section 5) -----------------------------------------

@pytest.fixture(scope="module", params=FIELD_FILES)
def field(request):
    return load_field_data(DATA_DIR / request.param)


def test_field_on_sample_reproduces_table_2(field):
    m = step_metrics(field.t, field.y, convention="on-sample")
    assert_printed(m.rise_time * 1e3, "9.46")
    assert_printed(m.peak * 1e3, "14.58")
    assert_printed(m.peak_time * 1e3, "20.81")
    assert_printed(m.overshoot_percent, "17.93")
    assert_printed(m.settling_time_paper * 1e3, "37.84")
    assert_printed(m.settling_time_absolute * 1e3, "23.65")
    assert m.reasons == {}


def test_field_interpolated_values(field):
    m = step_metrics(field.t, field.y, convention="interpolated")
    assert_printed(m.rise_time * 1e3, "9.84")
    assert_printed(m.peak * 1e3, "14.587")
    assert_printed(m.peak_time * 1e3, "20.52")
    assert_printed(m.settling_time_paper * 1e3, "37.85")
    assert m.reasons == {}


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_field_csv_and_mat_agree(convention):
    trajectories = [load_field_data(DATA_DIR / name) for name in FIELD_FILES]
    csv_m, mat_m = (step_metrics(f.t, f.y, convention=convention) for f in trajectories)
    # The CSV holds the .mat values to 10 significant digits (about 5e-12 m apart).
    for name, value in csv_m.to_dict().items():
        if isinstance(value, float):
            assert getattr(mat_m, name) == pytest.approx(value, rel=1e-7, abs=1e-12), name


# --- metrics that do not exist -------------------------------------------------------

def test_never_reaches_90_percent():
    t = np.linspace(0.0, 1.0, 1001)
    m = step_metrics(t, 1.0 - np.exp(-t), final_value=1.0)
    assert math.isnan(m.rise_time) and math.isnan(m.rise_end_time)
    assert m.rise_start_time == pytest.approx(-math.log(0.9), abs=1e-6)  # h**2, h = 1e-3
    assert "90%" in m.reasons["rise_time"] and "63.2%" in m.reasons["rise_end_time"]
    assert_reasons_match_nans(m)


def test_never_settles():
    t = np.linspace(0.0, 30.0, 30_001)
    m = step_metrics(t, 1.0 - np.exp(-0.05 * t) * np.cos(t), final_value=1.0)
    for name in ("settling_time_relative", "settling_time_absolute", "settling_time_paper"):
        assert math.isnan(getattr(m, name))
    assert "never settles" in m.reasons["settling_time_relative"]
    assert "none of the" in m.reasons["settling_time_paper"]
    assert not math.isnan(m.peak_time)
    assert_reasons_match_nans(m)


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_ramp_has_no_extremum_after_peak(convention):
    t = np.linspace(0.0, 1.0, 101)
    m = step_metrics(t, 2.0 * t, convention=convention)
    assert m.peak_time == pytest.approx(1.0) and m.overshoot == 0.0
    assert math.isnan(m.settling_time_paper)
    assert "no local extremum after the main peak" in m.reasons["settling_time_paper"]
    assert_reasons_match_nans(m)


def test_zero_step_gives_nan_everywhere_with_reason():
    t = np.linspace(0.0, 1.0, 11)
    m = step_metrics(t, np.full_like(t, 3.0))
    assert m.step == 0.0 and m.final_value == 3.0
    assert "zero step" in m.reasons["peak"]
    assert_reasons_match_nans(m)
    assert len(m.reasons) == 10


# --- the result object and bad input -------------------------------------------------

def test_step_metrics_is_frozen_and_dict_is_plain():
    m = step_metrics(HAND_T, HAND_Y)
    assert isinstance(m, StepMetrics)
    with pytest.raises(FrozenInstanceError):
        m.peak = 0.0
    with pytest.raises(TypeError):
        m.reasons["peak"] = "x"
    d = m.to_dict()
    assert d["convention"] == "interpolated" and isinstance(d["reasons"], dict)
    assert d["overshoot_percent"] == pytest.approx(100 * d["overshoot"])


@pytest.mark.parametrize("t, y, kwargs, match", [
    ([0, 1, 2], [0, 1], {}, "same length"),
    ([0, 1], [0, 1], {}, "at least 3"),
    ([0, 2, 1], [0, 1, 1], {}, "strictly increasing"),
    ([0, 1, 2], [0, np.nan, 1], {}, "finite"),
    ([0, 1, 2], [0, 1, 1], {"convention": "stepinfo"}, "convention"),
    ([0, 1, 2], [0, 1, 1], {"rise_limits": (0.9, 0.1)}, "rise_limits"),
    ([0, 1, 2], [0, 1, 1], {"settling_band": 0.0}, "settling_band"),
    ([0, 1, 2], [0, 1, 1], {"final_value": np.inf}, "final_value"),
])
def test_bad_input_raises(t, y, kwargs, match):
    with pytest.raises(ValueError, match=match):
        step_metrics(t, y, **kwargs)
