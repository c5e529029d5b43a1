"""Benchmark: launches per second of `slingctl sweep` with every metric, against two processes of
the bare-C RK4 baseline (../shared/bench/rk4_baseline.c) run in the same script.

The sweep is ``--launches`` (default 6,000) parameter sets of Simulation 2 (radial and tension
stiffness and web drag scales, 0.5x-2x, log-spaced grid) on a local pool of 2 worker
processes; its rate is launches per second of process wall clock, start-up included, every
metric computed (located as events on the solver's dense output). The baseline is two
``rk4 1e-4 N`` processes side by side (the rate of two cores, peak only). Also printed: the
batch library's rate on one core with and without the metrics, against one baseline process.
The machine is shared: the load before and after is printed; each figure is a median of
``--repeats`` alternating runs.

Usage: ``python bench/bench_sweep_rate.py [--launches 6000] [--repeats 3]``
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from _common import baseline_rate, build_baseline, finish, machine, slingctl, timed


def grid(launches: int) -> list[str]:
    """log-multiples options giving about `launches` sets (a x a x b)."""
    side = round((launches / 15) ** 0.5)
    return ["--log-multiples", f"radial.stiffnessScale=0.5:2:{side}",
            "--log-multiples", f"tension.stiffnessScale=0.5:2:{side}",
            "--log-multiples", "web.dragScale=0.5:2:15"]


def one_core_rates(binary: Path, launches: int) -> dict:
    """Launches per second on one core: the batch library with and without metrics, and one
    baseline process."""
    import numpy as np

    from slingctl.batch import BatchLauncher
    from slingctl.locate import fmu_path
    from slingctl.parameters import resolve
    fmu = fmu_path()
    launcher = BatchLauncher(fmu)
    base = resolve(fmu, "sim2")
    names = list(base) + ["radial.stiffnessScale"]
    rows = np.column_stack([np.full(launches, base[n]) for n in base]
                           + [np.geomspace(0.5, 2.0, launches)])
    rates = {}
    for label, metrics in (("batch with metrics", True), ("batch without metrics", False)):
        start = time.perf_counter()
        launcher.launch(names, rows, stop_time=0.2, with_metrics=metrics)
        rates[label] = launches / (time.perf_counter() - start)
    start = time.perf_counter()
    subprocess.run([str(binary), "1e-4", str(launches)], check=True, stdout=subprocess.DEVNULL)
    rates["one baseline process"] = launches / (time.perf_counter() - start)
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--launches", type=int, default=6000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    results = {"machine_before": machine()}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        folder = Path(tmp)
        binary = build_baseline(folder)
        options = grid(args.launches)
        sweeps, baselines = [], []
        for _ in range(args.repeats):
            baselines.append(baseline_rate(binary, args.launches // 2))
            run = timed(slingctl("sweep", "--preset", "sim2", *options, "--workers", "2",
                                 "--no-progress", "--json", "--overwrite",
                                 "-o", str(folder / "sweep.csv")))
            launches = int(run["stdout"].split('"launches": ')[1].split(",")[0])
            sweeps.append(launches / run["wall"])
        sweep, baseline = statistics.median(sweeps), statistics.median(baselines)
        ratio = statistics.median(s / b for s, b in zip(sweeps, baselines))
        print(f"slingctl sweep, {launches} launches, 2 workers, every metric: {sweep:.0f}/s "
              f"(process wall); two baseline processes: {baseline:.0f}/s; ratio {ratio:.2f} "
              "(target >= 0.5)")
        cores = one_core_rates(binary, 2000)
        for label, rate in cores.items():
            print(f"one core, {label}: {rate:.0f}/s "
                  f"({rate / cores['one baseline process']:.2f} x one baseline process)")
    results.update(sweep_rate=sweep, baseline_rate=baseline, ratio=ratio, sweeps=sweeps,
                   baselines=baselines, one_core=cores)
    finish("bench_sweep_rate", results)


if __name__ == "__main__":
    main()
