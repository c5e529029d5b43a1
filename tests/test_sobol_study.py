"""The streamed Sobol study (slingctl.sweep.study): indices with intervals from running sums,
the launches of the file those of the batch library, blocks taken in sample order through a
bounded window, a client whose state does not grow with the study, and a resumed study that
ends in the same bytes as an uninterrupted one."""

import concurrent.futures as cf
import json
import warnings

import numpy as np
import pytest
from SALib.analyze import sobol as salib_analyze

from slingctl.analysis import sobol
from slingctl.analysis.sensitivity import FACTORS
from slingctl.batch import BatchLauncher
from slingctl.cli import main
from slingctl.errors import SlingctlError
from slingctl.outputs import partial_folder
from slingctl.sweep import study as study_module
from slingctl.sweep.executors import InlineExecutor
from slingctl.sweep.study import CAPPED, OUTPUTS, Study, run_blocks, run_study, sobol_study

NAMES = ("y", "y_squared", "maybe")


def ishigami_block(rows):
    """A synthetic model of the study's shape: Ishigami of the first three factors (each
    mapped onto [-pi, pi]), its square, and an output that does not exist where y < 0."""
    low, high = np.array([f.bounds() for f in FACTORS[:3]]).T
    coordinates = np.column_stack([np.log10(rows[:, i]) if f.log else rows[:, i]
                                   for i, f in enumerate(FACTORS[:3])])
    x1, x2, x3 = (np.pi * (2 * (coordinates - low) / (high - low) - 1)).T
    y = np.sin(x1) + 7 * np.sin(x2) ** 2 + 0.1 * x3 ** 4 * np.sin(x1)
    return np.column_stack([y, y * y, np.where(y < 0, np.nan, y)])


def ishigami_study(folder, n, block, **kwargs):
    folder.mkdir(exist_ok=True)
    return Study(folder, factors=FACTORS, n=n, seed=3, record={"made_by": "test"},
                 outputs=NAMES, caps={"maybe": -1.0}, block=block, **kwargs)


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


class ShuffledExecutor(InlineExecutor):
    """Runs the waiting calls when asked, newest first, and records the most ever waiting."""

    def __init__(self):
        self.waiting, self.most = [], 0

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        self.waiting.append((future, fn, args))
        self.most = max(self.most, len(self.waiting))
        return future

    def run_newest(self):
        future, fn, args = self.waiting.pop()
        future.set_result(fn(*args))


def test_study_writes_indices_that_are_salibs_on_its_launches(fmu_paths, tmp_path):
    result = sobol_study(tmp_path / "study", n=32, executor=InlineExecutor(), fmu=fmu_paths[2],
                         block=4, keep_outputs=True)
    outputs = np.load(tmp_path / "study" / "outputs.npy")
    assert outputs.shape == (32 * (len(FACTORS) + 2), len(OUTPUTS)) == (result.launches, 6)
    # a row of the file is the batch launch of that sample point
    points = sobol.sample(FACTORS, 32)
    launcher = BatchLauncher(fmu_paths[2])
    names = [f.parameter for f in FACTORS]
    numbers, _ = launcher.launch(names, points[[5, 200]], stop_time=0.2)
    direct = launcher.metric_arrays(numbers, launcher.readouts(names, points[[5, 200]]))
    for k, name in enumerate(OUTPUTS):
        np.testing.assert_array_equal(outputs[[5, 200], k], direct[name])
    # the indices are SALib's analysis of those launches, capped at the horizon, to rounding
    table = result.indices.set_index(["output", "factor"])
    problem = {"num_vars": len(FACTORS), "names": [f.name for f in FACTORS],
               "bounds": [f.bounds() for f in FACTORS]}
    for k, name in enumerate(OUTPUTS):
        values = outputs[:, k]
        missing = ~np.isfinite(values)
        assert result.capped.get(name, 0.0) == missing.mean()
        assert name in CAPPED or not missing.any()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            expected = salib_analyze.analyze(problem, np.where(missing, 0.2, values),
                                             calc_second_order=False, num_resamples=2)
        for kind in ("S1", "ST"):
            np.testing.assert_allclose(table.loc[name][kind], expected[kind], atol=1e-10)
    assert (table.ST_conf > 0).all()
    summary = json.loads((tmp_path / "study" / "study.json").read_text())
    assert summary["launches"] == result.launches and summary["seed"] == 0
    assert summary["capped"] == result.capped and result.peak_rss > 0


def test_blocks_are_taken_in_sample_order_through_a_bounded_window(monkeypatch):
    """However many blocks a study has, at most IN_FLIGHT per worker are out at once, and
    blocks that finish out of order are taken in order."""
    executor = ShuffledExecutor()
    original_wait = cf.wait

    def wait(futures, return_when):
        executor.run_newest()
        return original_wait(futures, return_when=return_when)
    monkeypatch.setattr(study_module.cf, "wait", wait)
    blocks = [(10 * k, np.full((10, 1), float(k))) for k in range(25)]
    taken = []
    run_blocks(executor, lambda rows: rows * 2, blocks, lambda first, v: taken.append(
        (first, v[0, 0])), workers=2)
    assert taken == [(10 * k, 2.0 * k) for k in range(25)]
    assert executor.most == study_module.IN_FLIGHT * 2 < len(blocks)


def state_values(study):
    """How many numbers the study's client state holds in arrays (its sums, caps, counts)."""
    held = [value for value in (*vars(study).values(), *vars(study.sums).values())
            if isinstance(value, np.ndarray)]
    return sum(value.size for value in held)


def test_the_client_holds_as_many_numbers_for_a_study_64_times_larger(tmp_path):
    """The structural check behind the README's claim (memory itself is measured in
    bench/bench_sobol_memory.py): after every block, the study's state holds the same
    number of values for 64 x 7 launches and for 4,096 x 7."""
    counts = {}
    for n in (64, 4096):
        study = ishigami_study(tmp_path / str(n), n, block=64)
        seen = set()
        original = study.take

        def take(first, values, study=study, seen=seen, original=original):
            original(first, values)
            seen.add(state_values(study))
        study.take = take
        run_study(study, ishigami_block, InlineExecutor())
        assert len(seen) == 1 and study.done == study.launches
        counts[n] = seen.pop()
    assert counts[64] == counts[4096]


def test_an_interrupted_study_resumes_to_the_same_bytes(tmp_path):
    whole = ishigami_study(tmp_path / "whole", 256, block=16, keep_outputs=True)
    run_study(whole, ishigami_block, InlineExecutor())
    whole.finish()
    folder = tmp_path / "resumed"
    first_run = ishigami_study(folder, 256, block=16, keep_outputs=True)
    original = first_run.take

    def take(first, values):  # Ctrl-C when the fifth block arrives
        if first == 4 * 16 * 7:
            raise KeyboardInterrupt
        original(first, values)
    first_run.take = take
    with pytest.raises(KeyboardInterrupt):
        run_study(first_run, ishigami_block, InlineExecutor())
    state = json.loads((folder / "state.json").read_text())
    assert state["launches_done"] == 4 * 16 * 7  # the four blocks before the interruption
    again = ishigami_study(folder, 256, block=16, keep_outputs=True, resume=True)
    assert again.resumed == 4 * 16 * 7
    run_study(again, ishigami_block, InlineExecutor())
    again.finish()
    assert _files(folder) == _files(tmp_path / "whole")
    with pytest.raises(SlingctlError, match=r"made with n 256 \(now 512\)"):
        ishigami_study(folder, 512, block=16, keep_outputs=True, resume=True)
    (folder / "state.json").write_text('{"sums": {"factors": 5}}')
    with pytest.raises(SlingctlError, match="its state.json cannot be read"):
        ishigami_study(folder, 256, block=16, keep_outputs=True, resume=True)


def test_a_failed_launch_stops_the_study_naming_its_values(tmp_path):
    def failing(rows):
        values = ishigami_block(rows)
        values[3, 0] = np.nan
        return values
    study = ishigami_study(tmp_path / "s", 16, block=8)
    with pytest.raises(SlingctlError, match=r"1 of the launches 0 to 55 failed, the first at "
                       r"radial\.E = [0-9.e+]+, .*release\.y0 = .*narrow the factors' ranges"):
        run_study(study, failing, InlineExecutor())


def test_a_block_whose_workers_keep_dying_is_a_clear_error():
    class KilledWorker(Exception):
        """As distributed.scheduler names it."""

    def lost(rows):
        raise KilledWorker("Attempted to run task run_block-1 on 4 different workers")
    with pytest.raises(SlingctlError, match="block of launches from 0 lost its Dask worker "
                       "each time .* --resume"):
        run_blocks(InlineExecutor(), lost, [(0, np.zeros((2, 1)))], lambda *a: None)


def test_the_cli_resumes_an_interrupted_study_to_the_same_bytes(fmu_paths, tmp_path, capsys,
                                                                monkeypatch):
    command = ["sobol", "--n", "8", "--workers", "1", "--fmu", str(fmu_paths[2]), "-o"]
    assert main(command + [str(tmp_path / "whole")]) == 0
    finish = Study.finish

    def interrupt(self):
        raise KeyboardInterrupt
    monkeypatch.setattr(Study, "finish", interrupt)  # after every launch is summed and saved
    folder = tmp_path / "study"
    assert main(command + [str(folder)]) == 130
    err = capsys.readouterr().err
    assert f"interrupted; the finished launches are summed in {partial_folder(folder)}" in err
    assert "--resume" in err and not folder.exists()
    monkeypatch.setattr(Study, "finish", finish)
    assert main(command + [str(folder)]) == 2  # without --resume: not silently started anew
    assert "holds an unfinished Sobol study: continue it (--resume)" in capsys.readouterr().err
    assert main(command + [str(folder), "--resume"]) == 0
    assert "56 launches (56 of them done before)" in capsys.readouterr().out
    assert _files(folder) == _files(tmp_path / "whole")
    assert not partial_folder(folder).exists()


def test_cli_refuses_a_size_that_is_not_a_power_of_two(capsys):
    assert main(["sobol", "--n", "100"]) == 2
    assert "power of 2" in capsys.readouterr().err
