"""The command line of one analysis, shared by `slingctl analysis <name>` and `analysis/*.py`."""

from __future__ import annotations

import argparse
import inspect
import sys
from pathlib import Path

from ..errors import SlingctlError
from . import ANALYSES, load


def parser_for(name: str, prog: str) -> argparse.ArgumentParser:
    """The parser of one analysis: --out, --quick, --fmu and the analysis's own options."""
    module = load(name)
    parser = argparse.ArgumentParser(prog=prog, description=ANALYSES[name])
    parser.add_argument("--out", type=Path, default=None,
                        help=f"results folder (default: results/{name}/)")
    parser.add_argument("--quick", action="store_true",
                        help="small samples and coarse grids: a smoke run in seconds")
    parser.add_argument("--fmu", type=Path, default=None,
                        help="FMU to run (default: build/SlingshotWeb.fmu)")
    module.add_arguments(parser)
    return parser


def run_analysis(name: str, argv: list[str], prog: str) -> dict:
    """Parse `argv` for the analysis `name`, run it and print what it wrote."""
    args = parser_for(name, prog).parse_args(argv)
    module = load(name)
    accepted = inspect.signature(module.run).parameters
    summary = module.run(**{k: v for k, v in vars(args).items() if k in accepted})
    print(f"{name}: wrote {len(summary['files'])} files to {summary['folder']}/")
    for line in summary.get("headlines", []):
        print(f"  {line}")
    return summary


def main(name: str, argv: list[str] | None = None) -> int:
    """Entry point of the script ``analysis/<name>.py``."""
    try:
        run_analysis(name, sys.argv[1:] if argv is None else argv, f"analysis/{name}.py")
    except SlingctlError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    return 0
