"""The `slingctl` command line: one subcommand per module in slingctl/commands/.

Every failure of every command goes through :func:`main`: an expected one (bad input, a file
that cannot be read or written, a missing optional package; see
:func:`slingctl.errors.user_message`) is one line ``slingctl <command>: error: ...`` and exit
status 2, a bug is its traceback and where to report it, exit status 1.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import traceback

from . import __version__, commands, console
from .commands import COMMANDS, LOCAL_POOL_COMMANDS
from .errors import bug_report, user_message

EPILOG = """examples:
  slingctl launch --preset sim2 -o sim2.csv
  slingctl metrics --preset sim1 --set radial.E=3.5GPa --json
  slingctl damping --preset consistent
  slingctl report --preset sim2 --field ../shared/data/TCR71A_kinematics.csv -o report/
  slingctl table2
  slingctl sweep --preset sim2 --log-multiples radial.stiffnessScale=0.01:100:9 -o kr.csv
  slingctl sweep --describe kr.csv
  slingctl analysis fig67 --quick
  slingctl dashboard --field
  slingctl closedloop --ssp loop.ssp --figure closedloop.png
  slingctl synth lqr --monte-carlo 20 --distribution-figure lqr-mc.png
  slingctl bode --output position.y --controller kp=0.5,kd=5e-3,tf=5e-4
  slingctl rlocus --vary tension.stiffnessScale=0.01:100
  slingctl design --require 'overshoot<10%' --require 'rise<10ms' --vary web.dragScale
  slingctl fmu export fmus/
"""


#: A negative number with an optional exponent and unit (``-1``, ``-2.5e-3``, ``-1ms``, ``-5 mm``).
NEGATIVE_QUANTITY = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*[^\W\d_][\w./*^·µ]*$"
                               r"|^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: ``PROG: error: ... (see --help)``.

    A negative quantity is a value, not an option: ``--stop-time -1ms`` gives -1ms to
    --stop-time (which says why it is wrong), ``--final-value -5mm`` is accepted.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # argparse's own pattern knows only plain numbers (-1, -.5); this one also -1e-3, -1ms
        self._negative_number_matcher = NEGATIVE_QUANTITY

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def _command_word(argv: list[str] | None) -> str | None:
    """The command `argv` names, as its module is named (None if it names none)."""
    words = [word for word in argv or () if not word.startswith("-")]
    return words[0].replace("-", "_") if words else None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The top-level parser with the commands registered.

    Parameters
    ----------
    argv : list of str, optional
        The command line to parse: only the command it names is imported and registered in full
        (importing every command costs seconds of start-up), the others by their one-line help
        (:data:`slingctl.commands.COMMANDS`), enough for ``--help``, ``--version`` and a
        mistyped command. Without `argv` every command is registered in full (for the docs).
    """
    parser = OneLineParser(
        prog="slingctl", description="Slingshot-spider web launches as step responses: "
        "simulate the FMU, report control metrics, poles and damping.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"slingctl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True,
                                parser_class=OneLineParser)
    named = _command_word(argv)
    for name, summary in COMMANDS.items():
        if argv is None or name == named:
            importlib.import_module(f"{commands.__name__}.{name}").register(sub)
        else:
            sub.add_parser(name, help=summary)
    parser.set_defaults(commands=sub.choices)
    return parser


def given_options(args: argparse.Namespace) -> list[str]:
    """The options of the command's parser that the command line set (their value is not the
    default), by their long name, in the parser's order."""
    parser = args.commands[args.command]
    return [action.option_strings[-1] for action in parser._actions
            if action.option_strings and action.dest not in ("help", "version")
            and getattr(args, action.dest, action.default) != action.default]


def _check_fmu_options(args: argparse.Namespace) -> None:
    """--fmi-version picks a built FMU: beside --fmu (whose own version counts) it would be
    ignored, so it is refused."""
    if getattr(args, "fmu", None) is not None and "--fmi-version" in given_options(args):
        args.commands[args.command].error("--fmi-version picks a built FMU and does not apply "
                                          "with --fmu (the FMU's own FMI version is used): "
                                          "drop one of them")


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; an expected failure prints one line and exits with status 2."""
    console.use_fallbacks()  # a terminal that lacks ζ or µ gets zeta or u, not a traceback
    argv = sys.argv[1:] if argv is None else argv
    if _command_word(argv) in LOCAL_POOL_COMMANDS and any(
            word.split("=")[0] == "--workers" for word in argv):
        from . import poolserver
        poolserver.start()  # its imports overlap with the command's (see slingctl.poolserver)
    parser = build_parser(argv)
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # said by the command's own parser: "slingctl metrics: error: ..."
        args.commands[args.command].error(f"unrecognized arguments: {' '.join(unknown)}")
    _check_fmu_options(args)
    try:
        return int(args.run(args) or 0)
    except BrokenPipeError:  # e.g. `slingctl params | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"slingctl {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - the one place failures become messages
        message = user_message(exc)
        if message is None:
            traceback.print_exc()
            print(bug_report(args.command, __version__), file=sys.stderr)
            return 1
        print(f"slingctl {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
