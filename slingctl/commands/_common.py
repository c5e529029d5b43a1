"""Options shared by the subcommands that run a launch, and their output helpers."""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

from ..errors import SlingctlError
from ..fielddata import (CSV_COLUMNS, FieldTrajectory, load_field_data,
                         shared_recording_text)
from ..launchsize import LaunchSize
from ..locate import FMI_VERSION_HELP, FMU_HELP
from ..serialization import jsonable
from ..parameters import PRESETS
from ..progress import SILENT, Progress, for_command
from ..simulator import Simulator, time_grid
from ..units import parse_quantity, quantity_type


def add_launch_options(parser: argparse.ArgumentParser, json_output: bool = True) -> None:
    """--preset, --set, --fmu, --fmi-version, --interface, --stop-time, --output-interval."""
    group = parser.add_argument_group("launch")
    group.add_argument("--preset", default="sim1", choices=list(PRESETS),
                       help="starting parameter set (default: sim1)")
    group.add_argument("--set", dest="assignments", action="append", default=[],
                       metavar="NAME=VALUE",
                       help="set a parameter, with an optional unit, e.g. radial.E=4.5GPa "
                            "or release.x0=-1.8mm (repeatable)")
    add_fmu_options(group)
    group.add_argument("--interface", choices=["cs", "me"], default="cs",
                       help="co-simulation (FMU's own solver) or model exchange (CVode)")
    group.add_argument("--stop-time", type=quantity_type("s", "--stop-time"), default=0.2,
                       help="horizon in s or with a unit, e.g. 200ms (default 0.2)")
    group.add_argument("--output-interval", type=quantity_type("s", "--output-interval"),
                       default=1e-4, help="output spacing in s or with a unit, e.g. 0.1ms "
                       "(default 1e-4)")
    if json_output:
        group.add_argument("--json", action="store_true", help="print machine-readable JSON")


def add_fmu_options(container, fmi_version: bool = True) -> None:
    """--fmu PATH and (unless `fmi_version` is false) --fmi-version {2,3}.

    Parameters
    ----------
    container : argparse.ArgumentParser or argparse._ArgumentGroup
        Where the options are added.
    fmi_version : bool
        Also add --fmi-version (commands that run only the FMI 2 FMU leave it out).
    """
    container.add_argument("--fmu", type=Path, help=FMU_HELP)
    if fmi_version:
        container.add_argument("--fmi-version", choices=["2", "3"], default="2",
                               help=FMI_VERSION_HELP)


def add_runner_options(container) -> None:
    """--workers, --scheduler, --local-cluster: where launches run (one of them at most).

    Parameters
    ----------
    container : argparse.ArgumentParser or argparse._ArgumentGroup
        The parser or argument group the mutually exclusive options are added to.
    """
    runner = container.add_mutually_exclusive_group()
    runner.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    runner.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the Dask scheduler at ADDRESS, e.g. tcp://host:8786")
    runner.add_argument("--local-cluster", type=int, metavar="N",
                        help="run on a new Dask LocalCluster of N worker processes")


def refuse_options(args: argparse.Namespace, options, why: str) -> None:
    """Refuse, in one line, any of `options` the command line set: they would be ignored.

    Raises
    ------
    SlingctlError
        ``--a and --b do not apply <why>: drop them``.
    """
    from ..cli import given_options
    given = [o for o in given_options(args) if o in options]
    if given:
        names = " and ".join(given)
        raise SlingctlError(f"{names} {'does' if len(given) == 1 else 'do'} not apply {why}: "
                            f"drop {'it' if len(given) == 1 else 'them'}")


def simulator(args: argparse.Namespace) -> Simulator:
    """The Simulator the options ask for."""
    return Simulator(fmu=args.fmu, fmi_version=args.fmi_version, interface=args.interface)


def check_launch_options(args: argparse.Namespace, sim: Simulator) -> None:
    """Refuse bad --preset/--set values and horizon/grid before a command starts its work."""
    sim.resolve(args.preset, None, args.assignments)
    time_grid(args.stop_time, args.output_interval, columns=1 + len(sim.real_outputs)
              + len(sim.bool_outputs))


def launch_size(args: argparse.Namespace, sim: Simulator, csv: bool = False) -> LaunchSize:
    """The estimated size of the launch the options describe (checks its grid)."""
    columns = 1 + len(sim.real_outputs) + len(sim.bool_outputs)
    samples = len(time_grid(args.stop_time, args.output_interval, columns=columns))
    return LaunchSize(samples, columns, args.interface, csv)


def launch(args: argparse.Namespace, sim: Simulator | None = None, csv: bool = False):
    """Run the launch the options describe; returns (simulator, trajectory).

    A launch far beyond the usual (:mod:`slingctl.launchsize`; `csv`: its record will be
    written as CSV) is announced in one line on stderr first and shows its progress there.
    """
    sim = sim or simulator(args)
    values = sim.resolve(args.preset, None, args.assignments)
    size = launch_size(args, sim, csv)
    if size.large:
        print(f"slingctl {args.command}: note: "
              f"{size.note(args.stop_time, args.output_interval)}", file=sys.stderr, flush=True)
    shown = large_launch_progress(args, size) if args.interface == "me" else SILENT
    with shown.bar(args.stop_time, "launch (model time)", unit="s") as bar:
        reached = None if bar is None else (lambda time: bar.update(time - bar.n))
        trajectory = sim.launch(values, stop_time=args.stop_time,
                                output_interval=args.output_interval, progress=reached)
    return sim, trajectory


def large_launch_progress(args: argparse.Namespace, size: LaunchSize) -> Progress:
    """The progress of the command for a large launch (`size`), else silence; silent under
    --json too."""
    return for_command(args.command, quiet=getattr(args, "json", False) or not size.large)


def read_launch(args: argparse.Namespace, sim: Simulator | None = None,
                final_value: float | None = 0.0):
    """Run the launch the options describe (:func:`launch`) and read it as every path does
    (:func:`slingctl.readout.read_trajectory`: again on a finer grid than --output-interval
    where the response needs it); returns (simulator, Reading)."""
    from ..readout import read_trajectory
    sim, trajectory = launch(args, sim)
    return sim, read_trajectory(sim, trajectory, stop_time=args.stop_time,
                                output_interval=args.output_interval, final_value=final_value)


def print_json(data) -> None:
    """Print `data` as indented JSON on stdout."""
    json.dump(jsonable(data), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


FINAL_VALUE_HELP = ("what y settles at: 'rest' (the rest point y = 0, the model's only "
                    "equilibrium; default), 'last' (the last sample) or a position y in m or "
                    "with a unit (e.g. 5mm). "
                    "The field record always uses its last sample (its y is relative to its "
                    "first frame)")


def add_final_value_option(parser: argparse.ArgumentParser) -> None:
    """--final-value {rest,last,NUMBER}."""
    parser.add_argument("--final-value", default="rest", metavar="{rest,last,NUMBER}",
                        help=FINAL_VALUE_HELP)


def final_value(args: argparse.Namespace) -> float | None:
    """The model's final value the option asks for (None for the last sample)."""
    text = args.final_value.strip().lower()
    if text == "rest":
        return 0.0
    if text == "last":
        return None
    try:
        return parse_quantity(args.final_value, "m", "--final-value")
    except SlingctlError as exc:
        raise SlingctlError(f"--final-value must be rest, last or a position y (e.g. 5mm): "
                            f"{exc}") from None


def add_field_option(parser: argparse.ArgumentParser, default: Path | None = None) -> None:
    """--field PATH: a measured launch (.csv or .mat) to compare with (`default`: the shared
    recording's path, or None for no default)."""
    shown = f" (default: {shared_recording_text()})" if default else (
        ", e.g. ../shared/data/TCR71A_kinematics.csv")
    parser.add_argument("--field", type=Path, metavar="PATH", default=default,
                        help=f"also analyse a measured launch (.csv or .mat){shown}")


def load_field(path: Path) -> FieldTrajectory:
    """The field record at `path`, its problems (missing, corrupt, not text) as SlingctlError."""
    try:
        return load_field_data(path)
    except UnicodeDecodeError:
        raise SlingctlError(f"{path} is not UTF-8 text (another encoding, or not a CSV file): "
                            f"save it as CSV UTF-8 with columns {', '.join(CSV_COLUMNS)}, or "
                            "give a .mat file") from None
    except (FileNotFoundError, ValueError) as exc:
        raise SlingctlError(str(exc)) from None
    except (OSError, csv.Error) as exc:  # e.g. a truncated .mat: "could not read bytes"
        raise SlingctlError(f"{path}: cannot read this field record ({exc}); it is damaged or "
                            "truncated: export it again") from None
