"""The operating points of the linear-model commands (bode, loop, structure): the launch's
points, the --preload and --trim equilibria, --point to choose, a switching point replaced by
its one-sided models (docs/linear-models.md says where each holds)."""

from __future__ import annotations

import argparse

from ..errors import SlingctlError
from ..units import quantity_type

PRELOADED = "pre-loaded"


def add_point_options(parser: argparse.ArgumentParser) -> None:
    """--point, --preload, --trim."""
    parser.add_argument("--point", dest="points", action="append", default=[], metavar="NAME",
                        help="only this operating point (repeatable; default every one)")
    parser.add_argument("--preload", type=quantity_type("N", "--preload"), metavar="FORCE",
                        help="also the static equilibrium under this constant input.force.y, "
                             f"in N or with a unit (e.g. 0.2mN), named '{PRELOADED}': every "
                             "line taut")
    parser.add_argument("--trim", action="append", default=[], metavar="NAME=VALUE",
                        help="also the equilibrium with these inputs held constant "
                             "(repeatable, one point; units accepted), e.g. "
                             "input.force.y=0.2mN or input.tensionRestLengthChange=-1mm; "
                             "named 'trim NAME=VALUE'")


def named_fmu(args):
    """The FMU the launch options name (before the launch: names are checked against it)."""
    from ..locate import fmu_path
    return args.fmu if args.fmu is not None else fmu_path(args.fmi_version)


def _trim_inputs(args, sim) -> dict:
    from ..parameters import parse_assignment
    from ..trim import check_inputs
    return check_inputs(dict(parse_assignment(text, sim.fmu) for text in args.trim))


def operating_points(args, sim, trajectory, progress, launch_points=None) -> list[tuple]:
    """(name, state, values) of every point asked for: the launch's (`launch_points`, default
    :func:`slingctl.linearise.linearise` of `trajectory`), then the pre-loaded and trim
    equilibria, only those of --point when given.

    Raises
    ------
    SlingctlError
        For a --point name that is not among them.
    """
    from ..linearise import linearise
    if launch_points is None:
        progress("linearising at the launch's operating points")
        launch_points = linearise(trajectory.parameters, trajectory, fmu=sim.fmu)
    found = [(p.name, p.state, trajectory.parameters) for p in launch_points]
    if args.preload is not None:
        from ..sinetest import preloaded_point
        values, state = preloaded_point(trajectory.parameters, args.preload, fmu=sim.fmu)
        found.append((PRELOADED, state, values))
    if args.trim:
        from ..trim import trim, trim_name
        held = _trim_inputs(args, sim)
        values, state = trim(trajectory.parameters, held, fmu=sim.fmu)
        found.append((trim_name(held), state, values))
    if args.points:
        check_point_names(args.points, [name for name, _, _ in found], "this launch")
        found = [f for f in found if f[0] in args.points]
    return found


def models_at(points, fmu, inputs, outputs) -> list[tuple]:
    """(IOModel, values) at each of `points` (:func:`operating_points`), a switching point
    replaced by its one-sided models."""
    from ..iomodel import io_model_at, one_sided_models
    models = [(io_model_at(state, values, fmu=fmu, inputs=inputs, outputs=outputs, name=name),
               values) for name, state, values in points]
    return [(side, values) for model, values in models
            for side in one_sided_models(model, values, fmu=fmu)]


def check_point_names(asked, known, where: str) -> None:
    """Refuse an operating point name in `asked` that is not in `known` (those of `where`),
    listing the known ones quoted (their names hold commas)."""
    unknown = [name for name in asked if name not in known]
    if unknown:
        raise SlingctlError(f"unknown operating point {', '.join(map(repr, unknown))} "
                            f"({where} has: {', '.join(map(repr, known))})")
