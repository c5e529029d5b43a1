"""The `slingctl` command line: one subcommand per module in slingctl/commands/."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import commands
from .errors import SlingctlError

EPILOG = """examples:
  slingctl launch --preset sim2 -o sim2.csv
  slingctl metrics --preset sim1 --set radial.E=3.5GPa --json
  slingctl damping --preset consistent
  slingctl report --preset sim2 --field ../shared/data/TCR71A_kinematics.csv -o report/
  slingctl table2
  slingctl sweep --preset sim2 --log-multiples radial.stiffnessScale=0.01:100:9 -o kr.csv
  slingctl analysis fig67 --quick
  slingctl dashboard --field
"""


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every command module's subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="slingctl", description="Slingshot-spider web launches as step responses: "
        "simulate the FMU, report control metrics, poles and damping.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module_info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if module_info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{module_info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; a user error prints one line and exits with status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except SlingctlError as exc:
        print(f"slingctl {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `slingctl params | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"slingctl {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
