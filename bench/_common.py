"""What the benchmark scripts share: the machine's load, the bare-C baseline, running a command."""

from __future__ import annotations

import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
BASELINE_SOURCE = ROOT.parent / "shared" / "bench" / "rk4_baseline.c"


def machine() -> dict:
    """CPU count, load averages, Python version and the date (UTC)."""
    return {"cpus": os.cpu_count(), "load": [round(v, 2) for v in os.getloadavg()],
            "python": platform.python_version(), "machine": platform.machine(),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}


def machine_speed_ms(rounds: int = 2) -> float:
    """Milliseconds of a fixed pure-Python loop (the fastest of `rounds`): this machine's
    single-core speed at the moment. This VM's speed switches between states about 1.5x apart
    for tens of seconds at a time, and timings follow it (bench_dashboard.py records it after
    each change)."""
    best = math.inf
    for _ in range(rounds):
        start = time.perf_counter()
        total = 0
        for i in range(300_000):
            total += i * i % 7
        best = min(best, time.perf_counter() - start)
    return 1e3 * best


def build_baseline(folder: Path) -> Path:
    """Compile ../shared/bench/rk4_baseline.c (cc -O2) into `folder`."""
    binary = folder / "rk4"
    subprocess.run(["cc", "-O2", "-o", str(binary), str(BASELINE_SOURCE), "-lm"], check=True)
    return binary


def baseline_rate(binary: Path, launches: int) -> float:
    """Launches per second of two baseline processes side by side (h = 1e-4 s, the rate of
    two cores), each running `launches` 200 ms launches; process wall clock."""
    start = time.perf_counter()
    runs = [subprocess.Popen([str(binary), "1e-4", str(launches)], stdout=subprocess.DEVNULL)
            for _ in range(2)]
    for run in runs:
        run.wait()
    return 2 * launches / (time.perf_counter() - start)


def timed(command: list[str], cwd: Path | None = None) -> dict:
    """Run `command` (slingctl from this checkout) to its end: wall seconds, the CPU seconds of
    it and its children, and its standard output."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    result = subprocess.run(command, cwd=cwd or tempfile.gettempdir(), env=env,
                            capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{result.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "cpu": cpu, "stdout": result.stdout}


def slingctl(*args: str) -> list[str]:
    """The command line of `python -m slingctl ARGS`."""
    return [sys.executable, "-m", "slingctl", *args]


def save(name: str, data: dict) -> Path:
    """Write `data` to bench/results/NAME.json (not committed)."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


def finish(name: str, results: dict) -> Path:
    """Record the machine after the run in `results`, print its load before and after, and
    :func:`save` them as NAME."""
    results["machine_after"] = after = machine()
    print(f"load before {results['machine_before']['load']}, after {after['load']} "
          f"({after['cpus']} CPUs)")
    path = save(name, results)
    print(f"saved {path}")
    return path
