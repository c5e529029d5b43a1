"""`slingctl sweep`: launch a grid or a sample of parameter sets, one row of metrics per set."""

from __future__ import annotations

import argparse
import math
import secrets
import sys
from contextlib import contextmanager
from pathlib import Path

from .. import provenance
from ..errors import SlingctlError
from ..fileio import check_output_file, output_path
from ..locate import fmu_path
from ..parameters import parse_assignment, resolve, settable
from ..seeds import SEED_LIMIT, seed_type
from ..sweep import design, run_sweep
from ..sweep.evaluate import OUTPUT_INTERVAL
from ..sweep.executors import dask_client
from ..sweep.store import partial_path
from . import COMMANDS, _common

EPILOG = """examples:
  slingctl sweep --preset sim2 --log-multiples radial.stiffnessScale=0.01:100:9 -o kr.csv
  slingctl sweep --grid radial.E=2GPa,4.5GPa,8GPa --grid web.dragScale=0.5,1,2 -o grid.csv
  slingctl sweep --lhs radial.stiffnessScale=0.1:10:log --lhs tension.E=1GPa:10GPa \\
      --samples 1000 --seed 1 --local-cluster 2 -o lhs.csv
  slingctl sweep ... -o kr.csv --resume          # continue an interrupted sweep
  slingctl sweep ... --scheduler tcp://10.0.0.5:8786

Each results file gets a sidecar FILE.json recording what made it (slingctl version, FMU GUID
and binary hash, preset, every --set, the design and its seed, stop time, grid, metric
convention, the unit of every column); `slingctl sweep --describe FILE` prints it, and
--resume refuses to continue a file made with other settings, naming each difference.

Axes (--grid, --log-multiples) combine as a full factorial grid, and a sample (--lhs or
--sobol) with them the same way: --grid axes vary slowest, then --log-multiples, then the
sample. Values may carry units (radial.E=4.5GPa) and are range-checked; --log-multiples are
multiples of the preset's (or --set) value of the parameter. Rows stream to the CSV as chunks
finish, so an interrupted sweep keeps its finished launches; --resume launches only the missing
ones. Sweeps default to --output-interval 5e-4, not 1e-4 (see slingctl.sweep.evaluate). Dask
workers must see the FMU at the same path as this machine.
"""


#: Most parameter sets of one sweep (each is a dict in memory: about 1 GiB at this count).
MAX_SETS = 2_000_000


def _name_and_value(text: str, option: str, form: str) -> tuple[str, str]:
    if "=" not in text:
        raise SlingctlError(f"{option} '{text}' is not {form}")
    name, value = (part.strip() for part in text.split("=", 1))
    return name, value


def _number(name: str, text: str, fmu: Path):
    """A value of parameter `name` given as text with an optional unit, range-checked."""
    return parse_assignment(f"{name}={text}", fmu)[1]


def _grid_axis(text: str, fmu: Path) -> list[dict]:
    name, values = _name_and_value(text, "--grid", "NAME=v1,v2,...")
    items = values.split(",")
    if any(not item.strip() for item in items):
        raise SlingctlError(f"--grid '{text}' has an empty item: give NAME=v1,v2,... with a "
                            "value between every two commas")
    return design.axis(name, [_number(name, v, fmu) for v in items])


def _log_axis(text: str, fmu: Path, base: dict) -> list[dict]:
    form = "NAME=LOW:HIGH:N (e.g. radial.stiffnessScale=0.01:100:9)"
    name, spec = _name_and_value(text, "--log-multiples", form)
    known = settable(fmu)
    if name not in known:
        raise SlingctlError(f"unknown parameter '{name}' (`slingctl params` lists them)")
    parts = spec.split(":")
    try:
        if len(parts) != 3:
            raise ValueError(spec)
        low, high, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise SlingctlError(f"--log-multiples '{text}' is not {form}") from None
    reference = base.get(name, known[name].start)
    if not reference:
        raise SlingctlError(f"--log-multiples {name}: its value is 0 here, and every multiple "
                            f"of 0 is 0: sweep it with --grid {name}=v1,v2,... or give it a "
                            f"value with --set {name}=VALUE")
    return design.log_multiples(name, low, high, n, reference=reference)


def _ranges(texts: list[str], option: str, fmu: Path) -> tuple[dict, set]:
    form = "NAME=LOW:HIGH or NAME=LOW:HIGH:log"
    ranges, log = {}, set()
    for text in texts:
        name, spec = _name_and_value(text, option, form)
        if name in ranges:
            raise SlingctlError(f"{option} gives {name} twice: give each parameter one range")
        parts = spec.split(":")
        if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2].strip() != "log"):
            raise SlingctlError(f"{option} '{text}' is not {form}")
        ranges[name] = (_number(name, parts[0], fmu), _number(name, parts[1], fmu))
        if len(parts) == 3:
            log.add(name)
    return ranges, log


def _sample(args, fmu: Path, seed: int | None) -> list[list[dict]]:
    """The --lhs or --sobol sample as a list of at most one design."""
    given = [(option, texts, sampler) for option, texts, sampler in (
        ("--lhs", args.lhs, design.latin_hypercube), ("--sobol", args.sobol, design.sobol))
        if texts]
    if len(given) > 1:
        raise SlingctlError("give --lhs or --sobol, not both")
    if not given:
        if args.samples is not None:
            raise SlingctlError("--samples needs --lhs or --sobol ranges")
        return []
    if args.samples is None:
        raise SlingctlError("--lhs and --sobol need --samples N")
    option, texts, sampler = given[0]
    ranges, log = _ranges(texts, option, fmu)
    return [sampler(ranges, args.samples, seed=seed, log=log)]


def parameter_sets(args, fmu: Path, base: dict, seed: int | None = None) -> list[dict]:
    """The design the options describe: the product of every axis and the sample."""
    axes = ([_grid_axis(text, fmu) for text in args.grid]
            + [_log_axis(text, fmu, base) for text in args.log_multiples])
    count = math.prod(map(len, axes)) * max(args.samples or 1, 1)
    if count > MAX_SETS:
        raise SlingctlError(f"the design has {count:,} parameter sets, more than the "
                            f"{MAX_SETS:,} one sweep can hold in memory: split it into several "
                            "sweeps or use fewer values")
    designs = axes + _sample(args, fmu, seed)
    if not designs:
        raise SlingctlError("nothing to sweep: give --grid, --log-multiples, --lhs or --sobol")
    sets = design.product(*designs)
    _check_set_options(args, fmu, sets)
    return sets


def _check_set_options(args, fmu: Path, sets: list[dict]) -> None:
    """Refuse a --set of a parameter the grid or sample sets (which value would count?)."""
    swept = set().union(*map(set, sets))
    multiplied = {_name_and_value(t, "--log-multiples", "")[0] for t in args.log_multiples}
    for text in args.assignments:
        name = parse_assignment(text, fmu)[0]
        if name in swept and name not in multiplied:
            raise SlingctlError(f"--set {name} and the design both set {name}: drop one of "
                                "them (--set gives the value that --log-multiples multiply)")


def _seed(args) -> int | None:
    """The sample's seed: --seed, else the one a resumed file recorded, else a new one."""
    if not (args.lhs or args.sobol) or args.seed is not None:
        return args.seed
    resumed = next((path for path in (partial_path(args.output), args.output)
                    if path.exists()), None) if args.resume else None
    if resumed is not None:
        recorded = (provenance.read(resumed).get("design") or {}).get("seed")
        if isinstance(recorded, int) and not isinstance(recorded, bool):
            return recorded
    return secrets.randbelow(SEED_LIMIT)


def _design_record(args, seed: int | None) -> dict:
    """The design options as the sidecar records them (with the seed actually used)."""
    return {"grid": list(args.grid), "log_multiples": list(args.log_multiples),
            "lhs": list(args.lhs), "sobol": list(args.sobol), "samples": args.samples,
            "seed": seed}


def describe(path: Path, as_json: bool) -> int:
    """Print what the results file `path` was made with (its sidecar)."""
    data = provenance.read(path)
    if as_json:
        _common.print_json(data)
    else:
        print("\n".join(provenance.describe(data)))
    return 0


@contextmanager
def _executor(args):
    """The Dask client the options ask for, or None for the local process pool."""
    if args.scheduler is not None or args.local_cluster is not None:
        with dask_client(scheduler=args.scheduler, local_workers=args.local_cluster) as client:
            yield client
    else:
        yield None


def run(args: argparse.Namespace) -> int:
    if args.describe is not None:
        from ..cli import given_options
        others = [o for o in given_options(args) if o not in ("--describe", "--json")]
        if others:
            raise SlingctlError(f"--describe prints what a results file was made with and "
                                f"takes no other option but --json: drop {', '.join(others)}")
        return describe(args.describe, args.json)
    if args.seed is not None and not (args.lhs or args.sobol):
        raise SlingctlError("--seed seeds a sample: it needs --lhs or --sobol (a grid has no "
                            "random draw)")
    check_output_file(args.output, "sweep results file")
    fmu = args.fmu or fmu_path(args.fmi_version)
    base = resolve(fmu, args.preset, None, args.assignments)
    seed = _seed(args)
    sets = parameter_sets(args, fmu, base, seed)
    record = {"preset": args.preset, "set": list(args.assignments),
              "design": _design_record(args, seed)}
    try:
        with _executor(args) as executor:
            result = run_sweep(sets, output=args.output, base=base, executor=executor,
                               workers=args.workers, chunk_size=args.chunk_size,
                               resume=args.resume, overwrite=args.overwrite,
                               progress=not args.no_progress, stop_time=args.stop_time,
                               output_interval=args.output_interval, fmu=fmu,
                               interface=args.interface, record=record)
    except KeyboardInterrupt:
        partial = partial_path(args.output)
        where = (f"{partial} ({args.output} keeps the earlier sweep until this one is done)"
                 if partial.exists() else str(args.output))
        instead = " (in place of --overwrite)" if args.overwrite else ""
        print(f"slingctl sweep: interrupted; the finished launches are in {where}: run the "
              f"same command with --resume to continue{instead}", file=sys.stderr)
        return 130
    if args.json:
        _common.print_json({"csv": str(result.path), "launches": result.launches,
                            "failed": result.failed, "reused": result.reused})
    else:
        reused = f", {result.reused} from the earlier run" if result.reused else ""
        print(f"wrote {result.path}: {result.launches} launches, "
              f"{result.launches - result.failed} ok, {result.failed} failed{reused}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("sweep", help=COMMANDS["sweep"],
                            description="Launch every parameter set of a grid or a sample, on "
                            "local processes or a Dask cluster, and write one CSV row per set: "
                            "its values, status, error, every step metric (final value 0, the "
                            "rest point) and why a metric is missing.", epilog=EPILOG,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    parser.set_defaults(output_interval=OUTPUT_INTERVAL)
    spec = parser.add_argument_group("design")
    spec.add_argument("--grid", action="append", default=[], metavar="NAME=V1,V2,...",
                      help="an axis of given values (repeatable)")
    spec.add_argument("--log-multiples", action="append", default=[],
                      metavar="NAME=LOW:HIGH:N", help="an axis of N log-spaced multiples of "
                      "the parameter's value, from LOW to HIGH times it (repeatable)")
    spec.add_argument("--lhs", action="append", default=[], metavar="NAME=LO:HI[:log]",
                      help="a range of a Latin-hypercube sample (repeatable)")
    spec.add_argument("--sobol", action="append", default=[], metavar="NAME=LO:HI[:log]",
                      help="a range of a scrambled Sobol sample (repeatable; N a power of 2)")
    spec.add_argument("--samples", type=int, help="number of sample points N")
    spec.add_argument("--seed", type=seed_type, help="seed of the sample (default: a new one, "
                      "recorded in the results' sidecar and reused by --resume)")
    out = parser.add_argument_group("output")
    out.add_argument("-o", "--output", type=output_path, default=Path("sweep.csv"),
                     help="CSV file of results (default: sweep.csv)")
    mode = out.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true",
                      help="continue the sweep in the output file: launch only missing sets")
    mode.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    out.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    out.add_argument("--describe", type=Path, metavar="FILE",
                     help="print what results FILE was made with (its sidecar FILE.json: "
                     "version, FMU, preset, --set, design and seed, grid) and exit")
    where = parser.add_argument_group("where the launches run")
    where.add_argument("--chunk-size", type=int, help="launches per task (default: up to 50)")
    _common.add_runner_options(where)
    parser.set_defaults(run=run)
