"""`slingctl launch`: run one launch and write every output as CSV."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import provenance
from ..errors import SlingctlError
from ..fileio import STDOUT, output_path_or_stdout
from ..outputs import Outputs, add_overwrite_option
from ..serialization import write_json
from . import COMMANDS, _common


def run(args: argparse.Namespace) -> int:
    if args.output == STDOUT:
        return _to_stdout(args)
    with Outputs("slingctl launch", args.overwrite) as out:
        csv = out.claim(args.output, "CSV file")
        sidecar = out.claim(provenance.sidecar_path(csv), "sidecar", sidecar=True)
        sim = _common.simulator(args)
        sim, trajectory = _common.launch(args, sim, csv=True)
        record = provenance.record(
            "slingctl launch", sim.fmu, args.interface, ["time", *trajectory.names],
            preset=args.preset, set=list(args.assignments), values=dict(trajectory.parameters),
            stop_time_s=args.stop_time, output_interval_s=args.output_interval)
        shown = _common.large_launch_progress(args, _common.launch_size(args, sim, csv=True))
        with out.staged(csv) as tmp, shown.bar(len(trajectory.time), "CSV", unit="row") as bar:
            trajectory.to_csv(tmp, progress=None if bar is None else bar.update)
        with out.staged(sidecar) as tmp:
            write_json(tmp, record)
    if args.json:
        _common.print_json({"csv": str(csv), "samples": len(trajectory.time),
                            "outputs": trajectory.names, "parameters": trajectory.parameters})
    else:
        print(f"wrote {csv} ({len(trajectory.time)} samples x {len(trajectory.names)} outputs)")
    return 0


def _to_stdout(args: argparse.Namespace) -> int:
    """``-o -``: the CSV on standard output; no file is claimed, locked or written (no
    sidecar: the record is for files)."""
    if args.json:
        raise SlingctlError("-o - writes the CSV to standard output, where --json would "
                            "write too: drop one of them")
    _common.refuse_options(args, ("--overwrite",), "to -o -, which replaces no file")
    _, trajectory = _common.launch(args)
    trajectory.write_csv(sys.stdout)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("launch", help=COMMANDS["launch"],
                            description="Run one launch and write time and every FMU output as "
                            "CSV, with the sidecar FILE.json recording what made it (version, "
                            "FMU identity, preset, --set, horizon, grid, column units).",
                            epilog="example: slingctl launch --preset sim2 "
                            "--set radial.E=3.5GPa -o sim2.csv",
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    parser.add_argument("-o", "--output", type=output_path_or_stdout,
                        default=Path("launch.csv"),
                        help="CSV file to write (default: launch.csv); - writes the CSV to "
                             "standard output (without the sidecar)")
    add_overwrite_option(parser)
    parser.set_defaults(run=run)
