"""The command line of one analysis, shared by `slingctl analysis <name>` and `analysis/*.py`."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

from ..errors import user_message
from ..fileio import output_path
from ..locate import FMU_HELP, fmu_path
from ..progress import Progress
from . import ANALYSES, load
from .output import check_results_folder, record_outputs


def parser_for(name: str, prog: str):
    """The parser of one analysis: --out, --quick, --fmu and the analysis's own options."""
    module = load(name)
    from ..cli import OneLineParser  # one-line usage errors, as every command's
    parser = OneLineParser(prog=prog, description=ANALYSES[name])
    parser.add_argument("--out", type=output_path, default=None,
                        help=f"results folder (default: results/{name}/)")
    parser.add_argument("--quick", action="store_true",
                        help="small samples and coarse grids: a smoke run in seconds")
    parser.add_argument("--fmu", type=Path, default=None, help=FMU_HELP)
    module.add_arguments(parser)
    return parser


def run_analysis(name: str, argv: list[str], prog: str) -> dict:
    """Parse `argv` for the analysis `name`, run it and print what it wrote."""
    args = parser_for(name, prog).parse_args(argv)
    check_results_folder(args.out)
    module = load(name)
    accepted = inspect.signature(module.run).parameters
    summary = module.run(**{k: v for k, v in vars(args).items() if k in accepted},
                         **({"progress": Progress(prog)} if "progress" in accepted else {}))
    options = {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
    summary["files"] = [*summary["files"], *record_outputs(
        summary["files"], prog, args.fmu or fmu_path(), options, module.UNITS)]
    print(f"{name}: wrote {len(summary['files'])} files to {summary['folder']}/")
    for line in summary.get("headlines", []):
        print(f"  {line}")
    return summary


def main(name: str, argv: list[str] | None = None) -> int:
    """Entry point of the script ``analysis/<name>.py``."""
    try:
        run_analysis(name, sys.argv[1:] if argv is None else argv, f"analysis/{name}.py")
    except Exception as exc:  # noqa: BLE001 - expected failures become one line
        message = user_message(exc)
        if message is None:
            raise
        print(f"{name}: error: {message}", file=sys.stderr)
        return 2
    return 0
