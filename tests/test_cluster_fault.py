"""A cluster as users run one, with a fault: `dask scheduler` and `dask worker` processes
started on loopback as on a cluster, a Sobol study and a sweep sent to them, and one worker
killed (SIGKILL) while it has blocks or chunks running. The scheduler sends them to the
worker that is left; the run finishes, and its files are the same bytes as an undisturbed
run's in this process."""

import concurrent.futures as cf
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from processes import stop

import slingctl
from slingctl.sweep import latin_hypercube, run_sweep
from slingctl.sweep.executors import InlineExecutor, dask_client
from slingctl.sweep.study import sobol_study

distributed = pytest.importorskip("distributed")
pytestmark = pytest.mark.skipif(os.name == "nt", reason="SIGKILL is POSIX")

CHECKOUT = Path(slingctl.__file__).resolve().parents[1]
START_SECONDS = 120


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(Path(folder).iterdir())}


class Cluster:
    """A `dask scheduler` and `dask worker` processes (no nanny: a killed worker stays dead),
    importing slingctl from this checkout."""

    def __init__(self, folder: Path):
        self.folder, self.processes = folder, {}
        self.env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            [str(CHECKOUT), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))])}
        self.file = folder / "scheduler.json"
        self.scheduler = self._start("scheduler", ["scheduler", "--host", "127.0.0.1",
                                                   "--port", "0", "--no-dashboard",
                                                   "--scheduler-file", str(self.file)])
        deadline = time.monotonic() + START_SECONDS
        while not self.file.exists():
            assert self.scheduler.poll() is None and time.monotonic() < deadline, self.log("scheduler")
            time.sleep(0.1)
        self.address = json.loads(self.file.read_text())["address"]
        self.workers = 0

    def _start(self, name, arguments):
        log = open(self.folder / f"{name}.log", "w")
        process = subprocess.Popen([sys.executable, "-m", "dask", *arguments], stdout=log,
                                   stderr=subprocess.STDOUT, env=self.env, cwd=self.folder)
        log.close()
        return process

    def log(self, name):
        return (self.folder / f"{name}.log").read_text()

    def add_worker(self):
        name = f"worker{self.workers}"
        self.workers += 1
        process = self._start(name, ["worker", "--scheduler-file", str(self.file),
                                     "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                     "--name", name])
        self.processes[process.pid] = process

    def close(self):
        stop([*self.processes.values(), self.scheduler], timeout=30)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    cluster = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        yield cluster
    finally:
        cluster.close()


def two_workers(cluster, client):
    """Start workers until two are alive; wait for them."""
    alive = sum(process.poll() is None for process in cluster.processes.values())
    for _ in range(2 - alive):
        cluster.add_worker()
    client.wait_for_workers(2, timeout=START_SECONDS)


def kill_a_busy_worker(cluster, client) -> int:
    """SIGKILL a worker (one this test started) that has tasks running; how many it had."""
    while True:
        busy = {address: len(keys) for address, keys in client.processing().items() if keys}
        if busy:
            break
        time.sleep(0.005)
    victim = max(busy, key=busy.get)
    process = cluster.processes[client.run(os.getpid, workers=[victim])[victim]]
    process.send_signal(signal.SIGKILL)
    process.wait()
    return busy[victim]


class KillingExecutor(cf.Executor):
    """The client's executor, killing a busy worker when the `after`-th block is submitted
    (the study submits a block whenever one is taken: `after` - window blocks are done)."""

    def __init__(self, cluster, client, after):
        self.cluster, self.client, self.after = cluster, client, after
        self.inner, self.submitted, self.had = client.get_executor(pure=False), 0, None

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        if self.submitted == self.after:
            self.had = kill_a_busy_worker(self.cluster, self.client)
        return self.inner.submit(fn, *args, **kwargs)


def test_a_study_loses_a_worker_and_ends_in_the_same_bytes(cluster, fmu_paths, tmp_path,
                                                            capfd):
    arguments = dict(n=256, fmu=fmu_paths[2], block=8, keep_outputs=True, seed=5)
    sobol_study(tmp_path / "undisturbed", executor=InlineExecutor(), **arguments)
    with dask_client(scheduler=cluster.address) as client:
        two_workers(cluster, client)
        executor = KillingExecutor(cluster, client, after=12)  # 32 blocks; window 6
        result = sobol_study(tmp_path / "disturbed", executor=executor, workers=2,
                             **arguments)
        assert executor.had >= 1  # the killed worker had blocks running: they ran again
        assert len(client.scheduler_info()["workers"]) == 1
    assert result.launches == 256 * 7
    assert _files(tmp_path / "disturbed") == _files(tmp_path / "undisturbed")
    assert "Remove worker" in cluster.log("scheduler")
    err = capfd.readouterr().err
    assert "distributed" not in err and "Traceback" not in err  # the client says nothing of it


def test_a_sweep_loses_a_worker_and_ends_in_the_same_bytes(cluster, fmu_paths, tmp_path):
    sets = latin_hypercube({"radial.E": (2e9, 8e9), "web.dragScale": (0.5, 2.0)}, 3000,
                           seed=2)
    arguments = dict(fmu=fmu_paths[2], chunk_size=25, progress=False)
    (tmp_path / "undisturbed").mkdir()
    run_sweep(sets, output=tmp_path / "undisturbed" / "s.csv", executor=InlineExecutor(),
              **arguments)
    output = tmp_path / "disturbed" / "s.csv"
    with dask_client(scheduler=cluster.address) as client:
        two_workers(cluster, client)
        had = []

        def kill_when_a_tenth_is_written():
            while not output.exists() or output.read_text().count("\n") < 300:
                time.sleep(0.005)
            had.append(kill_a_busy_worker(cluster, client))
        killer = threading.Thread(target=kill_when_a_tenth_is_written, daemon=True)
        output.parent.mkdir()
        killer.start()
        result = run_sweep(sets, output=output, executor=client, **arguments)
        killer.join(timeout=60)
        assert had and had[0] >= 1
        assert len(client.scheduler_info()["workers"]) == 1
    assert result.launches == 3000 and result.failed == 0
    assert _files(output.parent) == _files(tmp_path / "undisturbed")
