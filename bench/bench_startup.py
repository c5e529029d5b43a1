"""Benchmark: process wall clock of a 100-launch `slingctl sweep` (start-up included), beside the
bare interpreter and an interpreter importing numpy, run in the same script.

The sweep is a 10 x 10 log-spaced grid of radial stiffness and web drag (Simulation 2) with no
worker count given, so it runs in its own process (a pool costs more to start than 100
launches take); the same sweep with ``--workers 2`` shows what starting a pool costs. Medians of ``--repeats`` alternating runs; the machine is shared: the load
before and after is printed.

Usage: ``python bench/bench_startup.py [--repeats 7]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

from _common import machine, save, slingctl, timed

SWEEP = ["sweep", "--preset", "sim2", "--log-multiples", "radial.stiffnessScale=0.1:10:10",
         "--log-multiples", "web.dragScale=0.5:2:10", "--no-progress", "--overwrite"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    results = {"machine_before": machine()}
    cases = {"python -c pass": [sys.executable, "-c", "pass"],
             "python -c 'import numpy'": [sys.executable, "-c", "import numpy"]}
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        cases["slingctl sweep, 100 launches"] = slingctl(*SWEEP, "-o", str(Path(tmp) / "s.csv"))
        cases["the same on a pool of 2 (--workers 2)"] = slingctl(
            *SWEEP, "--workers", "2", "-o", str(Path(tmp) / "p.csv"))
        times = {name: [] for name in cases}
        for _ in range(args.repeats):
            for name, command in cases.items():
                times[name].append(timed(command))
    sweep = statistics.median(t["wall"] for t in times["slingctl sweep, 100 launches"])
    for name, runs in times.items():
        wall = statistics.median(t["wall"] for t in runs)
        cpu = statistics.median(t["cpu"] for t in runs)
        print(f"{name}: {wall:.2f} s wall, {cpu:.2f} s CPU")
    python = statistics.median(t["wall"] for t in times["python -c pass"])
    print(f"100-launch sweep {sweep:.2f} s process wall (target <= 1.5 s); "
          f"{sweep / python:.1f} x a bare interpreter start")
    results.update({name: [t["wall"] for t in runs] for name, runs in times.items()},
                   machine_after=machine())
    print(f"load before {results['machine_before']['load']}, after "
          f"{results['machine_after']['load']} ({machine()['cpus']} CPUs)")
    print(f"saved {save('bench_startup', results)}")


if __name__ == "__main__":
    main()
