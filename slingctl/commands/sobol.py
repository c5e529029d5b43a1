"""`slingctl sobol`: Sobol indices of the launch metrics from a large Saltelli sample, streamed
through a process pool or a Dask cluster to disk (slingctl.sweep.study)."""

from __future__ import annotations

import argparse
import sys
from contextlib import contextmanager
from pathlib import Path

from ..errors import SlingctlError
from ..fileio import output_path
from ..locate import fmu_path
from ..outputs import Outputs, add_overwrite_option, partial_folder
from ..parameters import PRESETS
from ..seeds import seed_type
from ..units import quantity_type
from . import COMMANDS, _common

EPILOG = """examples:
  slingctl sobol --n 1024 -o study/                       # 7,168 launches on all local cores
  slingctl sobol --n 131072 --local-cluster 2 -o study/   # 917,504 launches on a Dask LocalCluster
  slingctl sobol --n 131072 --scheduler tcp://10.0.0.5:8786 --fmu /shared/SlingshotWeb.fmu
  slingctl sobol --n 131072 --local-cluster 2 -o study/ --resume  # go on after Ctrl-C

On a remote cluster: start `dask scheduler` on one machine and `dask worker tcp://HOST:8786
--nthreads 1` on each worker machine (as many per machine as it has cores), each with slingctl
installed and the FMU (built with its batch library) at the same path; the results stay on the
machine that runs this command. A worker lost on the way costs only the time to run its blocks
again elsewhere: the results are the same.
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
    work = partial_folder(args.output)
    resuming = args.resume and work.is_dir()  # its start was allowed to replace the old study
    try:
        with Outputs("slingctl sobol", args.overwrite or resuming) as out:
            folder = out.claim_folder(args.output, STUDY_FILES, "study.json", "Sobol study")
            with _executor(args) as (executor, workers), \
                    out.resumable_folder(folder, args.resume, "state.json", "Sobol study") as work:
                result = sobol_study(work, n=args.n, executor=executor, fmu=fmu,
                                     workers=workers, preset=args.preset,
                                     stop_time=args.stop_time, seed=args.seed,
                                     resume=args.resume, keep_outputs=args.keep_outputs,
                                     progress=for_command("sobol", quiet=args.json))
    except KeyboardInterrupt:
        if not (work / "state.json").exists():
            raise
        print(f"slingctl sobol: interrupted; the finished launches are summed in {work} "
              f"({args.output} keeps any earlier study until this one is done): run the same "
              "command with --resume to continue", file=sys.stderr)
        return 130
    summary = {"folder": str(folder), "launches": result.launches, "resumed": result.resumed,
               "seconds": result.seconds, "rate": result.rate,
               "client_peak_rss_bytes": result.peak_rss, "capped": result.capped}
    if args.json:
        _common.print_json({**summary, "indices": result.indices.to_dict("records")})
    else:
        print(result.indices.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
        print(f"capped at the {args.stop_time * 1e3:g} ms horizon for the indices (the metric "
              "does not exist: never reaches 90 %, never settles): " + ", ".join(
                  f"{name} {100 * share:.1f} %" for name, share in result.capped.items()))
        files = "indices.csv, study.json, state.json" + (", outputs.npy" if args.keep_outputs
                                                        else "")
        resumed = f" ({result.resumed} of them done before)" if result.resumed else ""
        print(f"wrote {folder}/{files}: {result.launches} launches{resumed}, this run's in "
              f"{result.seconds:.1f} s ({result.rate:.0f}/s), client peak memory "
              f"{result.peak_rss / 2**20:.0f} MiB")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("sobol", help=COMMANDS["sobol"],
                            description="Sobol first-order and total indices (95 % bootstrap "
                            "intervals) of rise time, peak, peak time, overshoot and the settling "
                            "times for the factors of `slingctl analysis sensitivity` (moduli, web "
                            "drag, release point), from n x 7 launches summed as they arrive.",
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
                             "replaced only with --overwrite, when the new one is complete; "
                             "until then the new one is in FOLDER.partial/")
    parser.add_argument("--resume", action="store_true",
                        help="continue the interrupted study in FOLDER.partial/ (made with "
                             "the same options) from its last saved sums")
    parser.add_argument("--keep-outputs", action="store_true",
                        help="also write every launch's metrics to outputs.npy (8 bytes per "
                             "launch and metric; not needed for the indices)")
    add_overwrite_option(parser)
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    _common.add_runner_options(parser)
    parser.set_defaults(run=run)
