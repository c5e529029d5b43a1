"""Sweeps: designs, the result file, one launch into a row, the process pool, the CLI, and an
interrupted sweep (SIGKILL and Ctrl-C) resumed to the same file as an uninterrupted one."""

import math
import os
import re
import signal
import subprocess
import sys
import time
from concurrent.futures import Executor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import psutil
import pytest

from slingctl import Simulator, SlingctlError, step_metrics
from slingctl.cli import main
from slingctl.provenance import sidecar_path
from slingctl.sweep import (axis, dask_client, factorial, latin_hypercube, log_multiples,
                            product, run_sweep, sobol)
from slingctl.batch import BatchLauncher
from slingctl.readout import refined_interval
from slingctl.sweep.evaluate import RESULT_COLUMNS, LaunchSettings, evaluate, evaluate_batch
from slingctl.sweep.store import ResultFile, format_cell

ROOT = Path(__file__).resolve().parents[1]
SOLVER_FAILS = {"spider.mass": 1e-9}          # in range, but the state blows up at once
OUT_OF_RANGE = {"spider.mass": 10.0}          # valid range [1e-9, 1] kg
ON_ANCHOR = {"release.x0": -0.03395, "release.y0": 0.0}  # the FMU refuses to initialise
# the CLI sweep that is interrupted: 240 launches, half of which fail in the solver
CLI_DESIGN = ["--preset", "sim2", "--log-multiples", "radial.stiffnessScale=0.3:3:120",
              "--grid", "spider.mass=1.6mg,1e-9", "--chunk-size", "8", "--workers", "2",
              "--no-progress"]


# -- designs -------------------------------------------------------------------------------------

def test_factorial_is_every_combination_last_axis_fastest():
    sets = factorial({"radial.E": [3e9, 4.5e9], "web.dragScale": [0.5, 1.0, 2.0]})
    assert sets == [{"radial.E": e, "web.dragScale": d}
                    for e in (3e9, 4.5e9) for d in (0.5, 1.0, 2.0)]


def test_product_refuses_a_parameter_set_twice():
    with pytest.raises(SlingctlError, match="web.dragScale is set by two parts"):
        product(axis("web.dragScale", [1, 2]), log_multiples("web.dragScale", 0.1, 10, 3))


def test_log_multiples_are_log_spaced_with_clean_decades():
    values = [s["radial.stiffnessScale"] for s in
              log_multiples("radial.stiffnessScale", 0.01, 100, 9)]
    assert values[::2] == [0.01, 0.1, 1.0, 10.0, 100.0]
    assert np.allclose(np.diff(np.log10(values)), 0.5, rtol=0, atol=1e-12)
    assert [s["radial.E"] for s in log_multiples("radial.E", 0.5, 2, 3, reference=4.5e9)] == \
        [2.25e9, 4.5e9, 9e9]


@pytest.mark.parametrize("low, high, n", [(0, 1, 3), (2, 1, 3), (0.1, 10, 1), (0.1, 10, 0)])
def test_log_multiples_reject_bad_ranges(low, high, n):
    with pytest.raises(SlingctlError, match="radial.stiffnessScale"):
        log_multiples("radial.stiffnessScale", low, high, n)


def _strata(values, low, high, n):
    return sorted(np.floor((np.asarray(values) - low) / (high - low) * n).astype(int))


def test_latin_hypercube_hits_every_stratum_once_and_repeats_with_its_seed():
    ranges = {"radial.E": (1e9, 1e10), "web.dragScale": (0.1, 10.0)}
    sets = latin_hypercube(ranges, 20, seed=7, log={"web.dragScale"})
    assert len(sets) == 20
    assert _strata([s["radial.E"] for s in sets], 1e9, 1e10, 20) == list(range(20))
    logs = np.log([s["web.dragScale"] for s in sets])
    assert _strata(logs, math.log(0.1), math.log(10.0), 20) == list(range(20))
    assert latin_hypercube(ranges, 20, seed=7, log={"web.dragScale"}) == sets
    assert latin_hypercube(ranges, 20, seed=8, log={"web.dragScale"}) != sets


def test_sobol_is_balanced_and_needs_a_power_of_two():
    sets = sobol({"tension.E": (1e9, 1e10), "radial.stiffnessScale": (0.5, 2.0)}, 16, seed=3)
    assert _strata([s["tension.E"] for s in sets], 1e9, 1e10, 16) == list(range(16))
    assert sobol({"tension.E": (1e9, 1e10), "radial.stiffnessScale": (0.5, 2.0)}, 16,
                 seed=3) == sets
    with pytest.raises(SlingctlError, match=r"power of 2 \(e\.g\. 16 or 32\), not 20"):
        sobol({"tension.E": (1e9, 1e10)}, 20)


@pytest.mark.parametrize("ranges, log, message", [
    ({"radial.E": (2e9, 1e9)}, (), "low < high"),
    ({"web.dragScale": (0.0, 10.0)}, ("web.dragScale",), "log-scale range needs low > 0"),
    ({"web.dragScale": (0.1, 10.0)}, ("radial.E",), "radial.E, which has no range"),
    ({}, (), "at least one parameter range")])
def test_samples_reject_bad_ranges(ranges, log, message):
    with pytest.raises(SlingctlError, match=message):
        latin_hypercube(ranges, 4, seed=0, log=log)


# -- the result file -----------------------------------------------------------------------------

def test_cells_are_exact_and_one_line():
    assert format_cell(0.1 + 0.2) == "0.30000000000000004"
    assert float(format_cell(1 / 3)) == 1 / 3
    assert [format_cell(v) for v in (None, math.nan, True, 8, "a\nb  c", np.float64(0.1),
                                     np.int64(3))] == ["", "", "True", "8", "a b c", "0.1", "3"]


def test_result_file_resumes_without_a_truncated_line_and_finishes_sorted(tmp_path):
    path, columns = tmp_path / "r.csv", ("index", "a", "status")
    with ResultFile.open(path, columns) as store:
        store.append([["2", "0.5", "ok"], ["0", "0.1", "ok"]])
    with open(path, "a") as handle:
        handle.write("1,0.3,o")  # a kill in the middle of a line
    with pytest.raises(SlingctlError, match="r.csv exists"):
        ResultFile.open(path, columns)
    with pytest.raises(SlingctlError, match="other columns"):
        ResultFile.open(path, ("index", "b", "status"), resume=True)
    store = ResultFile.open(path, columns, resume=True)
    assert sorted(store.done) == [0, 2]
    store.append([["1", "0.3", "ok"], ["0", "0.1", "ok"]])  # a repeat keeps the first row
    assert store.finish() == [["0", "0.1", "ok"], ["1", "0.3", "ok"], ["2", "0.5", "ok"]]
    assert path.read_text() == "index,a,status\n0,0.1,ok\n1,0.3,ok\n2,0.5,ok\n"
    with pytest.raises(SlingctlError, match="line 2 is not a row"):
        path.write_text("index,a,status\n0,0.1\n")
        ResultFile.open(path, columns, resume=True)


MULTIBYTE_WRITER = """
import os, signal, sys
from slingctl.sweep.store import ResultFile
store = ResultFile.open(sys.argv[1], ("index", "a", "status", "error"))
store.append([["0", "0.1", "failed", "needs 3 µJ"], ["1", "0.2", "ok", ""]])
store._handle.buffer.write("2,0.3,failed,needs 4 µJ\\n".encode()[:-3])  # ends inside µ
store._handle.flush()
print("written", flush=True)
signal.pause()
"""


def test_a_sweep_killed_inside_a_multibyte_character_resumes(tmp_path):
    """A real kill while the last line ends half-way into "µ": the finished rows are kept."""
    path, columns = tmp_path / "r.csv", ("index", "a", "status", "error")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))])}
    process = subprocess.Popen([sys.executable, "-c", MULTIBYTE_WRITER, str(path)], env=env,
                               stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "written"
    process.send_signal(signal.SIGKILL)
    assert process.wait(timeout=30) == -signal.SIGKILL
    assert path.read_bytes().endswith(b"needs 4 \xc2")
    store = ResultFile.open(path, columns, resume=True)
    assert sorted(store.done) == [0, 1] and store.done[0][3] == "needs 3 µJ"
    store.append([["2", "0.3", "failed", "needs 4 µJ"]])
    assert [row[0] for row in store.finish()] == ["0", "1", "2"]
    assert path.read_text(encoding="utf-8").endswith("2,0.3,failed,needs 4 µJ\n")


@pytest.mark.parametrize("index", ["²", "١", "0x1", "-1", " 1"])
def test_an_index_that_is_not_ascii_digits_is_a_damaged_line(tmp_path, index):
    path, columns = tmp_path / "r.csv", ("index", "a", "status")
    path.write_text(f"index,a,status\n0,0.1,ok\n{index},0.3,ok\n", encoding="utf-8")
    with pytest.raises(SlingctlError, match="line 3 is not a row of this sweep: delete that "
                                            "line and resume again"):
        ResultFile.open(path, columns, resume=True)


def test_a_line_that_is_not_utf8_is_named_and_mended_without_losing_rows(tmp_path):
    path, columns = tmp_path / "r.csv", ("index", "a", "status")
    path.write_bytes(b"index,a,status\n0,0.1,ok\n1,\xff,ok\n2,0.3,ok\n")
    with pytest.raises(SlingctlError, match="line 3 is not UTF-8 text") as error:
        ResultFile.open(path, columns, resume=True)
    assert "--overwrite would discard every finished row" in str(error.value)
    path.write_bytes(b"index,a,status\n0,0.1,ok\n2,0.3,ok\n")  # the line deleted, as advised
    assert sorted(ResultFile.open(path, columns, resume=True).done) == [0, 2]


def test_cli_resume_of_a_hand_edited_index_is_one_line(fmu_paths, tmp_path, capsys):
    path = tmp_path / "s.csv"
    assert main(["sweep", "--grid", "web.dragScale=1,2", "--no-progress", "-o", str(path)]) == 0
    path.write_text(path.read_text().replace("\n1,", "\n²,"), encoding="utf-8")
    assert main(["sweep", "--grid", "web.dragScale=1,2", "--no-progress", "-o", str(path),
                 "--resume"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "line 3 is not a row of this sweep" in lines[-1], lines


# -- one launch, one row -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def sim(fmu_paths):
    with Simulator(fmu_paths[2]) as simulator:
        yield simulator


def test_row_holds_every_metric_with_the_rest_point_as_final_value(sim):
    row = evaluate(sim, LaunchSettings("sim2"), {"web.dragScale": 1.0})
    # read again on the grid that gives the 10 % crossing (2.8 ms after the release) 8 intervals
    assert row["output_interval"] == pytest.approx(0.2 / 574)
    trajectory = sim.launch(sim.resolve("sim2"), output_interval=row["output_interval"],
                            outputs=["position.y"])
    expected = step_metrics(trajectory.time, trajectory.y, final_value=0.0).to_dict()
    assert set(row) == set(RESULT_COLUMNS)
    assert row["status"] == "ok" and row["error"] is None and row["reasons"] is None
    assert row["final_value"] == 0.0 and row["step"] == pytest.approx(0.012, rel=1e-12)
    for name, value in expected.items():
        if name != "reasons":
            assert row[name] == value, name
    assert row["peak"] == pytest.approx(0.01481, rel=1e-3)  # MODEL.md section 6, Simulation 2


def test_a_launch_that_never_settles_says_why(sim):
    row = evaluate(sim, LaunchSettings("sim2"), {"web.dragScale": 0.01})
    assert row["status"] == "ok" and math.isnan(row["settling_time_relative"])
    assert "settling_time_relative: never settles" in row["reasons"]
    assert not math.isnan(row["rise_time"]) and "rise_time" not in row["reasons"]


@pytest.mark.parametrize("parameters, message", [
    (OUT_OF_RANGE, "spider.mass = 10.0 kg is outside its valid range"),
    (SOLVER_FAILS, "the launch failed at doStep.*NaN or infinite"),
    (ON_ANCHOR, "lies on a radial anchor"),
    ({"radial.count": 2.5}, "radial.count is a whole number")])
def test_a_failing_set_is_a_failed_row_with_its_message(sim, parameters, message):
    row = evaluate(sim, LaunchSettings("sim2"), parameters)
    assert row["status"] == "failed"
    assert re.search(message, row["error"])
    assert all(row[name] is None for name in ("rise_time", "peak", "overshoot", "reasons"))


def test_refinement_gives_the_rise_time_its_samples():
    grid = (0.2, 5e-4, 16)  # stop time, output interval, rise samples
    assert refined_interval(0.0096, *grid) is None       # 19 intervals: enough
    assert refined_interval(0.0016, *grid) == pytest.approx(0.2 / 2000)
    assert refined_interval(1e-9, *grid) == pytest.approx(0.2 / 50_000)  # capped
    assert refined_interval(math.nan, *grid) is None
    assert refined_interval(0.0016, 0.2, 5e-4, 0) is None


@pytest.mark.parametrize("parameters", [{}, {"radial.stiffnessScale": 100.0},
                                        {"web.dragScale": 100.0}])
def test_default_grid_reads_metrics_to_about_1e3(sim, parameters):
    """The sweep's grid (0.5 ms, refined for fast rises) against a 0.01 ms grid."""
    row = evaluate(sim, LaunchSettings("sim2"), parameters)
    fine = sim.launch(sim.resolve("sim2", parameters), output_interval=1e-5,
                      outputs=["position.y"])
    exact = step_metrics(fine.time, fine.y, final_value=0.0)
    for name in ("rise_time", "peak", "peak_time", "settling_time_relative",
                 "settling_time_absolute", "settling_time_paper"):
        if not math.isnan(getattr(exact, name)):
            assert row[name] == pytest.approx(getattr(exact, name), rel=1.5e-3), name
    assert row["overshoot"] == pytest.approx(exact.overshoot, abs=1.5e-3)


# -- sweeps on the process pool ------------------------------------------------------------------

class RefusingExecutor(Executor):
    """An executor that fails the test if anything is submitted to it."""

    def submit(self, *args, **kwargs):
        raise AssertionError("work was submitted")


@pytest.fixture(scope="module")
def pool_sweep(fmu_paths, tmp_path_factory):
    """A sweep with failures, 0.1x-30x stiffness, run on a pool of 2 processes."""
    sets = (product(log_multiples("radial.stiffnessScale", 0.1, 30, 6),
                    axis("web.dragScale", [0.5, 2.0]))
            + [OUT_OF_RANGE, SOLVER_FAILS, ON_ANCHOR, {"tension.stiffnessScale": 0.0}])
    path = tmp_path_factory.mktemp("pool") / "pool.csv"
    result = run_sweep(sets, output=path, base="sim2", workers=2, chunk_size=3,
                       fmu=fmu_paths[2], progress=False)
    return sets, result


def test_pool_sweep_records_failures_and_completes_the_rest(pool_sweep):
    sets, result = pool_sweep
    frame = result.to_dataframe()
    assert (result.launches, result.failed, result.reused) == (len(sets), 3, 0)
    assert list(frame.index) == list(range(len(sets)))
    failed = frame[frame.status == "failed"]
    assert list(failed.index) == [12, 13, 14]
    assert failed.loc[12, "error"].startswith("spider.mass = 10.0 kg is outside")
    assert "NaN or infinite" in failed.loc[13, "error"]
    ok = frame[frame.status == "ok"]
    assert ok.peak.notna().all() and ok.error.isna().all()
    # metrics located as events on the solver's continuous output: no grid
    assert ok.output_interval.isna().all() and (ok.convention == "events").all()


def test_pool_sweep_equals_launching_each_set_here(pool_sweep, sim):
    sets, result = pool_sweep
    frame = result.to_dataframe()
    launcher = BatchLauncher(sim.fmu)
    for index in (0, 9, 13, 15):
        row = evaluate_batch(launcher, LaunchSettings("sim2"), [sets[index]])[0]
        for name in RESULT_COLUMNS:
            stored, expected = frame.loc[index, name], row[name]
            if expected is None or (isinstance(expected, float) and math.isnan(expected)):
                assert isinstance(stored, float) and math.isnan(stored), name
            elif isinstance(expected, str):
                assert stored == format_cell(expected), name
            else:
                assert stored == expected, name


def test_any_executor_runs_a_sweep_and_the_bar_counts_launches(fmu_paths, tmp_path, capfd):
    sets = axis("web.dragScale", [0.5, 1.0, 2.0])
    with ThreadPoolExecutor(2) as threads:  # one Simulator per thread
        run_sweep(sets, output=tmp_path / "a.csv", fmu=fmu_paths[2], executor=threads)
        assert "3/3" in capfd.readouterr().err
        run_sweep(sets, output=tmp_path / "b.csv", fmu=fmu_paths[2], executor=threads,
                  progress=False)
    assert capfd.readouterr().err == ""
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def _copy_results(source: Path, target: Path) -> Path:
    """Copy a results file and its sidecar."""
    target.write_bytes(source.read_bytes())
    sidecar_path(target).write_bytes(sidecar_path(source).read_bytes())
    return target


def test_resuming_a_finished_sweep_launches_nothing(pool_sweep, fmu_paths, tmp_path):
    sets, result = pool_sweep
    copy = _copy_results(result.path, tmp_path / "copy.csv")
    again = run_sweep(sets, output=copy, base="sim2", resume=True, fmu=fmu_paths[2],
                      executor=RefusingExecutor(), progress=False)
    assert (again.launches, again.failed, again.reused) == (len(sets), 3, len(sets))
    assert copy.read_bytes() == result.path.read_bytes()


def test_resume_refuses_another_sweeps_file(pool_sweep, fmu_paths, tmp_path):
    _, result = pool_sweep
    copy = _copy_results(result.path, tmp_path / "copy.csv")
    other = product(log_multiples("radial.stiffnessScale", 0.1, 30, 6),
                    axis("web.dragScale", [0.5, 3.0]))
    with pytest.raises(SlingctlError, match="holds another sweep"):
        run_sweep(other, output=copy, base="sim2", resume=True, fmu=fmu_paths[2])


@pytest.mark.parametrize("sets, kwargs, message", [
    ([], {}, "no parameter sets"),
    ([{"radial.stifness": 1.0}], {}, "unknown parameter in the parameter sets: radial.stifness"),
    ([{}], {"base": "sim9"}, "unknown preset 'sim9'"),
    ([{}], {"base": {"spider.mass": -1.0}}, "spider.mass = -1.0 kg is outside"),
    ([{}], {"output_interval": 3e-3, "stop_time": 0.2}, "not a whole number"),
    ([{}], {"chunk_size": 0}, "chunk size must be at least 1"),
    ([{}], {"workers": 0}, "number of workers must be at least 1")])
def test_mistakes_of_the_whole_sweep_are_errors(fmu_paths, tmp_path, sets, kwargs, message):
    with pytest.raises(SlingctlError, match=message):
        run_sweep(sets, output=tmp_path / "x.csv", fmu=fmu_paths[2], **kwargs)
    assert not (tmp_path / "x.csv").exists()


def test_dask_missing_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(SlingctlError, match=r"pip install 'slingctl\[dask\]'"):
        with dask_client(local_workers=1):
            pass


# -- the command line ----------------------------------------------------------------------------

def test_cli_builds_the_design_from_its_options(fmu_paths, tmp_path, capsys):
    path = tmp_path / "cli.csv"
    assert main(["sweep", "--preset", "sim2", "--grid", "radial.E=3GPa,6GPa",
                 "--lhs", "web.dragScale=0.5:2:log", "--samples", "3", "--seed", "1",
                 "--no-progress", "--workers", "1", "--fmu", str(fmu_paths[2]),
                 "-o", str(path), "--json"]) == 0
    assert '"launches": 6' in capsys.readouterr().out
    lines = path.read_text().splitlines()
    assert lines[0].startswith("index,radial.E,web.dragScale,status,error,output_interval,")
    expected = product(axis("radial.E", [3e9, 6e9]),
                       latin_hypercube({"web.dragScale": (0.5, 2.0)}, 3, seed=1,
                                       log={"web.dragScale"}))
    cells = [line.split(",")[:3] for line in lines[1:]]
    assert cells == [[str(i), repr(s["radial.E"]), repr(s["web.dragScale"])]
                     for i, s in enumerate(expected)]


@pytest.mark.parametrize("options, message", [
    (["--grid", "spider.mass=10"], "spider.mass = 10.0 kg is outside its valid range"),
    (["--log-multiples", "radial.stiffnessScale=0.1:10"], "is not NAME=LOW:HIGH:N"),
    (["--lhs", "radial.E=1GPa:2GPa"], "need --samples N"),
    (["--lhs", "radial.E=1GPa:2GPa", "--sobol", "web.dragScale=1:2", "--samples", "4"],
     "not both"),
    ([], "nothing to sweep")])
def test_cli_mistakes_are_one_line_errors(fmu_paths, tmp_path, capsys, options, message):
    assert main(["sweep", *options, "-o", str(tmp_path / "e.csv"), "--fmu",
                 str(fmu_paths[2])]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_cli_resume_and_overwrite_exclude_each_other(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--grid", "radial.E=1GPa", "--resume", "--overwrite",
              "-o", str(tmp_path / "e.csv")])
    assert "not allowed with argument --resume" in capsys.readouterr().err


def _data_lines(path: Path) -> int:
    if not path.exists():
        return 0
    return max(0, path.read_bytes().count(b"\n") - 1)


@pytest.fixture(scope="module")
def uninterrupted(fmu_paths, tmp_path_factory):
    """The CLI sweep of CLI_DESIGN run to its end, in this process."""
    path = tmp_path_factory.mktemp("cli") / "full.csv"
    # other chunks than the interrupted run's (the last --chunk-size wins): same file
    assert main(["sweep", *CLI_DESIGN, "--chunk-size", "13", "-o", str(path)]) == 0
    return path


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_interrupted_sweep_resumes_to_the_same_file(uninterrupted, tmp_path, sig):
    path = tmp_path / "sweep.csv"
    command = [sys.executable, "-m", "slingctl", "sweep", *CLI_DESIGN, "-o", str(path)]
    path_entries = [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(
        os.pathsep) if p]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path_entries)}
    with open(tmp_path / "stderr.txt", "w") as stderr:
        process = subprocess.Popen(command, cwd=ROOT, env=env, stderr=stderr)
        try:
            deadline = time.monotonic() + 120
            while _data_lines(path) < 16 and process.poll() is None:
                assert time.monotonic() < deadline, "the sweep wrote no rows in 120 s"
                time.sleep(0.005)
            workers = psutil.Process(process.pid).children(recursive=True)
            process.send_signal(sig)
            code = process.wait(timeout=60)
        finally:
            if process.poll() is None:
                process.kill()
    _, alive = psutil.wait_procs(workers, timeout=20)
    for leftover in alive:
        leftover.kill()
    assert not alive, "the interrupted sweep left worker processes running"
    written = _data_lines(path)
    assert 16 <= written < 240, "the sweep was not interrupted part-way"
    if sig == signal.SIGINT:
        assert code == 130
        assert "--resume to continue" in (tmp_path / "stderr.txt").read_text()
    else:
        assert code == -signal.SIGKILL
    assert main(["sweep", *CLI_DESIGN, "-o", str(path), "--resume"]) == 0
    assert path.read_bytes() == uninterrupted.read_bytes()
    text = uninterrupted.read_text()
    assert text.count(",failed,") == 120 and "NaN or infinite" in text
