"""Sweeps on a real Dask cluster: a scheduler and two workers started here as separate processes
on 127.0.0.1 give, byte for byte, the file a local process pool gives."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import distributed
import pytest
from pandas.testing import assert_frame_equal
from processes import stop

from slingctl import SlingctlError
from slingctl.cli import main
from slingctl.sweep import axis, dask_client, log_multiples, product, read_results, run_sweep

ROOT = Path(__file__).resolve().parents[1]
STARTUP_SECONDS = 90  # a loaded 2-core machine imports slingctl slowly
# the CLI test's design (its --grid axis varies slowest), then an out-of-range set and one the
# solver fails on; the stiff webs rerun on refined grids
SETS = (product(axis("web.dragScale", [0.5, 2.0]),
                log_multiples("radial.stiffnessScale", 0.1, 30, 8))
        + [{"spider.mass": 10.0}, {"spider.mass": 1e-9}])


def _dask(*arguments, log: Path) -> subprocess.Popen:
    """Start ``dask <arguments>`` in this interpreter, with slingctl importable."""
    path = [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    with open(log, "w") as handle:
        return subprocess.Popen([sys.executable, "-m", "dask", *arguments], cwd=ROOT, env=env,
                                stdout=handle, stderr=subprocess.STDOUT)


def _scheduler_address(scheduler_file: Path, scheduler: subprocess.Popen, log: Path) -> str:
    """The address in the scheduler file, once the scheduler has written it whole."""
    deadline = time.monotonic() + STARTUP_SECONDS
    while True:
        assert scheduler.poll() is None, log.read_text()
        assert time.monotonic() < deadline, "the scheduler did not start"
        try:
            return json.loads(scheduler_file.read_text())["address"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            time.sleep(0.1)


@pytest.fixture(scope="module")
def cluster(fmu_paths, tmp_path_factory):
    """A client of a scheduler and two single-threaded workers, each its own process."""
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    processes = []
    try:
        processes.append(_dask("scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--idle-timeout", "600s",
                               "--scheduler-file", str(scheduler_file),
                               log=folder / "scheduler.log"))
        address = _scheduler_address(scheduler_file, processes[0], folder / "scheduler.log")
        for k in range(2):
            processes.append(_dask("worker", "--scheduler-file", str(scheduler_file),
                                   "--nworkers", "1", "--nthreads", "1", "--no-nanny",
                                   "--no-dashboard", "--memory-limit", "0",
                                   "--death-timeout", "60", "--local-directory", str(folder),
                                   log=folder / f"worker{k}.log"))
        assert address.startswith("tcp://127.0.0.1:")
        with distributed.Client(address, timeout=STARTUP_SECONDS) as client:
            client.wait_for_workers(2, timeout=STARTUP_SECONDS)
            yield client
    finally:
        stop(processes[1:])
        stop(processes[:1])


@pytest.fixture(scope="module")
def pool_file(fmu_paths, tmp_path_factory):
    """The result file of SETS on a local pool of 2 processes."""
    path = tmp_path_factory.mktemp("pool") / "pool.csv"
    run_sweep(SETS, output=path, base="sim2", workers=2, chunk_size=3, progress=False,
              fmu=fmu_paths[2])
    return path


def test_dask_sweep_equals_the_process_pool_row_for_row(cluster, pool_file, tmp_path):
    path = tmp_path / "dask.csv"
    with distributed.get_task_stream(cluster) as tasks:
        result = run_sweep(SETS, output=path, base="sim2", executor=cluster, chunk_size=2,
                           progress=False)
    assert len({task["worker"] for task in tasks.data}) == 2, "one worker did all the work"
    assert (result.launches, result.failed) == (len(SETS), 2)
    assert path.read_bytes() == pool_file.read_bytes()
    frame = result.to_dataframe()
    assert list(frame.status.iloc[-2:]) == ["failed", "failed"]
    assert frame.peak.iloc[:-2].notna().all()


def test_cli_runs_on_the_scheduler(cluster, pool_file, tmp_path, capsys):
    path = tmp_path / "cli.csv"
    assert main(["sweep", "--preset", "sim2", "--grid", "web.dragScale=0.5,2",
                 "--log-multiples", "radial.stiffnessScale=0.1:30:8",
                 "--scheduler", cluster.scheduler.address, "--no-progress",
                 "-o", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["launches"] == 16
    expected = read_results(pool_file).iloc[:16].drop(columns="spider.mass")
    assert_frame_equal(read_results(path), expected, check_exact=True)


def test_an_unreachable_scheduler_is_a_clear_error():
    with pytest.raises(SlingctlError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        with dask_client("tcp://127.0.0.1:9", timeout=1):
            pass
