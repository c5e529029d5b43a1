"""`slingctl params`: the settable parameters with units, defaults and ranges; the calculated ones."""

from __future__ import annotations

import argparse

from ..locate import fmu_path
from ..modeldesc import variables
from ..parameters import PRESET_DESCRIPTIONS, settable
from ..simulator import Simulator
from . import COMMANDS, _common


KINDS = {"Real": "real", "Integer": "integer", "Boolean": "switch"}


def _start(v) -> str:
    """The default as the user writes it: a switch true/false, an integer without ".0"."""
    if v.type == "Boolean":
        return "true" if v.start else "false"
    if v.type == "Integer":
        return str(int(v.start))
    return f"{v.start:.6g}"


def _valid(v) -> str:
    if v.type == "Boolean":
        return "true or false"
    if v.type == "Integer":
        return f"{int(v.min)} to {int(v.max)}"
    return f"[{v.min:g}, {v.max:g}]"


def _unit(v) -> str:
    return "" if v.type == "Boolean" or v.unit in ("", "1") else v.unit


def _table(title: str, rows: list[tuple[str, ...]]) -> None:
    header = ("name", "default", "unit", "valid", "kind", "description")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header) - 1)]
    print(f"{title}:")
    for row in [header, *rows]:
        cells = [row[i].rjust(widths[i]) if i == 1 else row[i].ljust(widths[i])
                 for i in range(len(widths))]
        print("  " + "  ".join(cells) + "  " + row[-1])
    print()


def calculated(fmu) -> dict:
    """The calculated parameters with their values at the FMU defaults (the FMU computes them)."""
    infos = {n: v for n, v in variables(fmu).items() if v.causality == "calculatedParameter"}
    with Simulator(fmu) as sim:
        values = sim.calculated_parameters({}, list(infos))
    return {n: {"value": values[n], "unit": infos[n].unit, "description": infos[n].description}
            for n in infos}


def run(args: argparse.Namespace) -> int:
    fmu = args.fmu or fmu_path(args.fmi_version)
    known = settable(fmu)
    derived = calculated(fmu)
    if args.json:
        _common.print_json({"parameters": {n: vars(v) for n, v in known.items()},
                            "calculated_parameters": derived,
                            "presets": PRESET_DESCRIPTIONS})
        return 0
    for title, causality in (("parameters (--set NAME=VALUE, units accepted)", "parameter"),
                             ("inputs (a co-simulation master sets them during a launch)",
                              "input")):
        _table(title, [(n, _start(v), _unit(v), _valid(v), KINDS[v.type], v.description)
                       for n, v in known.items() if v.causality == causality])
    print("calculated parameters (derived by the FMU at initialisation; shown at the defaults):")
    width = max(map(len, derived), default=0)
    for name, d in derived.items():
        print(f"  {name:{width}s}  {d['value']:12.6g} {d['unit']:5s} {d['description']}")
    print("\npresets:")
    for name, text in PRESET_DESCRIPTIONS.items():
        print(f"  {name:11s} {text}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("params", help=COMMANDS["params"])
    _common.add_fmu_options(parser)
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.set_defaults(run=run)
