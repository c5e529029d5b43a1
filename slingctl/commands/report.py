"""`slingctl report`: one launch against the field recording, as HTML, Markdown and JSON."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import SlingctlError
from ..fielddata import NOT_SHIPPED, default_field_data_path
from ..fileio import output_path
from ..outputs import Outputs, add_overwrite_option
from ..progress import for_command
from ..requirements import parse_requirement
from . import COMMANDS, _common
from .design import add_margin_option, check_command

#: Parameters a report's design section varies when --vary is not given.
DESIGN_AXES = ("radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale")


def _with_design(args, fmu, base, report, progress):
    """The report with the answer of `slingctl design` for --require (and --vary)."""
    from ..design import design_and_front, parse_axes
    from ..report import with_design
    requirements = [parse_requirement(t) for t in args.require]
    axes = parse_axes(args.vary or DESIGN_AXES, fmu, base)
    progress("designing to the specification")
    result, front = design_and_front(requirements, axes, base, fmu=fmu, field=args.field,
                                     margin=args.margin, progress=progress)
    check = check_command(result, args) if not result.reference.feasible else ""
    return with_design(report, result, front, check)


def _field(path: Path):
    """The field recording; None, with a note, when the default shared recording is absent (an
    installed slingctl outside the project checkout): the report then leaves out the comparison."""
    if Path(path) == default_field_data_path() and not Path(path).exists():
        print(f"slingctl report: note: {NOT_SHIPPED}: the report has no field comparison and "
              "no Table 2 (pass --field PATH)", file=sys.stderr)
        return None
    return _common.load_field(path)


def run(args: argparse.Namespace) -> int:
    with Outputs("slingctl report", args.overwrite) as out:
        return _run(args, out)


def _run(args: argparse.Namespace, out: Outputs) -> int:
    from ..report import build_report, claim_folder, write_report  # heavy: on demand
    if args.vary and not args.require:
        raise SlingctlError("--vary needs at least one --require")
    for text in args.require:
        parse_requirement(text)  # a bad requirement fails before any launch
    progress = for_command("report", quiet=args.json)
    claim_folder(out, args.output)
    field = _field(args.field)
    with _common.simulator(args) as sim:
        _common.check_launch_options(args, sim)  # a mistake: one line, before any progress
        progress(f"launching preset {args.preset}")
        trajectory = _common.read_launch(args, sim)[1].trajectory
        report = build_report(sim, trajectory, field, progress=progress, settings={
            "preset": args.preset, "assignments": list(args.assignments),
            "stop_time": args.stop_time, "output_interval": args.output_interval})
    if args.require:
        report = _with_design(args, sim.fmu, trajectory.parameters, report, progress)
    progress(f"writing {args.output}")
    folder = write_report(report, args.output, out)
    out.commit()
    if args.json:
        _common.print_json(report.data)
    else:
        print(f"wrote {folder / 'report.html'}, {folder / 'report.md'} and "
              f"{folder / 'report.json'} ({len(report.figures)} figures)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "report", help=COMMANDS["report"],
        description="Run one launch and write a report into a folder: report.html "
        "(self-contained), report.md with its figures as PNG files, and report.json with every "
        "number: parameters, derived coefficients, step-response metrics in both conventions, "
        "the field recording's metrics and the comparison, the poles and damping at the "
        "operating points, the equivalent second-order estimates and the paper's Table 2.",
        epilog="examples:\n  slingctl report\n  slingctl report --preset sim2 "
        "--field ../shared/data/TCR71A_kinematics.csv -o report/\n  slingctl report --set "
        "radial.E=3.5GPa -o report-soft/",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    _common.add_field_option(parser, default_field_data_path())
    parser.add_argument("-o", "--output", type=output_path, default=Path("report"),
                        help="folder to write (default: report/); a previous report there "
                             "is replaced when the new one is complete")
    add_overwrite_option(parser)
    parser.add_argument("--require", action="append", default=[], metavar="SPEC",
                        help="add a design section: the smallest change meeting these "
                             "requirements (as `slingctl design`, e.g. 'overshoot<10%%'; "
                             "repeatable)")
    parser.add_argument("--vary", action="append", default=[], metavar="NAME[=LO:HI]",
                        help="a parameter the design section varies (default the radial, "
                             "tension and drag scales, 0.1 to 10 x)")
    add_margin_option(parser)
    parser.set_defaults(run=run)
