"""Benchmark: accuracy of a sweep row's metrics against a 1e-12-tolerance reference integration
with events (the independent scipy model of tests/reference_model.py), for the batch path's
events and, as the before figure, the interpolated metrics of the old 0.5 ms output grid.

Cases: the presets and Simulation 2 with one scale changed (radial stiffness 0.1x, 10x; tension
3x; web drag 0.1x, 5x) and ``--random`` Latin-hypercube sets (stiffness and drag scales
0.5x-2x). Printed per metric: the largest relative error over the cases (target <= 1e-6).

Usage: ``python bench/bench_metric_accuracy.py [--random 8]``
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from _common import ROOT, machine, save

sys.path.insert(0, str(ROOT / "tests"))
import reference_model as rm  # noqa: E402

from slingctl import Simulator, step_metrics  # noqa: E402
from slingctl.batch import BatchLauncher  # noqa: E402
from slingctl.readout import readout  # noqa: E402

METRICS = ("rise_time", "peak", "peak_time", "overshoot", "settling_time_relative",
           "settling_time_absolute", "settling_time_paper")


def cases(random: int) -> dict:
    s2 = rm.SIMULATION_2
    named = {"sim1": {}, "sim2": s2, "consistent": rm.CONSISTENT,
             "radial 0.1x": {**s2, "radial.stiffnessScale": 0.1},
             "radial 10x": {**s2, "radial.stiffnessScale": 10.0},
             "tension 3x": {**s2, "tension.stiffnessScale": 3.0},
             "drag 0.1x": {**s2, "web.dragScale": 0.1}, "drag 5x": {**s2, "web.dragScale": 5.0}}
    rng = np.random.default_rng(0)
    for k in range(random):
        scales = np.exp(rng.uniform(np.log(0.5), np.log(2.0), 3))
        named[f"random {k}"] = {**s2, "radial.stiffnessScale": scales[0],
                                "tension.stiffnessScale": scales[1], "web.dragScale": scales[2]}
    return named


def relative(got: float, want: float) -> float:
    if math.isnan(want) or math.isnan(got):
        return 0.0 if math.isnan(want) and math.isnan(got) else math.inf
    return abs(got - want) / abs(want) if want else abs(got - want)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random", type=int, default=8)
    args = parser.parse_args()
    sim = Simulator()
    launcher = BatchLauncher(sim.fmu)
    worst = {"events": dict.fromkeys(METRICS, 0.0), "0.5 ms grid": dict.fromkeys(METRICS, 0.0)}
    for name, overrides in cases(args.random).items():
        values = rm.parameters(overrides)
        reference = rm.step_metrics_by_events(values)
        names = list(values)
        numbers, _ = launcher.launch(names, np.array([[float(values[n]) for n in names]]),
                                     stop_time=0.2)
        events = readout(values, launcher.variables).events(launcher.events(numbers[0]))
        trajectory = sim.launch(values, output_interval=5e-4, outputs=["position.y"])
        grid = step_metrics(trajectory.time, trajectory.y, final_value=0.0)
        for label, metrics in (("events", events), ("0.5 ms grid", grid)):
            for metric in METRICS:
                error = relative(getattr(metrics, metric), reference[metric])
                worst[label][metric] = max(worst[label][metric], error)
        print(f"{name}: worst event metric error "
              f"{max(relative(getattr(events, m), reference[m]) for m in METRICS):.1e}")
    for label, errors in worst.items():
        print(f"{label}: " + ", ".join(f"{m} {e:.1e}" for m, e in errors.items())
              + f"; worst {max(errors.values()):.1e} (target <= 1e-6)")
    print(f"saved {save('bench_metric_accuracy', {**worst, 'machine': machine()})}")


if __name__ == "__main__":
    main()
