"""`slingctl launch`: run one launch and write every output as CSV."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import provenance
from ..errors import SlingctlError
from ..fileio import STDOUT, check_output_file, output_path_or_stdout
from . import _common


def run(args: argparse.Namespace) -> int:
    if args.output == STDOUT:
        if args.json:
            raise SlingctlError("-o - writes the CSV to standard output, where --json would "
                                "write too: drop one of them")
        _, trajectory = _common.launch(args)
        trajectory.write_csv(sys.stdout)  # no sidecar: the record is for files
        return 0
    check_output_file(args.output, "CSV file")
    sim, trajectory = _common.launch(args)
    record = provenance.record(
        "slingctl launch", sim.fmu, args.interface, ["time", *trajectory.names],
        preset=args.preset, set=list(args.assignments), values=dict(trajectory.parameters),
        stop_time_s=args.stop_time, output_interval_s=args.output_interval)
    path = provenance.write_with_sidecar(args.output, record, trajectory.to_csv)
    if args.json:
        _common.print_json({"csv": str(path), "samples": len(trajectory.time),
                            "outputs": trajectory.names, "parameters": trajectory.parameters})
    else:
        print(f"wrote {path} ({len(trajectory.time)} samples x {len(trajectory.names)} outputs)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("launch", help="run one launch and write its outputs as CSV",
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
    parser.set_defaults(run=run)
