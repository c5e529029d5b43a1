"""Benchmark: a Sobol study of about 10^6 launches on a Dask LocalCluster of 2 workers, its rate
against the same study on a local process pool of 2, and the client's peak memory.

Each study runs as its own ``slingctl sobol`` process (the client: sample, memory-mapped
outputs, the LocalCluster's scheduler); its launch rate excludes start-up and the analysis.
The pool and Dask are compared on the same ``--compare-n`` sample, run one after the other in
this script; then the large study (``--n``, default 2^18 base points: the sensitivity
analysis' 5 factors, N (5 + 2) = 1,835,008 launches) runs on Dask alone. The machine is shared: the load before and after is printed.

Usage: ``python bench/bench_dask_sobol.py [--n 262144] [--compare-n 16384] [--skip-compare]``
(``--n 0`` skips the large study).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from _common import finish, machine, slingctl, timed


def study(n: int, where: list[str], folder: Path) -> dict:
    run = timed(slingctl("sobol", "--n", str(n), *where, "--json", "-o", str(folder)))
    summary = json.loads(run["stdout"])
    return {"launches": summary["launches"], "rate": summary["rate"], "wall": run["wall"],
            "client_peak_rss_mib": summary["client_peak_rss_bytes"] / 2**20}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=2**18)
    parser.add_argument("--compare-n", type=int, default=2**14)
    parser.add_argument("--skip-compare", action="store_true")
    args = parser.parse_args()
    results = {"machine_before": machine()}
    with tempfile.TemporaryDirectory(prefix="bench-sobol-") as tmp:
        folder = Path(tmp)
        pool = dask = None
        if not args.skip_compare:
            pool = study(args.compare_n, ["--workers", "2"], folder / "pool")
            dask = study(args.compare_n, ["--local-cluster", "2"], folder / "dask")
            print(f"same study ({pool['launches']} launches): process pool "
                  f"{pool['rate']:.0f}/s, Dask LocalCluster(2) {dask['rate']:.0f}/s: ratio "
                  f"{dask['rate'] / pool['rate']:.2f} (target >= 0.8)")
        if not args.n:
            big = None
        else:
            big = study(args.n, ["--local-cluster", "2"], folder / "big")
            print(f"Dask LocalCluster(2), {big['launches']} launches: {big['rate']:.0f}/s, "
                  f"{big['wall']:.0f} s process wall, client peak RSS "
                  f"{big['client_peak_rss_mib']:.0f} MiB (target < 1536)")
    results.update(pool=pool, dask=dask, big=big)
    finish("bench_dask_sobol", results)


if __name__ == "__main__":
    main()
