"""The field analysis `analysis models`: its noise estimate, its likelihoods (recomputed here
from the residuals with scipy's densities), its synthetic recovery, its fits (recomputed by
driving the FMU through fmpy), and the numbers in the model page and the README (regenerated
from a quick run and compared)."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy import simulate_fmu
from hypothesis import given, settings, strategies as st
from scipy.stats import multivariate_normal, norm

from slingctl.analysis import models, modelreport
from slingctl.analysis.candidates import by_key, candidates
from slingctl.analysis.field import load_field
from slingctl.analysis.fitting import FIT_PARAMETERS, DisplacementModel, fit_parameters
from slingctl.analysis.jointfit import AXES, FieldData, FieldFitter
from slingctl.analysis.likelihood import ar1_information, information
from slingctl.analysis.noise import smoothing_noise
from slingctl.analysis.runs import Launcher

ROOT = Path(__file__).resolve().parents[1]
FRAME_RATE = 1057.0


# ---- the noise estimate -------------------------------------------------------------------

@settings(max_examples=25, deadline=None, database=None)  # writes nothing into the checkout
@given(sigma=st.floats(2e-6, 5e-5), seed=st.integers(0, 2**32 - 1),
       amplitudes=st.lists(st.floats(1e-4, 5e-3), min_size=1, max_size=3),
       frequencies=st.lists(st.floats(2.0, 30.0), min_size=3, max_size=3))
def test_smoothing_noise_recovers_white_noise_under_smooth_motion(sigma, seed, amplitudes,
                                                                   frequencies):
    """400 frames at 1057 fps of motion below 30 Hz plus white noise: the estimate is within
    20 % of the noise (its own spread is about 4 %)."""
    t = np.arange(400) / FRAME_RATE
    motion = sum(a * np.sin(2 * np.pi * f * t + f) for a, f in zip(amplitudes, frequencies))
    noisy = motion + np.random.default_rng(seed).normal(0.0, sigma, t.size)
    assert smoothing_noise(t, noisy).sigma == pytest.approx(sigma, rel=0.2)


def test_field_noise_agrees_with_fourth_differences():
    """On the recording, the smoothing estimate and the fourth-difference estimate
    sqrt(mean(Δ⁴v²) / 70) (white noise's variance of Δ⁴ is 70 σ²) agree within 30 %."""
    field = load_field()
    for axis in AXES:
        values = getattr(field, axis)
        differences = math.sqrt(np.mean(np.diff(values, 4) ** 2) / 70.0)
        assert smoothing_noise(field.t, values).sigma == pytest.approx(differences, rel=0.3)


def test_uneven_frames_are_refused():
    t = np.r_[0.0, np.cumsum(np.full(20, 1e-3))]
    t[5] += 3e-4
    with pytest.raises(Exception, match="evenly spaced"):
        smoothing_noise(t, np.zeros(t.size))


# ---- the likelihoods, recomputed with scipy -------------------------------------------------

def _ar1_process(rng, n, rho, sd):
    values = np.empty(n)
    values[0] = rng.normal(0.0, sd)
    for i in range(1, n):
        values[i] = rho * values[i - 1] + rng.normal(0.0, sd * math.sqrt(1 - rho * rho))
    return values


def _ar1_density(residuals_by_axis, noise_by_axis, scale, rho):
    """log density of the residuals under autocorrelated errors, by scipy's multivariate
    normal with the covariance s² sigma_a² rho_a^|i-j| built here."""
    total = 0.0
    for r, sigma, rho_a in zip(residuals_by_axis, noise_by_axis, rho):
        lag = np.abs(np.subtract.outer(np.arange(r.size), np.arange(r.size)))
        cov = (scale * sigma) ** 2 * rho_a ** lag
        total += multivariate_normal(np.zeros(r.size), cov).logpdf(r)
    return total


def _iid_density(residuals, noise):
    scale = math.sqrt(np.sum((residuals / noise) ** 2) / residuals.size)
    return norm(0.0, scale * noise).logpdf(residuals).sum(), scale


@settings(max_examples=15, deadline=None, database=None)  # writes nothing into the checkout
@given(seed=st.integers(0, 2**32 - 1), rho=st.tuples(st.floats(0.0, 0.98), st.floats(0.0, 0.98)),
       k=st.integers(1, 9))
def test_likelihoods_are_the_densities_at_their_maximum(seed, rho, k):
    rng = np.random.default_rng(seed)
    noise = (4.6e-6, 12.9e-6)
    by_axis = [_ar1_process(rng, 91, r, 40 * s) for r, s in zip(rho, noise)]
    result = ar1_information(by_axis, noise, k)
    assert result.log_likelihood == pytest.approx(
        _ar1_density(by_axis, noise, result.scale, result.rho), rel=1e-9, abs=1e-7)
    assert result.k == k + 3 and result.n == 182
    assert result.aic == pytest.approx(2 * result.k - 2 * result.log_likelihood, abs=1e-9)
    assert result.bic == pytest.approx(result.k * math.log(182) - 2 * result.log_likelihood,
                                       abs=1e-9)
    for scale, rhos in ((result.scale * 1.02, result.rho),
                        (result.scale, (result.rho[0] * 0.97, result.rho[1])),
                        (result.scale, (result.rho[0], min(0.999, result.rho[1] + 0.01)))):
        assert _ar1_density(by_axis, noise, scale, rhos) < result.log_likelihood + 1e-9
    flat = np.concatenate(by_axis)
    sigmas = np.repeat(noise, 91)
    independent = information(flat, sigmas, k)
    density, scale = _iid_density(flat, sigmas)
    assert independent.log_likelihood == pytest.approx(density, rel=1e-12)
    assert independent.scale == pytest.approx(scale, rel=1e-12)
    assert independent.bic == pytest.approx((k + 1) * math.log(182) - 2 * density, rel=1e-12)


# ---- the two launch paths of the displacement model ----------------------------------------

@pytest.mark.parametrize("shift", [-1.2e-3, 0.7e-3])
def test_batch_path_equals_the_fmu_launch_path(fitter, fmu_paths, shift):
    """The displacement model through the batch library (sampled at the frames) and through the
    FMU's own launch on a 10 µs grid, interpolated: the same to 50 nm, for a pretensioned
    consistent web released before and after the first frame (one dL on both radials)."""
    candidate = by_key(["consistent+dL"])[0]
    values = [1.0, 1.4, 1.7, -3e-4, -12.6e-3, shift, -5e-3]
    batch = fitter.model(candidate)(values)
    with Launcher(candidate.preset, fmu=fmu_paths[2], output_interval=1e-5) as launcher:
        direct = DisplacementModel(launcher, fit_parameters(candidate.free),
                                   fitter.data.trajectory.t, AXES)(values)
        assert launcher.values(fitter.model(candidate).overrides(values))[
            "radial2.restLengthChange"] == -5e-3
    assert np.max(np.abs(batch - direct)) < 5e-8


# ---- synthetic recovery (direct) ----------------------------------------------------------

@pytest.fixture(scope="module")
def fitter(fmu_paths):
    with FieldFitter(FieldData.of(load_field()), fmu_paths[2]) as fitter:
        yield fitter


TRUTHS = {"reference": {"Kr": 1.2, "Kt": 2.0, "Cw": 1.5, "x0": -5e-4, "y0": -12.5e-3,
                        "t0": 3e-4},
          "reference+kx": {"Kr": 1.2, "Kt": 2.0, "Cw": 1.5, "x0": -5e-4, "y0": -12.5e-3,
                           "t0": 3e-4, "kx": 0.3}}


@pytest.mark.parametrize("truth", TRUTHS)
def test_synthetic_recording_recovers_its_candidate_and_values(fitter, truth):
    """A recording simulated from a candidate with white tracking noise: the BIC of the
    analysis picks it among three, and its values lie within 3 standard errors of the truth."""
    candidate = by_key([truth])[0]
    values = [TRUTHS[truth][n] for n in candidate.free]
    model = fitter.model(candidate)
    rng = np.random.default_rng(7)
    data = model(values) + rng.normal(0.0, 1.0, 182) * fitter.data.sigma()
    fits = {}
    for competitor in by_key(["reference", "reference+kx", "consistent+kx"]):
        fits[competitor.key] = fitter.fit(competitor, list(fits.values()), data=data)
    best = min(fits, key=lambda k: fits[k].likelihood.bic)
    assert best == truth
    own = fits[truth]
    assert np.all(np.abs(own.result.values - values) <= 3 * own.sigma)
    assert own.likelihood.scale == pytest.approx(1.0, rel=0.3)  # it fits to the noise


# ---- the quick run ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def quick(fmu_paths, tmp_path_factory):
    folder = tmp_path_factory.mktemp("models")
    models.run(folder, quick=True, fmu=fmu_paths[2])
    return folder, json.loads((folder / "models.json").read_text())


def test_json_has_every_candidate_with_rms_aic_bic_and_the_selected(quick):
    _, document = quick
    keys = {e["key"] for e in document["candidates"]}
    assert keys == {c.key for c in candidates()}
    for entry in document["candidates"]:
        for name in ("x_rms", "y_rms", "aic", "bic", "aic_iid", "bic_iid"):
            assert math.isfinite(entry[name])
    assert document["selected"] in keys
    assert document["selected"] == min(document["candidates"], key=lambda e: e["bic"])["key"]


def test_the_selected_model_beats_the_no_motion_baseline(quick):
    _, document = quick
    chosen = next(e for e in document["candidates"] if e["key"] == document["selected"])
    assert chosen["x_rms"] < 0.476e-3 and chosen["y_rms"] <= 0.65e-3
    assert document["baselines"]["no_motion_x_rms"] == pytest.approx(0.476e-3, abs=5e-7)
    assert document["checks"]["x_rms_below_no_motion"] and document["checks"]["y_rms_within_limit"]


def test_rms_and_likelihoods_recomputed_from_the_residuals(quick):
    """From models_curves.csv and the JSON's noise and fitted s, rho: each candidate's RMS, its
    log-likelihoods (scipy's densities), AIC and BIC."""
    folder, document = quick
    curves = pd.read_csv(folder / "models_curves.csv")
    noise = [document["noise"][a]["sigma"] for a in AXES]
    for e in document["candidates"]:
        residuals = [curves[f"field_{a}"].to_numpy() - curves[f"{e['key']}_{a}"].to_numpy()
                     for a in AXES]
        assert e["x_rms"] == pytest.approx(math.sqrt(np.mean(residuals[0] ** 2)), rel=1e-9)
        assert e["y_rms"] == pytest.approx(math.sqrt(np.mean(residuals[1] ** 2)), rel=1e-9)
        k, n = e["fitted_parameters"], 182
        ll = _ar1_density(residuals, noise, e["scale"], (e["rho_x"], e["rho_y"]))
        assert e["log_likelihood"] == pytest.approx(ll, rel=1e-6)
        assert e["aic"] == pytest.approx(2 * (k + 3) - 2 * ll, rel=1e-6)
        assert e["bic"] == pytest.approx((k + 3) * math.log(n) - 2 * ll, rel=1e-6)
        density, _ = _iid_density(np.concatenate(residuals), np.repeat(noise, 91))
        assert e["log_likelihood_iid"] == pytest.approx(density, rel=1e-9)
        assert e["bic_iid"] == pytest.approx((k + 1) * math.log(n) - 2 * density, rel=1e-9)


def _fmu_displacements(fmu, parameters, release_time, times):
    """x and y from the release point at `times` (s from the first frame), the spider let go
    at `release_time`: fmpy's own co-simulation of the FMU, sampled every 10 µs."""
    result = simulate_fmu(str(fmu), start_values=dict(parameters), stop_time=0.095,
                          output_interval=1e-5, output=["position.x", "position.y"])
    model_times = np.append(times - release_time, -release_time)
    out = {}
    for axis in AXES:
        track = np.interp(model_times, result["time"], result[f"position.{axis}"])
        out[axis] = track[:-1] - track[-1]
    return out


def test_fits_recomputed_by_driving_the_fmu_directly(quick, fmu_paths):
    """The selected model and the two plain formulations, launched by fmpy with the JSON's
    parameters: their displacements are the curves of the analysis to 0.1 µm, and their RMS."""
    folder, document = quick
    curves = pd.read_csv(folder / "models_curves.csv")
    for key in {document["selected"], "reference", "consistent"}:
        entry = next(e for e in document["candidates"] if e["key"] == key)
        direct = _fmu_displacements(fmu_paths[2], entry["fmu_parameters"],
                                    entry["release_time"], curves["time"].to_numpy())
        for axis in AXES:
            assert np.max(np.abs(direct[axis] - curves[f"{key}_{axis}"])) < 1e-7, (key, axis)
        x_rms = math.sqrt(np.mean((curves["field_x"] - direct["x"]) ** 2))
        assert entry["x_rms"] == pytest.approx(x_rms, rel=1e-3)


def test_a_contained_candidate_never_fits_better(quick):
    """A candidate fits at least as well as every candidate nested in it (same model with fewer
    parameters free): the analysis starts it from their optima."""
    _, document = quick
    chi2 = {e["key"]: e["chi2"] for e in document["candidates"]}
    for small, large in (("reference", "reference+kx"), ("reference", "reference+dL"),
                         ("reference+dL", "reference+dL1dL2"), ("consistent", "consistent+kx"),
                         ("consistent+kx+dL", "consistent+kx+dL1dL2"),
                         ("reference+kx=1", "reference+kx")):
        assert chi2[large] <= chi2[small] * (1 + 1e-9), (small, large)


def test_synthetic_check_and_cross_validation_are_reported(quick):
    _, document = quick
    for check in document["synthetic"]:
        assert check["selected"] == min(check["criteria"], key=check["criteria"].get)
        assert check["recovered"] == (check["selected"] == check["truth"])
    splits = {r["split"] for r in document["cross_validation"]}
    assert splits == {0.05}
    for row in document["cross_validation"]:
        assert row["train_frames"] + row["test_frames"] == 91
        assert math.isfinite(row["x_rms_test"]) and math.isfinite(row["y_rms_test"])


# ---- the written result -------------------------------------------------------------------

NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _section(path: Path, markers) -> str:
    text = path.read_text(encoding="utf-8")
    start, end = text.index(markers[0]), text.index(markers[1]) + len(markers[1])
    return text[start:end] + "\n"


def _same_with_tolerance(written: str, computed: str) -> None:
    """Same words; numbers within 2 % or two units of their last printed digit; table rows
    compared by their first cell (rows of near-tied candidates may swap)."""
    def lines(text):
        plain, rows = [], {}
        for line in text.splitlines():
            if line.startswith("| ") and not line.startswith("| candidate") \
                    and not line.startswith("| parameter"):
                rows[line.split("|")[1].strip()] = line
            else:
                plain.append(line)
        return plain, rows

    def compare(a, b):
        assert NUMBER.sub("#", a) == NUMBER.sub("#", b), (a, b)
        for x, y in zip(NUMBER.findall(a), NUMBER.findall(b)):
            digits = len(x.split(".")[1].split("e")[0]) if "." in x else 0
            assert abs(float(x) - float(y)) <= max(0.02 * abs(float(y)), 2 * 10.0 ** -digits), \
                (x, y, a)

    plain_a, rows_a = lines(written)
    plain_b, rows_b = lines(computed)
    assert len(plain_a) == len(plain_b) and set(rows_a) == set(rows_b)
    for a, b in zip(plain_a, plain_b):
        compare(a, b)
    for key in rows_a:
        compare(rows_a[key], rows_b[key])


def test_model_page_carries_the_analysis_numbers(quick):
    _, document = quick
    _same_with_tolerance(_section(ROOT / "docs" / "model.md", modelreport.DOCS_MARKERS),
                         modelreport.docs_section(document))


def test_readme_paragraph_carries_the_analysis_numbers(quick):
    _, document = quick
    _same_with_tolerance(_section(ROOT / "README.md", modelreport.README_MARKERS),
                         modelreport.readme_paragraph(document))


def test_unknown_candidate_is_refused_before_any_work(tmp_path):
    with pytest.raises(Exception, match="unknown candidate"):
        models.run(tmp_path / "never", candidates="reference,nope")
    assert not (tmp_path / "never").exists()


def test_every_fit_parameter_maps_to_an_fmu_parameter(fmu_paths):
    from slingctl.modeldesc import variables
    known = variables(fmu_paths[2])
    for parameter in FIT_PARAMETERS.values():
        for name in (parameter.parameter, *parameter.also):
            assert name == "time shift" or name in known


def test_command_refuses_a_foreign_file_and_writes_nothing(fmu_paths, tmp_path, capsys):
    """Through `slingctl analysis models` (staged outputs, `slingctl.outputs`): a models.md it
    did not write stops the run with a one-line error, untouched and with no file beside it; with
    --overwrite the run replaces it and writes every table with its sidecar."""
    from slingctl.cli import main
    folder = tmp_path / "models"
    folder.mkdir()
    (folder / "models.md").write_text("someone's notes\n")
    argv = ["analysis", "models", "--quick", "--candidates", "reference", "--out", str(folder),
            "--fmu", str(fmu_paths[2])]
    assert main(argv) == 2
    last = capsys.readouterr().err.splitlines()[-1]  # after the progress lines
    assert last.startswith("slingctl analysis: error: ") and "models.md" in last
    assert "--overwrite" in last
    assert [p.name for p in folder.iterdir()] == ["models.md"]
    assert (folder / "models.md").read_text() == "someone's notes\n"
    assert main(argv + ["--overwrite"]) == 0
    assert "someone's notes" not in (folder / "models.md").read_text()
    for table in folder.glob("*.csv"):
        assert (folder / f"{table.name}.json").is_file()
