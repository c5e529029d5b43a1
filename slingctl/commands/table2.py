"""`slingctl table2`: the paper's Table 2 reproduced, each cell beside the paper's value."""

from __future__ import annotations

import argparse

from ..fielddata import default_field_data_path
from ..table2 import compute_table2, format_markdown, format_text
from . import COMMANDS, _common


def run(args: argparse.Namespace) -> int:
    field = _common.load_field(args.field)
    with _common.simulator(args) as sim:
        table = compute_table2(sim, field)
    if args.json:
        _common.print_json(table.to_dict())
    elif args.markdown:
        print(format_markdown(table), end="")
    else:
        print(format_text(table), end="")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "table2", help=COMMANDS["table2"],
        description="Reproduce Table 2 of the paper: the field recording (on-sample, as the "
        "paper; interpolated in brackets) and Simulations 1 and 2 run through the FMU "
        "(final value y at 95 ms as the reference script; rest point in brackets), each cell "
        "beside the paper's value with the relative error, and an explanation for the cells "
        "that cannot match (MODEL.md section 6).",
        epilog="example: slingctl table2 --markdown > table2.md",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_field_option(parser, default_field_data_path())
    _common.add_fmu_options(parser)
    parser.add_argument("--interface", choices=["cs", "me"], default="cs",
                        help="co-simulation (FMU's own solver) or model exchange (CVode)")
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print machine-readable JSON")
    output.add_argument("--markdown", action="store_true", help="print a Markdown table")
    parser.set_defaults(run=run)
