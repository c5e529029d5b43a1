"""`slingctl params`: list the settable parameters with units, defaults and ranges."""

from __future__ import annotations

import argparse

from ..modeldesc import default_fmu_path
from ..parameters import PRESET_DESCRIPTIONS, settable
from . import _common


def run(args: argparse.Namespace) -> int:
    fmu = args.fmu or default_fmu_path(args.fmi_version)
    known = settable(fmu)
    if args.json:
        _common.print_json({"parameters": {n: vars(v) for n, v in known.items()},
                            "presets": PRESET_DESCRIPTIONS})
        return 0
    for name, v in known.items():
        valid = "" if v.type == "Boolean" else f"[{v.min:g}, {v.max:g}]"
        print(f"{name:36s} {v.start!s:>10} {v.unit:6s} {valid:22s} {v.description}")
    print("\npresets:")
    for name, text in PRESET_DESCRIPTIONS.items():
        print(f"  {name:11s} {text}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("params", help="list parameters, units, defaults, valid ranges")
    parser.add_argument("--fmu", help="FMU (default: build/SlingshotWeb.fmu)")
    parser.add_argument("--fmi-version", choices=["2", "3"], default="2")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.set_defaults(run=run)
