"""Every random draw comes from the recorded seed: the same command with the same seed (0
included) gives byte-identical files, and a seed is a whole number from 0 to 2**32 - 1."""

import json

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from slingctl import SlingctlError
from slingctl.analysis import sobol
from slingctl.cli import main
from slingctl.seeds import SEED_LIMIT, check_seed
from slingctl.sweep import latin_hypercube
from slingctl.sweep import sobol as sobol_design


def _files(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


@pytest.mark.parametrize("seed", ["0", "7"])
def test_a_sobol_study_is_the_same_bytes_for_the_same_seed(fmu_paths, tmp_path, seed):
    runs = []
    for k in range(2):
        folder = tmp_path / f"run{k}"
        assert main(["sobol", "--n", "8", "--seed", seed, "--workers", "1", "-o",
                     str(folder)]) == 0
        runs.append(_files(folder))
    assert runs[0] == runs[1]
    assert json.loads(runs[0][type(next(iter(runs[0])))("study.json")])["seed"] == int(seed)


def test_another_seed_gives_another_study(fmu_paths, tmp_path):
    for seed in ("0", "1"):
        assert main(["sobol", "--n", "8", "--seed", seed, "--workers", "1", "-o",
                     str(tmp_path / seed)]) == 0
    indices = [(tmp_path / s / "indices.csv").read_bytes() for s in ("0", "1")]
    assert indices[0] != indices[1]


@pytest.mark.parametrize("sampler", ["--lhs", "--sobol"])
def test_a_sampled_sweep_is_the_same_bytes_for_seed_zero(fmu_paths, tmp_path, sampler):
    runs = []
    for k in range(2):
        path = tmp_path / f"run{k}" / "s.csv"
        path.parent.mkdir()
        assert main(["sweep", sampler, "radial.E=2GPa:8GPa", sampler, "web.dragScale=0.5:2:log",
                     "--samples", "8", "--seed", "0", "--no-progress", "-o", str(path)]) == 0
        runs.append(_files(path.parent))
    assert runs[0] == runs[1]
    record = json.loads(runs[0][next(p for p in runs[0] if p.suffix == ".json")])
    assert record["design"]["seed"] == 0


def test_the_sensitivity_analysis_is_the_same_bytes_for_the_same_seed(fmu_paths, tmp_path):
    folder = tmp_path / "sensitivity"
    command = ["analysis", "sensitivity", "--quick", "--n-max", "16", "--levels", "2",
               "--seed", "0", "--out", str(folder)]
    assert main(command) == 0
    first = _files(folder)
    assert main(command) == 0  # the same command into the same folder: the same bytes
    assert _files(folder) == first
    assert json.loads(first[type(next(iter(first)))("sensitivity.json")])["seed"] == 0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, SEED_LIMIT - 1))
def test_indices_and_samples_repeat_for_every_seed(seed):
    """The bootstrap intervals (SALib takes a seed of 0 for none) and the samples."""
    factors = [sobol.Factor("a", "a", 0.0, 1.0), sobol.Factor("b", "b", 1.0, 10.0, log=True)]
    points = sobol.sample(factors, 16, seed=seed)
    np.testing.assert_array_equal(points, sobol.sample(factors, 16, seed=seed))
    outputs = {"y": points[:, 0] + 0.1 * np.log10(points[:, 1]) ** 2}
    first = sobol.indices(factors, outputs, seed, resamples=20)
    np.random.seed(seed % 1000 + 1)  # another state of numpy's global generator
    assert first.equals(sobol.indices(factors, outputs, seed, resamples=20))
    ranges = {"a": (0.0, 1.0), "b": (1.0, 2.0)}
    for design in (latin_hypercube, sobol_design):
        assert design(ranges, 8, seed=seed) == design(ranges, 8, seed=seed)


@pytest.mark.parametrize("bad", [-1, SEED_LIMIT, 1.5, True, "3"])
def test_a_seed_is_a_whole_number_from_zero(bad):
    with pytest.raises(SlingctlError, match="whole number from 0 to 4294967295"):
        check_seed(bad)


@pytest.mark.parametrize("command", [
    ["sobol", "--n", "8"], ["analysis", "sensitivity", "--quick"],
    ["analysis", "fit", "--quick"],
    ["sweep", "--lhs", "radial.E=2GPa:8GPa", "--samples", "4"],
    ["design", "--require", "rise<10ms", "--vary", "web.dragScale", "--monte-carlo", "4"]])
@pytest.mark.parametrize("bad", ["-1", "4294967296", "1.5", "²"])
def test_a_bad_seed_is_one_line_exit_2(fmu_paths, tmp_path, capsys, monkeypatch, command,
                                       bad):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:  # a usage error, said by argparse
        main([*command, "--seed", bad])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a seed: give a whole number from 0 to" in err[0], err
    assert not list(tmp_path.iterdir())
