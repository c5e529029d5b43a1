"""Benchmark: launches per second of a sweep with every metric, on a local process pool and on
a Dask LocalCluster, each as a ratio against a plain serial loop of ``fmpy.simulate_fmu``.

The serial loop (``simulate_fmu`` on the FMU file, then ``step_metrics``) is timed on fewer
launches (``--serial``, default 100) and its rate extrapolated: it does not depend on the number
of launches. The sweeps run ``--launches`` (default 10,000) Latin-hypercube parameter sets
(radial and tension stiffness scales and web drag scale, each 0.5x-2x, log-uniform; Simulation 2)
on ``--workers`` (default 2) processes, each ``--repeats`` times; rates are medians. Executors
are started and warmed up before timing (their start-up is reported on its own). A single-core
breakdown of one launch (C integration, per-sample cost of the stepping loop, metrics) says
where the time goes.

The machine is shared: the load average before and after each stage is recorded with the
results in ``bench/results/bench_sweep.json``, which is rewritten after every stage, so an
interrupted run keeps what it measured.

Usage: ``python bench/bench_sweep.py [--launches 10000] [--serial 100] [--repeats 3]``
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

from slingctl import Simulator, step_metrics
from slingctl.locate import fmu_path
from slingctl.sweep import dask_client, latin_hypercube, process_pool, run_sweep
from slingctl.sweep.evaluate import OUTPUT_INTERVAL, LaunchSettings, evaluate

RESULTS = Path(__file__).resolve().parent / "results" / "bench_sweep.json"
PRESET = "sim2"
STOP_TIME = 0.2
RANGES = {"radial.stiffnessScale": (0.5, 2.0), "tension.stiffnessScale": (0.5, 2.0),
          "web.dragScale": (0.5, 2.0)}


def design(n: int) -> list[dict]:
    """`n` parameter sets around the reference web (seed 0)."""
    return latin_hypercube(RANGES, n, seed=0, log=set(RANGES))


def load() -> list[float]:
    """The 1, 5 and 15 minute load averages."""
    return [round(v, 2) for v in os.getloadavg()]


def serial_simulate_fmu(sets: list[dict], fmu: Path) -> float:
    """Seconds for a plain loop: ``simulate_fmu`` on the file, then every metric."""
    base = Simulator(fmu).resolve(PRESET)
    start = time.perf_counter()
    for parameters in sets:
        result = simulate_fmu(str(fmu), start_values={**base, **parameters},
                              stop_time=STOP_TIME, output_interval=OUTPUT_INTERVAL,
                              output=["position.y"])
        step_metrics(result["time"], result["position.y"], final_value=0.0).to_dict()
    return time.perf_counter() - start


def sweep_seconds(sets: list[dict], executor, folder: Path) -> float:
    """Seconds for `run_sweep` of `sets` on `executor`, writing every row."""
    start = time.perf_counter()
    run_sweep(sets, output=folder / "sweep.csv", base=PRESET, executor=executor,
              overwrite=True, progress=False, stop_time=STOP_TIME)
    return time.perf_counter() - start


def per_call(action, repeats: int = 200) -> float:
    """Median seconds of one call of `action` over 5 rounds of `repeats` calls."""
    rounds = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            action()
        rounds.append((time.perf_counter() - start) / repeats)
    return statistics.median(rounds)


def breakdown(fmu: Path, sets: list[dict]) -> dict:
    """Where one launch's time goes, on one core, in microseconds."""
    with Simulator(fmu) as sim:
        values = sim.resolve(PRESET, sets[0])
        per_grid = {}
        for samples in (1, 400, 2000):
            interval = STOP_TIME / samples
            per_grid[samples] = per_call(lambda: sim.launch(
                values, stop_time=STOP_TIME, output_interval=interval, outputs=["position.y"]))
        slope, intercept = np.polyfit(list(per_grid), list(per_grid.values()), 1)
        trajectory = sim.launch(values, stop_time=STOP_TIME, output_interval=OUTPUT_INTERVAL,
                                outputs=["position.y"])
        metrics = per_call(lambda: step_metrics(trajectory.time, trajectory.y,
                                                final_value=0.0).to_dict())
        resolve = per_call(lambda: sim.resolve(PRESET, sets[0]))
        row = {}
        for rise_samples in (0, LaunchSettings.rise_samples):
            settings = LaunchSettings(PRESET, {}, STOP_TIME, rise_samples=rise_samples)
            rows = iter(sets * 2)
            row[rise_samples] = per_call(lambda: evaluate(sim, settings, next(rows)),
                                         repeats=len(sets) * 2 // 5)
        refined = np.mean([evaluate(sim, settings, s)["output_interval"] < OUTPUT_INTERVAL
                           for s in sets])
    return {"launch_one_step_us": 1e6 * per_grid[1],
            "launch_400_samples_us": 1e6 * per_grid[400],
            "launch_2000_samples_us": 1e6 * per_grid[2000],
            "per_sample_us": 1e6 * slope, "fixed_per_launch_us": 1e6 * intercept,
            "metrics_us": 1e6 * metrics, "resolve_us": 1e6 * resolve,
            "row_without_refinement_us": 1e6 * row[0], "refined_fraction": float(refined),
            "row_us": 1e6 * row[settings.rise_samples],
            "row_launches_per_s_one_core": 1.0 / row[settings.rise_samples]}


def save(results: dict) -> None:
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")


def timed_executor(name: str, executor, sets, repeats, folder, results, started) -> None:
    """Warm `executor` up, time `repeats` sweeps of `sets`, record the median rate."""
    warm = time.perf_counter()
    sweep_seconds(sets[:200], executor, folder)
    entry = results["executors"][name] = {"startup_and_warmup_s": time.perf_counter() - started,
                                          "warm_200_launches_s": time.perf_counter() - warm,
                                          "seconds": [], "load_before": load()}
    for k in range(repeats):
        entry["seconds"].append(sweep_seconds(sets, executor, folder))
        rate = len(sets) / entry["seconds"][-1]
        print(f"  {name} run {k + 1}/{repeats}: {rate:,.0f} launches/s", flush=True)
        save(results)
    entry["load_after"] = load()
    entry["median_launches_per_s"] = len(sets) / statistics.median(entry["seconds"])
    entry["ratio_vs_serial_simulate_fmu"] = (entry["median_launches_per_s"]
                                             / results["serial_simulate_fmu"]["launches_per_s"])
    entry["ratio_vs_one_core_in_process"] = (
        entry["median_launches_per_s"]
        / results["breakdown_one_core"]["row_launches_per_s_one_core"])
    save(results)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--launches", type=int, default=10_000)
    parser.add_argument("--serial", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    fmu = fmu_path("2")
    sets = design(args.launches)
    results = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                           "note": "shared with other engineers' jobs: see load averages; "
                                   "rates are medians"},
               "design": {"launches": args.launches, "ranges": RANGES, "preset": PRESET,
                          "stop_time_s": STOP_TIME, "output_interval_s": OUTPUT_INTERVAL,
                          "workers": args.workers},
               "executors": {}}
    print("single-core breakdown of one launch ...", flush=True)
    results["breakdown_one_core"] = breakdown(fmu, sets[:100])
    save(results)

    print(f"serial fmpy.simulate_fmu loop, {args.serial} launches x {args.repeats} ...",
          flush=True)
    before = load()
    seconds = [serial_simulate_fmu(sets[:args.serial], fmu) for _ in range(args.repeats)]
    results["serial_simulate_fmu"] = {
        "launches_timed": args.serial, "seconds": seconds, "load_before": before,
        "load_after": load(), "launches_per_s": args.serial / statistics.median(seconds),
        "note": f"timed on {args.serial} launches, rate extrapolated to {args.launches}"}
    save(results)

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"process pool of {args.workers}, {args.launches} launches ...", flush=True)
        started = time.perf_counter()
        with process_pool(args.workers) as pool:
            timed_executor("process_pool", pool, sets, args.repeats, folder, results, started)
        print(f"Dask LocalCluster of {args.workers} worker processes ...", flush=True)
        started = time.perf_counter()
        with dask_client(local_workers=args.workers) as client:
            timed_executor("dask_local_cluster", client, sets, args.repeats, folder, results,
                           started)

    serial = results["serial_simulate_fmu"]["launches_per_s"]
    print(f"\nserial simulate_fmu: {serial:,.1f} launches/s (extrapolated from {args.serial})")
    for name, entry in results["executors"].items():
        print(f"{name}: {entry['median_launches_per_s']:,.0f} launches/s, "
              f"{entry['ratio_vs_serial_simulate_fmu']:,.1f} x serial simulate_fmu")
    b = results["breakdown_one_core"]
    print(f"one core: row {b['row_us']:.0f} us ({b['row_without_refinement_us']:.0f} us "
          f"without the reruns of the {b['refined_fraction']:.0%} refined launches); reference "
          f"launch {b['launch_400_samples_us']:.0f} us = {b['fixed_per_launch_us']:.0f} fixed + "
          f"400 x {b['per_sample_us']:.2f} per sample; metrics {b['metrics_us']:.0f} us; "
          f"resolve {b['resolve_us']:.0f} us")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    sys.exit(main())
