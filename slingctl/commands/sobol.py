"""`slingctl sobol`: Sobol indices of the launch metrics from a large Saltelli sample, streamed
through a process pool or a Dask cluster to disk (slingctl.sweep.study)."""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from pathlib import Path

from ..errors import SlingctlError
from ..fileio import output_path
from ..locate import fmu_path
from ..outputs import Outputs, add_overwrite_option
from ..parameters import PRESETS
from ..seeds import seed_type
from ..units import quantity_type
from . import COMMANDS, _common

EPILOG = """examples:
  slingctl sobol --n 1024 -o study/                       # 7,168 launches on all local cores
  slingctl sobol --n 131072 --local-cluster 2 -o study/   # 917,504 launches on a Dask LocalCluster
  slingctl sobol --n 131072 --scheduler tcp://10.0.0.5:8786 --fmu /shared/SlingshotWeb.fmu

On a remote cluster: start `dask-scheduler` on one machine and `dask-worker tcp://HOST:8786
--nthreads 1` on each worker machine (as many per machine as it has cores), each with slingctl
installed and the FMU (built with its batch library) at the same path; the results stay on the
machine that runs this command.
"""


@contextmanager
def _executor(args):
    """(executor, number of workers) as the options ask: Dask, or a local process pool."""
    from ..sweep.executors import dask_client, process_pool, worker_count
    if args.scheduler is not None or args.local_cluster is not None:
        with dask_client(scheduler=args.scheduler, local_workers=args.local_cluster) as client:
            yield client, max(1, sum(client.nthreads().values()))
    else:
        with process_pool(args.workers) as pool:
            yield pool, worker_count(args.workers)


def run(args: argparse.Namespace) -> int:
    from ..progress import for_command
    from ..sweep.study import STUDY_FILES, sobol_study
    if args.n < 2 or args.n & (args.n - 1):
        raise SlingctlError(f"--n must be a power of 2 (e.g. 131072 = 2^17), not {args.n}")
    fmu = args.fmu or fmu_path(args.fmi_version)
    with Outputs("slingctl sobol", args.overwrite) as out:
        folder = out.claim_folder(args.output, STUDY_FILES, "study.json", "Sobol study")
        with _executor(args) as (executor, workers), out.staged_folder(folder) as staging:
            result = sobol_study(staging, n=args.n, executor=executor, fmu=fmu,
                                 workers=workers, preset=args.preset, stop_time=args.stop_time,
                                 seed=args.seed, progress=for_command("sobol", quiet=args.json))
    summary = {"folder": str(folder), "launches": result.launches,
               "seconds": result.seconds, "rate": result.rate,
               "client_peak_rss_bytes": result.peak_rss, "capped": result.capped}
    if args.json:
        _common.print_json({**summary, "indices": result.indices.to_dict("records")})
    else:
        print(result.indices.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
        print(f"capped at the {args.stop_time * 1e3:g} ms horizon for the indices (the metric "
              "does not exist: never reaches 90 %, never settles): " + ", ".join(
                  f"{name} {100 * share:.1f} %" for name, share in result.capped.items()))
        print(f"wrote {folder}/indices.csv, outputs.npy, study.json: {result.launches} "
              f"launches in {result.seconds:.1f} s ({result.rate:.0f}/s), client peak memory "
              f"{result.peak_rss / 2**20:.0f} MiB")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("sobol", help=COMMANDS["sobol"],
                            description="Sobol first-order and total indices (95 % bootstrap "
                            "intervals) of rise time, peak, peak time, overshoot and the settling "
                            "times for the factors of `slingctl analysis sensitivity` (moduli, web "
                            "drag, release point), from n x 7 launches streamed to disk.",
                            epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=1024,
                        help="base sample size, a power of 2 (launches: 7 n; default 1024)")
    parser.add_argument("--preset", choices=sorted(PRESETS), default="sim1",
                        help="parameters the factors vary from (default: sim1)")
    _common.add_fmu_options(parser)
    parser.add_argument("--stop-time", type=quantity_type("s", "--stop-time"), default=0.2,
                        help="horizon, in s or with a unit, e.g. 200ms (default 0.2)")
    parser.add_argument("--seed", type=seed_type, default=0,
                        help="seed of the sample and of the bootstrap (default 0; recorded in "
                        "study.json)")
    parser.add_argument("-o", "--output", type=output_path, default=Path("sobol-study"),
                        help="output folder (default: sobol-study/); an earlier study there is "
                             "replaced only with --overwrite, when the new one is complete")
    add_overwrite_option(parser)
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    _common.add_runner_options(parser)
    parser.set_defaults(run=run)
