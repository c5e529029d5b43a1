"""`slingctl analysis <name> [--out DIR] [--quick] ...`: run one analysis into a results folder."""

from __future__ import annotations

import argparse

from ..analysis import ANALYSES
from ..analysis.script import run_analysis
from . import COMMANDS


def run(args: argparse.Namespace) -> int:
    run_analysis(args.analysis, args.options, f"slingctl analysis {args.analysis}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    listing = "\n".join(f"  {name:13s} {text}" for name, text in ANALYSES.items())
    parser = sub.add_parser(
        "analysis", help=COMMANDS["analysis"],
        description="Run one analysis; it writes PNG and SVG figures, CSV/Markdown tables and "
        "JSON numbers into results/<name>/ (or --out). `slingctl analysis NAME --help` lists "
        "its options.", epilog=f"analyses:\n{listing}\n\nexample: slingctl analysis fig67 "
        "--quick --out /tmp/fig67", formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("analysis", choices=list(ANALYSES), metavar="NAME",
                        help="which analysis (see below)")
    parser.add_argument("options", nargs=argparse.REMAINDER,
                        help="its options: --out DIR, --quick, --fmu FMU and its own")
    parser.set_defaults(run=run)
