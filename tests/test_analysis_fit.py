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


def test_an_inverted_recording_is_refused_before_any_work(fmu_paths, tmp_path, capsys):
    """y falling from the release (a camera's y axis pointing down): said in one line, with the
    fix; before, the optimiser's trial "tension.stiffnessScale = 20707.9 is outside its valid
    range" was reported as if the user had given it."""
    from slingctl.cli import main
    from test_metrics import DATA_DIR
    lines = (DATA_DIR / "TCR71A_kinematics.csv").read_text().splitlines()
    header = lines[0].split(",")
    j = header.index("y_m")
    rows = [line.split(",") for line in lines[1:]]
    inverted = tmp_path / "inverted.csv"
    inverted.write_text("\n".join([lines[0]] + [",".join(r[:j] + [repr(-float(r[j]))]
                                                          + r[j + 1:]) for r in rows]) + "\n")
    out = tmp_path / "fit"
    assert main(["analysis", "fit", "--quick", "--field", str(inverted), "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert "y ends 12.36 mm below its first frame" in err and "negate its y column" in err
    assert "outside its valid range" not in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_the_search_stays_in_the_fmus_ranges_and_a_failed_trial_is_named_as_one(launcher,
                                                                                frames):
    from slingctl.analysis.fitting import coordinate_bounds
    fitted = fit_parameters(["Kr", "Kt", "x0", "t0"])
    low, high = coordinate_bounds(fitted, launcher.simulator.variables)
    info = launcher.simulator.variables
    assert np.exp(high[1]) == pytest.approx(info["tension.stiffnessScale"].max, rel=1e-12)
    assert low[1] == -np.inf  # the range starts at 0: no lower bound of the log
    assert (low[2], high[2]) == (info["release.x0"].min, info["release.x0"].max)
    assert (low[3], high[3]) == (-np.inf, np.inf)

    class Failing(DisplacementModel):
        def __call__(self, values):
            if values[0] > 1.0001:
                raise SlingctlError("radial.stiffnessScale = 2 is outside its valid range")
            return super().__call__(values)

    model = Failing(launcher, fit_parameters(["Kr"]), frames)
    data = DisplacementModel(launcher, fit_parameters(["Kr"]), frames)([1.5])
    with pytest.raises(SlingctlError) as error:
        fit(model, data, start=[1.0])
    assert str(error.value).startswith("the fit failed: the model could not be launched at a "
                                       "trial point of the search (Kr = ")
