"""The streamed Sobol study (slingctl.sweep.study): outputs on disk, indices with intervals,
bounded blocks in flight."""

import concurrent.futures as cf
import json

import numpy as np

from slingctl.analysis import sobol
from slingctl.analysis.sensitivity import FACTORS
from slingctl.batch import BatchLauncher
from slingctl.cli import main
from slingctl.sweep.executors import InlineExecutor
from slingctl.sweep.study import OUTPUTS, sobol_study


class CountingExecutor(InlineExecutor):
    """Runs calls later, in submission order, and records the most ever waiting."""

    def __init__(self):
        self.waiting, self.most = [], 0

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        self.waiting.append((future, fn, args))
        self.most = max(self.most, len(self.waiting))
        return future

    def run_one(self):
        future, fn, args = self.waiting.pop(0)
        future.set_result(fn(*args))


def test_study_writes_outputs_and_indices_with_intervals(fmu_paths, tmp_path):
    result = sobol_study(tmp_path / "study", n=32, executor=InlineExecutor(), fmu=fmu_paths[2],
                         block=50)
    outputs = np.load(tmp_path / "study" / "outputs.npy")
    assert outputs.shape == (32 * (len(FACTORS) + 2), len(OUTPUTS)) == (result.launches, 6)
    table = result.indices
    assert set(table.output) == set(OUTPUTS) and len(table) == len(OUTPUTS) * len(FACTORS)
    peak = table[table.output == "peak"]
    assert np.isfinite(peak[["S1", "S1_conf", "ST", "ST_conf"]].to_numpy()).all()
    assert (peak.ST_conf > 0).all()
    summary = json.loads((tmp_path / "study" / "study.json").read_text())
    assert summary["launches"] == result.launches and summary["seed"] == 0
    assert result.peak_rss > 0
    # a row of the file is the batch launch of that sample point
    points = sobol.sample(FACTORS, 32)
    launcher = BatchLauncher(fmu_paths[2])
    names = [f.parameter for f in FACTORS]
    numbers, _ = launcher.launch(names, points[[5]], stop_time=0.2)
    direct = launcher.metric_arrays(numbers, launcher.readouts(names, points[[5]]))
    assert outputs[5, OUTPUTS.index("peak")] == direct["peak"][0]


def test_blocks_in_flight_stay_bounded(fmu_paths, monkeypatch):
    """However many blocks a study has, at most IN_FLIGHT per worker wait at once (the
    client's memory does not grow with the number of launches)."""
    from slingctl.sweep import study
    executor = CountingExecutor()
    points = sobol.sample(FACTORS, 16)
    outputs = np.full((len(points), len(OUTPUTS)), np.nan)
    original_wait = cf.wait

    def wait(futures, return_when):
        executor.run_one()
        return original_wait(futures, return_when=return_when)
    monkeypatch.setattr(study.cf, "wait", wait)
    study.run_blocks(executor, str(fmu_paths[2]), study.LaunchSettings(),
                     [f.parameter for f in FACTORS], points, outputs, block=4, workers=2)
    assert executor.most == study.IN_FLIGHT * 2 < len(points) / 4
    assert np.isfinite(outputs[:, OUTPUTS.index("peak")]).all()


def test_cli_refuses_a_size_that_is_not_a_power_of_two(capsys):
    assert main(["sobol", "--n", "100"]) == 2
    assert "power of 2" in capsys.readouterr().err
