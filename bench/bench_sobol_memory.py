"""Benchmark: the client's peak memory of a Sobol study against its number of launches.

Each study runs in a process of its own (a process's peak RSS only grows), and each peak is
printed as a ratio against the smallest study's, in one run:

* **synthetic**: the client's side of ``slingctl sobol`` whole -- the sample drawn in blocks,
  the blocks through the executor window, capped, summed and saved (``slingctl.sweep.study``:
  ``Study`` and ``run_study``, the code the command runs) -- with the launches replaced by a
  synthetic model of the study's shape (Ishigami of three factors and five functions of it,
  two with missing values) computed inline. Default sizes: 2^14, 2^17 and 2^21 base points of
  the 5 factors: 114,688, 917,504 and 14,680,064 launches.
* **fmu**: ``slingctl sobol --local-cluster 2`` with real launches (a process of its own, its
  LocalCluster's scheduler in it too); default one size, 2^14 base points (114,688 launches,
  about 15 s on 2 cores), as the link between the two series.

Usage: ``python bench/bench_sobol_memory.py [--synthetic 14,17,21] [--fmu 14]`` (powers of 2;
``--fmu ''`` skips the launches).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import ROOT, finish, machine, slingctl, timed


def synthetic_block(rows):
    """Six outputs of the study's shape from the first three factors' coordinates."""
    import numpy as np

    from slingctl.analysis.sensitivity import FACTORS
    low, high = np.array([f.bounds() for f in FACTORS[:3]]).T
    coordinates = np.column_stack([np.log10(rows[:, i]) if f.log else rows[:, i]
                                   for i, f in enumerate(FACTORS[:3])])
    x1, x2, x3 = (np.pi * (2 * (coordinates - low) / (high - low) - 1)).T
    y = np.sin(x1) + 7 * np.sin(x2) ** 2 + 0.1 * x3 ** 4 * np.sin(x1)
    return np.column_stack([np.where(y > 6, np.nan, y), y * y, np.exp(0.1 * y), np.abs(y),
                            np.where(y < 0, np.nan, y), np.cos(y)])


def child(n: int, folder: Path) -> None:
    """Run the synthetic study of `n` base points here; print its launches, seconds, peak RSS."""
    sys.path.insert(0, str(ROOT))
    from slingctl.analysis.sensitivity import FACTORS
    from slingctl.sweep.executors import InlineExecutor
    from slingctl.sweep.study import CAPPED, OUTPUTS, Study, peak_rss, run_study
    study = Study(folder, factors=FACTORS, n=n, seed=0, record={"made_by": "bench"},
                  outputs=OUTPUTS, caps={name: 0.2 for name in CAPPED})
    started = time.perf_counter()
    run_study(study, synthetic_block, InlineExecutor())
    study.finish()
    print(json.dumps({"launches": study.launches, "seconds": time.perf_counter() - started,
                      "peak_rss_mib": peak_rss() / 2**20}))


def synthetic(n: int, folder: Path) -> dict:
    run = subprocess.run([sys.executable, __file__, "--child", str(n), str(folder)],
                         capture_output=True, text=True, check=True)
    return json.loads(run.stdout)


def real(n: int, folder: Path) -> dict:
    run = timed(slingctl("sobol", "--n", str(n), "--local-cluster", "2", "--json", "-o",
                         str(folder)))
    summary = json.loads(run["stdout"])
    return {"launches": summary["launches"], "seconds": summary["seconds"],
            "peak_rss_mib": summary["client_peak_rss_bytes"] / 2**20}


def exponents(text: str) -> list[int]:
    return [int(k) for k in text.split(",") if k.strip()]


def show(kind: str, rows: list[dict]) -> None:
    smallest = rows[0]["peak_rss_mib"]
    for row in rows:
        print(f"{kind:9s} {row['launches']:>12,} launches  {row['seconds']:7.1f} s  client peak "
              f"RSS {row['peak_rss_mib']:6.0f} MiB  {row['peak_rss_mib'] / smallest:5.2f} x the "
              "smallest", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--synthetic", type=exponents, default=[14, 17, 21],
                        help="base points as powers of 2 (default 14,17,21)")
    parser.add_argument("--fmu", type=exponents, default=[14],
                        help="base points of real studies as powers of 2 (default 14)")
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(int(args.child[0]), Path(args.child[1]))
        return
    results = {"machine_before": machine()}
    with tempfile.TemporaryDirectory(prefix="bench-sobol-memory-") as tmp:
        for kind, sizes, run in (("synthetic", args.synthetic, synthetic),
                                 ("fmu", args.fmu, real)):
            rows = []
            for k in sizes:
                folder = Path(tmp) / f"{kind}-{k}"
                folder.mkdir()
                rows.append(run(2 ** k, folder))
            if rows:
                show(kind, rows)
            results[kind] = rows
    finish("bench_sobol_memory", results)


if __name__ == "__main__":
    main()
