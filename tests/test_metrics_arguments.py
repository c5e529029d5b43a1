"""Every argument of every public function of slingctl.metrics is checked (a ValueError naming
it, never a silent NaN or a TypeError from inside numpy), and any representable response is
measured: random valid and invalid inputs (hypothesis), against python-control's step_info where
the two are comparable, and against the same response in another unit."""

import math
from dataclasses import fields

import control
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from slingctl.metrics import (CONVENTIONS, both_conventions, event_metrics, local_extrema,
                              log_decrement_zeta, second_order_overshoot,
                              second_order_peak_time, step_metrics, zeta_from_overshoot)

T = np.linspace(0.0, 1.0, 41)
Y = 1.0 - np.exp(-5 * T) * np.cos(12 * T)  # rises, overshoots, settles
EVENTS = {"rise_start": 0.01, "rise_end": 0.05, "peak_time": 0.08, "settling_relative": 0.3,
          "settling_absolute": 0.2, "settling_paper": 0.25, "peak": 1.2, "minimum": 0.0,
          "extrema_after_peak": 3}

#: Values no numeric argument accepts (each is refused by every one of them).
NOT_NUMBERS = [True, False, "1e-3", "0.5", None, 1j, [0.1], b"1", float("nan")]
NON_FINITE = [float("inf"), -float("inf"), float("nan"), 10**400]

#: function, its valid keyword arguments (the positional ones by name), and for each argument
#: the values it must refuse beyond NOT_NUMBERS and NON_FINITE (which apply to the numeric ones).
CASES = {
    "step_metrics": (step_metrics, {"t": T, "y": Y}, {
        "t": [[0, 1], [[0, 1, 2]], [0, 2, 1], ["a", "b", "c"], [True, False, True]],
        "y": [Y[:3], ["a"] * len(T), [True] * len(T)],
        "final_value": [],
        "rise_limits": [(0.9, 0.1), (-0.1, 0.9), (0.1, 1.5), (0.1,), "ab", (True, 0.9),
                        (0.1, "0.9"), 0.5, (0.1, float("nan"))],
        "settling_band": [0.0, -0.02, 1.0, 2.0],
        "absolute_band": [0.0, -1e-3],
        "convention": ["stepinfo", "", None, ["on-sample"], 1],
        "t0": []}),
    "event_metrics": (event_metrics, {"events": EVENTS, "initial_value": -0.012,
                                      "final_value": 0.0}, {
        "events": [{}, {**EVENTS, "peak": float("nan")}, {**EVENTS, "peak_time": "0.1"},
                   {**EVENTS, "rise_end": float("inf")}, {**EVENTS, "extrema_after_peak": -1},
                   {**EVENTS, "extrema_after_peak": 1.5}, [1, 2], "events",
                   {**EVENTS, "minimum": True}],
        "initial_value": [], "final_value": [], "t0": [],
        "rise_limits": [(0.9, 0.1), "ab"], "settling_band": [0.0, 1.0],
        "absolute_band": [0.0]}),
    "local_extrema": (local_extrema, {"r": [0.0, 1.0, 0.5, 0.7]}, {
        "r": [[[0.0, 1.0]], ["a", "b"], [True, False], [0.0, float("nan"), 1.0]]}),
    "second_order_overshoot": (second_order_overshoot, {"zeta": 0.3}, {"zeta": [-0.1]}),
    "second_order_peak_time": (second_order_peak_time, {"zeta": 0.3, "wn": 2.0}, {
        "zeta": [-0.1], "wn": [0.0, -1.0, 1e-320]}),
    "zeta_from_overshoot": (zeta_from_overshoot, {"overshoot": 0.2}, {
        "overshoot": [-0.1, 1.0, 2.0]}),
    "log_decrement_zeta": (log_decrement_zeta, {"peaks": [1.0, 0.5, 0.25]}, {
        "peaks": [[1.0], [1.0, 0.0], [1.0, -0.5], ["1", "0.5"], [True, True]],
        "half_period": ["no", 1, 0, None]}),
}
NUMBERS = {"final_value", "settling_band", "absolute_band", "t0", "initial_value",
           "rise_limits"}
ARRAYS = {"t", "y", "r", "peaks", "zeta", "wn", "overshoot"}  # the last three: float or array
NOT_ARRAYS = [True, "1e-3", None, 1j, b"1", [1j, 2j], [None, None, None]]
BAD = [(function, argument, value) for function, (_, _, arguments) in CASES.items()
       for argument, values in arguments.items()
       for value in values + (NOT_NUMBERS + NON_FINITE if argument in NUMBERS else [])
       + (NOT_ARRAYS + NON_FINITE if argument in ARRAYS else [])
       if not (argument in ("final_value", "t0") and value is None)]  # None: the default


def call(function: str, **changes):
    func, valid, _ = CASES[function]
    return func(**{**valid, **changes})


@pytest.mark.parametrize("function", CASES)
def test_the_valid_arguments_are_accepted(function):
    call(function)


@settings(max_examples=200, deadline=None)
@given(case=st.sampled_from(BAD))
def test_every_bad_argument_is_a_value_error_naming_it(case):
    function, argument, value = case
    with pytest.raises(ValueError) as error:
        call(function, **{argument: value})
    text = str(error.value)
    named = {"t": "t", "y": "y", "r": "r"}.get(argument, argument)
    if argument == "events":
        assert "events" in text
    elif argument in ("t", "y") and "same length" in text or "at least 3" in text:
        pass  # said of t and y together
    else:
        assert named in text, (function, argument, value, text)


def test_both_conventions_refuses_a_convention():
    with pytest.raises(ValueError, match="convention"):
        both_conventions(T, Y, convention="on-sample")


def assert_reasons_match_nans(m):
    nan_fields = {f.name for f in fields(m)
                  if isinstance(getattr(m, f.name), float) and math.isnan(getattr(m, f.name))}
    assert set(m.reasons) == nan_fields, (nan_fields, dict(m.reasons))
    for f in fields(m):
        value = getattr(m, f.name)
        assert not (isinstance(value, float) and math.isinf(value)), (f.name, value)


# values of 0 or at least 1e-6 in magnitude: 2**-300 times them stays a normal float
finite = st.floats(-1e6, 1e6).filter(lambda v: v == 0.0 or abs(v) >= 1e-6)


@st.composite
def responses(draw):
    """Random samples from 0 on a random increasing grid, with a random final value."""
    n = draw(st.integers(3, 40))
    steps = draw(st.lists(st.floats(1e-3, 10.0), min_size=n - 1, max_size=n - 1))
    t = np.concatenate([[0.0], np.cumsum(steps)])
    y = np.array([0.0] + draw(st.lists(finite, min_size=n - 1, max_size=n - 1)))
    # a final value not within 1e-3 of y(0) = 0 (a smaller step against samples of up to 1e6
    # is test_a_step_too_small_for_its_samples_is_refused)
    final = draw(st.one_of(st.none(), finite.filter(lambda v: abs(v) >= 1e-3)))
    return t, y, final


@settings(max_examples=200, deadline=None)
@given(sample=responses(), convention=st.sampled_from(CONVENTIONS),
       exponent=st.integers(-300, 300), t0=st.one_of(st.none(), finite))
def test_a_valid_response_in_any_unit_gives_the_same_metrics_and_no_unexplained_nan(
        sample, convention, exponent, t0):
    t, y, final = sample
    assume(final is not None or abs(y[-1]) >= 1e-3)
    m = step_metrics(t, y, final_value=final, convention=convention, t0=t0)
    assert_reasons_match_nans(m)
    # the same response in a unit 2**exponent times smaller: the same times and fractions
    scale = 2.0 ** exponent
    scaled = step_metrics(t, y * scale, final_value=None if final is None else final * scale,
                          convention=convention, t0=t0, absolute_band=1.75e-3 * scale)
    assert_reasons_match_nans(scaled)
    for name in ("rise_time", "peak_time", "overshoot", "undershoot",
                 "settling_time_relative", "settling_time_absolute", "settling_time_paper"):
        a, b = getattr(m, name), getattr(scaled, name)
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12, abs=1e-12)
    assert scaled.step == pytest.approx(m.step * scale, rel=1e-15)


@settings(max_examples=200, deadline=None)
@given(sample=responses())
def test_on_sample_agrees_with_control_step_info(sample):
    """step_info's definitions equal the on-sample convention for a response from 0 that
    reaches 90 % and whose largest |y| is on the side of the step (its peak); samples on a rise
    limit or a band edge (where the two round differently) are left out."""
    t, y, final = sample
    final = y[-1] if final is None else final
    assume(final != 0.0)
    r = y / final
    assume(r.max() >= 0.9 and np.argmax(np.abs(y)) == np.argmax(r))
    for edge in (0.1, 0.9):
        assume(np.all(np.abs(r - edge) > 1e-9))
    assume(np.all(np.abs(np.abs(r - 1.0) - 0.02) > 1e-9))
    ref = control.step_info(y, T=t, yfinal=final)
    m = step_metrics(t, y, final_value=final, convention="on-sample", t0=0.0)
    assert m.rise_time == pytest.approx(ref["RiseTime"], rel=1e-12, abs=1e-12)
    assert m.peak_time == pytest.approx(ref["PeakTime"], rel=1e-12, abs=1e-12)
    assert abs(m.peak) == pytest.approx(ref["Peak"], rel=1e-12, abs=1e-12)
    assert m.overshoot_percent == pytest.approx(ref["Overshoot"], rel=1e-9, abs=1e-9)
    assert m.undershoot_percent == pytest.approx(ref["Undershoot"], rel=1e-9, abs=1e-9)
    if math.isnan(ref["SettlingTime"]):
        assert math.isnan(m.settling_time_relative)
        assert "never settles" in m.reasons["settling_time_relative"]
    else:
        assert m.settling_time_relative == pytest.approx(ref["SettlingTime"], rel=1e-12)


def test_a_step_across_the_float_range_is_refused_naming_the_cause():
    """y from -1e308 to 1e308 spans more than the largest float: before, NaN peak and settling
    times without a reason and overshoot 0."""
    y = np.array([-1e308, -5e307, 0.0, 5e307, 1e308, 1e308])
    with pytest.raises(ValueError, match="span more than the largest float"):
        step_metrics(np.arange(6.0), y)


def test_a_step_too_small_for_its_samples_is_refused():
    y = np.array([0.0, 2.0, 1.0, 1e-308])  # y departs from y(0) 2e308 times the step
    with pytest.raises(ValueError, match="step final_value - y.0. = 1e-308 is too small"):
        step_metrics(np.arange(4.0), y)


def test_a_response_near_the_float_limit_is_measured():
    t = np.linspace(0.0, 1.0, 41)
    m = step_metrics(t, Y * 8e307, absolute_band=1e305)
    reference = step_metrics(t, Y, absolute_band=1e305 / 8e307)
    assert_reasons_match_nans(m)
    assert m.peak_time == pytest.approx(reference.peak_time, rel=1e-12)
    assert m.overshoot == pytest.approx(reference.overshoot, rel=1e-12)
    assert m.peak == pytest.approx(reference.peak * 8e307, rel=1e-12)


@pytest.mark.parametrize("t0, match", [(float("nan"), "t0 must be finite"),
                                       (float("inf"), "t0 must be finite"),
                                       (-1e308, "span more than the largest float")])
def test_t0_is_checked(t0, match):
    with pytest.raises(ValueError, match=match):
        step_metrics(T * 1e308, Y, t0=t0)
