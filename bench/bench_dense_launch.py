"""Benchmark: `Simulator.launch` with outputs every 0.1 ms against the FMU's integration alone
(reset, initialise and one doStep over the whole 200 ms), in the same process and script.

The co-simulation FMU takes its own steps and reads each communication point from the
Dormand-Prince dense output, so a fine output grid no longer cuts the solver's steps. Cases,
each the median of ``--repeats`` rounds that alternate them: the integration alone, the launch
recording ``position.y``, and the launch recording every output (FMI 2.0 and 3.0).

Usage: ``python bench/bench_dense_launch.py [--repeats 200]``
"""

from __future__ import annotations

import argparse
import statistics
import time

from _common import finish, machine

from slingctl import Simulator


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    results = {"machine_before": machine()}
    for version in ("2", "3"):
        with Simulator(fmi_version=version) as sim:
            values = sim.resolve("sim2")
            step = sim.instance.doStep

            def integration():
                sim.initialize(values)
                step(0.0, 0.2)
            cases = {"integration alone (one doStep of 200 ms)": integration,
                     "launch, 0.1 ms, position.y": lambda: sim.launch(
                         values, output_interval=1e-4, outputs=["position.y"]),
                     "launch, 0.1 ms, every output": lambda: sim.launch(
                         values, output_interval=1e-4)}
            times = {name: [] for name in cases}
            for _ in range(args.repeats):
                for name, case in cases.items():
                    start = time.perf_counter()
                    case()
                    times[name].append(time.perf_counter() - start)
        medians = {name: statistics.median(t) * 1e3 for name, t in times.items()}
        alone = medians["integration alone (one doStep of 200 ms)"]
        print(f"FMI {version}.0")
        for name, ms in medians.items():
            print(f"  {name}: {ms:.3f} ms ({ms / alone:.2f} x integration alone; target <= 2)")
        results[f"fmi{version}"] = medians
    finish("bench_dense_launch", results)


if __name__ == "__main__":
    main()
