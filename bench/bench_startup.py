"""Benchmark: start-up. Process wall clock of `slingctl --version`, `--help`, `sweep --help`
and of 100-launch sweeps on a grid and on a Latin-hypercube sample (start-up included), and of
a 128-launch scrambled Sobol sample against a 128-launch grid, each printed as a ratio against
a bare interpreter (`python -c pass`) run in the same script, alternating.

The sweeps vary radial stiffness and web drag (Simulation 2) with no worker count given, so they
run in their own process (a pool costs more to start than 100 launches take); the grid sweep
with ``--workers 2`` shows what starting a pool costs. A sampled design should cost at most
0.1 s more than a grid of as many launches (issue 29). Medians of ``--repeats`` alternating
runs; the machine is shared: the load before and after is printed.

Usage: ``python bench/bench_startup.py [--repeats 7]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

from _common import finish, machine, slingctl, timed

SWEEP = ["sweep", "--preset", "sim2", "--no-progress", "--overwrite"]
GRID_100 = ["--log-multiples", "radial.stiffnessScale=0.1:10:10",
            "--log-multiples", "web.dragScale=0.5:2:10"]
GRID_128 = ["--log-multiples", "radial.stiffnessScale=0.1:10:16",
            "--log-multiples", "web.dragScale=0.5:2:8"]
RANGES = ["radial.stiffnessScale=0.1:10:log", "web.dragScale=0.5:2:log"]
BARE = "python -c pass"
#: (sampled sweep, the grid sweep of as many launches it is compared with)
SAMPLED = {"slingctl sweep, LHS of 100": "slingctl sweep, grid of 100",
           "slingctl sweep, Sobol of 128": "slingctl sweep, grid of 128"}


def _sample(option: str, n: int) -> list[str]:
    return [word for r in RANGES for word in (option, r)] + ["--samples", str(n), "--seed", "1"]


def cases(folder: Path) -> dict[str, list[str]]:
    """Name -> command line of every case timed."""
    out = {name: str(folder / f"{k}.csv") for k, name in enumerate(
        ("grid100", "pool", "lhs", "grid128", "sobol"))}
    return {
        BARE: [sys.executable, "-c", "pass"],
        "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
        "slingctl --version": slingctl("--version"),
        "slingctl --help": slingctl("--help"),
        "slingctl sweep --help": slingctl("sweep", "--help"),
        "slingctl sweep, grid of 100": slingctl(*SWEEP, *GRID_100, "-o", out["grid100"]),
        "the same on a pool of 2 (--workers 2)": slingctl(*SWEEP, *GRID_100, "--workers", "2",
                                                          "-o", out["pool"]),
        "slingctl sweep, LHS of 100": slingctl(*SWEEP, *_sample("--lhs", 100), "-o", out["lhs"]),
        "slingctl sweep, grid of 128": slingctl(*SWEEP, *GRID_128, "-o", out["grid128"]),
        "slingctl sweep, Sobol of 128": slingctl(*SWEEP, *_sample("--sobol", 128), "-o",
                                                 out["sobol"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, not {args.repeats}")
    results = {"machine_before": machine()}
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        commands = cases(Path(tmp))
        times = {name: [] for name in commands}
        for _ in range(args.repeats):
            for name, command in commands.items():
                times[name].append(timed(command))
    wall = {name: statistics.median(t["wall"] for t in runs) for name, runs in times.items()}
    cpu = {name: statistics.median(t["cpu"] for t in runs) for name, runs in times.items()}
    for name in commands:
        print(f"{name:40s} {wall[name]:6.2f} s wall {cpu[name]:6.2f} s CPU  "
              f"{wall[name] / wall[BARE]:5.1f} x {BARE}")
    for sampled, grid in SAMPLED.items():
        extra = wall[sampled] - wall[grid]
        print(f"{sampled} costs {extra:+.2f} s wall ({cpu[sampled] - cpu[grid]:+.2f} s CPU) "
              f"against the {grid.split(', ')[1]} ({'met' if extra <= 0.1 else 'MISSED'}: "
              "target at most +0.10 s)")
    print(f"100-launch grid sweep {wall['slingctl sweep, grid of 100']:.2f} s process wall "
          "(target <= 1.5 s)")
    results.update({name: [t["wall"] for t in runs] for name, runs in times.items()})
    finish("bench_startup", results)


if __name__ == "__main__":
    main()
