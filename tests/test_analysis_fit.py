"""The least-squares fit recovers known parameters from noisy FMU data within its reported
uncertainty, and on the field launch reports values, uncertainties and metric errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from slingctl.analysis import fit as fit_analysis
from slingctl.analysis.field import load_field
from slingctl.analysis.fitting import DisplacementModel, fit, fit_parameters
from slingctl.analysis.runs import Launcher
from slingctl.errors import SlingctlError

NOISE = 1e-4  # 0.1 mm, Gaussian, on every frame
SEED = 0


@pytest.fixture(scope="module")
def launcher(fmu_paths):
    with Launcher("sim2", output_interval=1e-4) as launcher:
        yield launcher


@pytest.fixture(scope="module")
def frames():
    return load_field().t


def test_fit_recovers_known_parameters_within_three_sigma(launcher, frames):
    fitted = fit_parameters(["Kr", "Kt", "Cw", "x0"])
    model = DisplacementModel(launcher, fitted, frames)
    truth = np.array([fit_analysis.SYNTHETIC_TRUTH[p.name] for p in fitted])
    data = model(truth) + np.random.default_rng(SEED).normal(0.0, NOISE, frames.size)
    result = fit(model, data, start=[1.0, 1.0, 1.0, -1.8e-3])  # Simulation 2
    assert result.success
    assert np.all(np.abs(result.values - truth) <= 3 * result.sigma)
    assert result.rms == pytest.approx(NOISE, rel=0.25)  # s estimates the noise
    assert np.all(result.sigma > 0) and np.all(result.sigma < 0.05 * np.abs(truth))
    assert np.allclose(np.diag(result.correlation), 1.0)


def test_release_time_shifts_the_model_in_time(launcher, frames):
    delay = 1.5e-3
    late = DisplacementModel(launcher, fit_parameters(["Kr", "t0"]), frames)([1.0, delay])
    after = frames >= delay
    early = DisplacementModel(launcher, fit_parameters(["Kr"]), frames[after] - delay)([1.0])
    assert np.all(late[~after] == 0.0)  # the spider holds still until it lets go
    assert np.allclose(late[after], early, rtol=0, atol=1e-6)  # the same launch, later


@pytest.mark.parametrize("names", [[], ["Kr", "Kr"], ["Kq"]])
def test_bad_parameter_choice_is_refused(names):
    with pytest.raises(SlingctlError, match="parameters to fit"):
        fit_parameters(names)


@pytest.fixture(scope="module")
def field_fit(fmu_paths, tmp_path_factory):
    return fit_analysis.run(tmp_path_factory.mktemp("fit"), quick=True)


def test_field_fit_reports_values_uncertainties_and_metric_errors(field_fit):
    table = {row["name"]: row for row in field_fit["parameters"]}
    assert list(table) == list(fit_analysis.DEFAULT_PARAMETERS)
    for row in table.values():
        assert np.isfinite(row["value"]) and row["sigma"] > 0
        assert np.isfinite(row["simulation2"])
    assert table["x0"]["simulation2"] == pytest.approx(-1.8e-3)
    assert 1e9 < table["Kr"]["equivalent_modulus"] < 10e9  # within the silk range
    metrics = {row["metric"]: row for row in field_fit["metrics"]}
    assert metrics["overshoot"]["field"] == pytest.approx(0.1793, abs=1e-4)  # MODEL.md 5
    assert metrics["rise_time"]["field"] == pytest.approx(9.46e-3, abs=1e-5)
    for name in ("rise_time", "peak", "peak_time", "overshoot", "settling_time_paper"):
        assert np.isfinite(metrics[name]["fit_error"])
    assert field_fit["rms_residual"] < field_fit["rms_simulation2"]  # better than by hand


def test_field_fit_json_carries_the_synthetic_check(field_fit):
    summary = json.loads((Path(field_fit["folder"]) / "fit.json").read_text())
    check = summary["synthetic_check"]
    assert check["within_3_sigma"] is True
    assert all(abs(z) <= 3 for z in check["error_in_sigma"].values())
    assert check["noise"] == NOISE and check["seed"] == SEED
