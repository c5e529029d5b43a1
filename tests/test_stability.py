"""Tests of slingctl.stability: the three verdicts and the stated tolerance (issue 25 item 2),
over random pole sets, with the verdict read independently from the free response of a real
state matrix with those poles (scipy's matrix exponential)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from slingctl.stability import AXIS_TOLERANCE, at_origin, axis_tolerance, stability

FREQUENCY = st.floats(1.0, 500.0)
DECAY = st.floats(0.5, 100.0)


def _real_matrix(poles) -> np.ndarray:
    """A real block-diagonal matrix with these poles (pairs as 2x2 rotation blocks)."""
    blocks = []
    for p in poles:
        if p.imag > 0.0:
            blocks.append(np.array([[p.real, p.imag], [-p.imag, p.real]]))
        elif p.imag == 0.0:
            blocks.append(np.array([[p.real]]))
    n = sum(len(b) for b in blocks)
    A, k = np.zeros((n, n)), 0
    for b in blocks:
        A[k:k + len(b), k:k + len(b)] = b
        k += len(b)
    return A


def _pairs(frequencies, decays):
    return [complex(-d, w) for w, d in zip(frequencies, decays)] + \
           [complex(-d, -w) for w, d in zip(frequencies, decays)]


@settings(max_examples=50, deadline=None)
@given(w=st.lists(FREQUENCY, min_size=1, max_size=3), d=st.lists(DECAY, min_size=3, max_size=3),
       case=st.sampled_from(["stable", "on the axis", "right of the axis"]))
def test_verdict_follows_the_free_response(w, d, case):
    """Left of the axis: the free response decays; one simple pair on the axis: it neither
    decays nor grows; one pair right of it (by more than the tolerance): it grows."""
    poles = _pairs(w, d)
    if case != "stable":
        shift = 0.0 if case == "on the axis" else 50 * AXIS_TOLERANCE * max(w) + 0.5
        poles += [complex(shift, 600.0), complex(shift, -600.0)]
    verdict = stability(poles)
    expected = {"stable": "stable", "on the axis": "marginally stable",
                "right of the axis": "unstable"}[case]
    assert verdict.verdict == expected
    A = _real_matrix(poles)
    late = np.linalg.norm(expm(A * 20.0), 2)
    assert (late < 1e-3) == (expected == "stable")
    assert (late > 2.0) == (expected == "unstable")


@pytest.mark.parametrize("poles, verdict", [
    ([-1.0, -2.0 + 3j, -2.0 - 3j], "stable"),
    ([144.29j, -144.29j, -37.6 + 113.6j, -37.6 - 113.6j], "marginally stable"),
    ([0.0133 + 204.1j, 0.0133 - 204.1j, -0.0089, -75.6], "marginally stable"),  # below rest
    ([0.0, 0.0, -5.0], "unstable"),   # a repeated pole at the origin: a free mass drifts
    ([12.5 + 192.6j, 12.5 - 192.6j, -35.5 + 288.1j, -35.5 - 288.1j], "unstable"),  # release
])
def test_verdicts_of_the_webs_points(poles, verdict):
    result = stability(poles)
    assert result.verdict == verdict
    assert result.describe().startswith(verdict)


def test_the_tolerance_is_stated_and_relative_to_the_fastest_pole():
    poles = [-0.0089, -75.6, 0.0133 + 204.1j, 0.0133 - 204.1j]
    assert axis_tolerance(poles) == pytest.approx(AXIS_TOLERANCE * abs(poles[2]))
    assert at_origin(poles, axis_tolerance(poles)).tolist() == [True, False, False, False]
    assert "0.0204 s^-1 of the imaginary axis" in stability(poles).describe()
