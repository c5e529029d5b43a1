"""The command line of one analysis, shared by `slingctl analysis <name>` and `analysis/*.py`."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

from ..errors import user_message
from ..fileio import output_path
from ..locate import FMU_HELP, fmu_path
from ..outputs import Outputs, add_overwrite_option
from ..progress import Progress
from . import ANALYSES, load
from .field import load_field
from .output import record_outputs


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
    add_overwrite_option(parser)
    module.add_arguments(parser)
    return parser


def run_analysis(name: str, argv: list[str], prog: str) -> dict:
    """Parse `argv` for the analysis `name`, run it and print what it wrote.

    The analysis writes into a temporary folder inside its results folder; its files replace
    the old ones there only when it has succeeded, each by the rule of
    :mod:`slingctl.ownership` (see :meth:`slingctl.outputs.Outputs.claim_results`).
    """
    args = parser_for(name, prog).parse_args(argv)
    module = load(name)
    accepted = inspect.signature(module.run).parameters
    if "field" in accepted:  # a missing or damaged recording: one line before any folder
        load_field(args.field)
    options = {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
    with Outputs(prog, args.overwrite) as out:
        folder = out.claim_results(args.out if args.out is not None else Path("results") / name)
        with out.staged_folder(folder) as staging:
            chosen = {**{k: v for k, v in vars(args).items() if k in accepted}, "out": staging,
                      **({"progress": Progress(prog)} if "progress" in accepted else {})}
            summary = module.run(**chosen)
            files = [*summary["files"], *record_outputs(
                summary["files"], prog, args.fmu or fmu_path(), options, module.UNITS)]
    summary.update(folder=str(folder),
                   files=[str(folder / Path(f).relative_to(staging)) for f in files])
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
