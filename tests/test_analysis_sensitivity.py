"""Sobol pipeline against the Ishigami function's analytic indices, and the handling of launches
that never settle in the sensitivity analysis."""

import math

import numpy as np
import pytest

from slingctl.analysis import sensitivity, sobol
from slingctl.errors import SlingctlError

A, B = 7.0, 0.1
ISHIGAMI = [sobol.Factor(f"x{i}", f"x{i}", -math.pi, math.pi) for i in (1, 2, 3)]


def ishigami(points):
    x1, x2, x3 = points.T
    return np.sin(x1) + A * np.sin(x2)**2 + B * x3**4 * np.sin(x1)


def ishigami_indices():
    """Analytic first-order and total indices (Ishigami and Homma 1990)."""
    v1 = 0.5 * (1 + B * math.pi**4 / 5)**2
    v2 = A**2 / 8
    v13 = B**2 * math.pi**8 * (1 / 18 - 1 / 50)
    total = v1 + v2 + v13
    return {"S1": [v1 / total, v2 / total, 0.0],
            "ST": [(v1 + v13) / total, v2 / total, v13 / total]}


@pytest.fixture(scope="module")
def ishigami_history():
    points = sobol.sample(ISHIGAMI, 1024, seed=1)
    return sobol.convergence(ISHIGAMI, {"y": ishigami(points)}, [256, 512, 1024], seed=1)


@pytest.mark.parametrize("kind", ["S1", "ST"])
def test_ishigami_indices_match_the_analytic_values(ishigami_history, kind):
    final = ishigami_history[ishigami_history.n == 1024]
    exact = np.array(ishigami_indices()[kind])
    estimate, half_width = final[kind].to_numpy(), final[f"{kind}_conf"].to_numpy()
    assert np.all(np.abs(estimate - exact) <= half_width)  # inside the 95 % interval
    assert np.all(np.abs(estimate - exact) <= 0.03)  # and within a fixed tolerance


def test_ishigami_indices_converge_with_sample_size(ishigami_history):
    change = sobol.largest_change(ishigami_history)
    assert change.loc["y", "change_S1"] < 0.05 and change.loc["y", "change_ST"] < 0.05
    widths = ishigami_history.groupby("n").ST_conf.max()
    assert widths[1024] < widths[256]  # intervals shrink as N grows


def test_log_factor_is_sampled_log_uniformly():
    factor = sobol.Factor("k", "k", 1.0, 100.0, log=True)
    values = sobol.sample([factor, ISHIGAMI[0]], 256, seed=2)[:, 0]
    assert values.min() >= 1.0 and values.max() <= 100.0
    assert abs(np.mean(values < 10.0) - 0.5) < 0.05  # half the mass below the geometric mean


def test_sample_size_must_be_a_power_of_two():
    with pytest.raises(SlingctlError, match="power of 2"):
        sobol.sample(ISHIGAMI, 48)


def test_factor_ranges_are_the_stated_physical_ones():
    ranges = {f.name: (f.low, f.high) for f in sensitivity.FACTORS}
    assert ranges["Er"] == (1e9, 10e9) and ranges["Et"] == (1e9, 10e9)  # silk 1-10 GPa
    assert all(f.reason for f in sensitivity.FACTORS)


def test_launches_that_never_settle_are_capped_at_the_horizon_and_flagged(fmu_paths, tmp_path):
    points = sobol.sample(sensitivity.FACTORS, 8, seed=1)
    frame = sensitivity.launch_sample(points, tmp_path / "runs.csv", "reference", None, 1)
    assert len(frame) == len(points) and (frame.status == "ok").all()
    outputs, capped = sensitivity.capped_outputs(frame)
    for name in sensitivity.CAPPED:
        undefined = frame[name].isna().to_numpy()
        assert np.array_equal(capped[name], undefined)
        assert np.all(outputs[name][undefined] == sensitivity.HORIZON)
        assert np.array_equal(outputs[name][~undefined], frame[name].to_numpy()[~undefined])
    assert capped["settling_time_absolute"].any()  # some of these launches never settle
    for name, values in outputs.items():
        assert np.all(np.isfinite(values)), name
