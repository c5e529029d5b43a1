"""`slingctl design`: the nearest design meeting a specification, feasibility maps, and the
launch/halt Pareto front."""

from __future__ import annotations

import argparse

from ..errors import SlingctlError
from ..fileio import check_figure_path, output_path
from ..outputs import Outputs, add_overwrite_option
from ..requirements import DEFAULT_MARGIN, fraction_type
from . import COMMANDS, _common
from .rlocus import add_design_options, reference_design


def check_command(result, args) -> str:
    """The `slingctl metrics` command that launches the answer again (with the reference's
    preset and --set options), or "" without an answer."""
    import shlex
    from ..design import shown
    if result.answer is None:
        return ""
    fmu = ([f"--fmu {shlex.quote(str(args.fmu))}"] if args.fmu is not None
           else [f"--fmi-version {args.fmi_version}"] if args.fmi_version != "2" else [])
    reference = [f"--set {shlex.quote(a)}" for a in args.assignments
                 if a.split("=", 1)[0].strip() not in result.answer.values]
    sets = [f"--set {name}={shown(value)}" for name, value in result.answer.values.items()]
    return " ".join(["slingctl metrics", *fmu, f"--preset {args.preset}", *reference, *sets])


def _print(result, maps, front, args) -> None:
    from ..design import design_text, front_sentences, front_summary, shown, tie_text, verdicts
    print(result.sentence())
    if result.worst_case_sentence():
        print(result.worst_case_sentence())
    if result.answer is not None and not result.reference.feasible:
        print(f"launch it again: {check_command(result, args)} (interpolated column)")
    ref = result.reference
    print("\nreference design: " + verdicts(ref, result.requirements, result.margin)
          + (f"; worst case: {verdicts(ref, result.requirements, result.margin, worst=True)}"
             if result.robustness.required else ""))
    each = (f" (each with its worst case: {result.robustness.description(result.axes)})"
            if result.robustness.required else "")
    print(f"grid: {len(result.grid)} designs, {sum(p.feasible for p in result.grid)} feasible; "
          f"{result.evaluations} designs launched in the refinement{each}")
    for m in maps:
        fixed = ", ".join(f"{k} = {shown(v)}" for k, v in m.fixed.items())
        print(f"feasibility map {m.x_name} x {m.y_name} ({fixed}): "
              f"{int(m.feasible.sum())} of {m.feasible.size} feasible")
    if front is not None:
        print(f"\nPareto front (rise time vs settling time +-1 BL): {front_summary(front)}:")
        for i in front.order():
            tied = tie_text(front, i, result.axes)
            print(f"  rise {front.objectives[i, 0] * 1e3:7.3f} ms  settling "
                  f"{front.objectives[i, 1] * 1e3:7.3f} ms  "
                  + design_text(front.designs[i], result.axes) + (f" ({tied})" if tied else ""))
        for line in front_sentences(front):
            print(f"  {line}")


def run(args: argparse.Namespace) -> int:
    with Outputs("slingctl design", args.overwrite) as out:
        return _run(args, out)


def _run(args: argparse.Namespace, out: Outputs) -> int:
    from ..design import design_and_front, feasibility_maps, parse_axes
    from ..progress import for_command
    from ..requirements import parse_requirement
    if not args.require:
        raise SlingctlError("give at least one --require, e.g. --require 'overshoot<10%'")
    if not args.vary:
        raise SlingctlError("give at least one --vary NAME[=LO:HI]")
    requirements = [parse_requirement(t) for t in args.require]
    for option, value, least in (("--grid", args.grid, 2), ("--map-grid", args.map_grid, 2)):
        if value < least:
            raise SlingctlError(f"{option} must be at least {least}, not {value}")
    if args.plot_pareto is not None and args.no_pareto:
        raise SlingctlError("--plot-pareto draws the Pareto front, which --no-pareto skips: "
                            "drop one of them")
    if args.plot_map is not None and len(args.vary) < 2:
        raise SlingctlError("--plot-map draws maps over two varied parameters: give a second "
                            "--vary, or drop --plot-map")
    plots = [p for p in (args.plot_map, args.plot_pareto) if p is not None]
    if plots:
        for path in plots:
            out.claim(check_figure_path(path), "figure")
    fmu, base = reference_design(args)
    axes = parse_axes(args.vary, fmu, base)
    robustness = robustness_of(args, fmu, base, axes)
    if args.field is not None and not args.field.is_file():
        raise SlingctlError(f"field data file not found: {args.field}")
    progress = for_command("design", quiet=args.json)
    result, front = design_and_front(requirements, axes, base, fmu=fmu, grid=args.grid,
                                     workers=args.workers, refine=not args.no_refine,
                                     pareto=not args.no_pareto, field=args.field,
                                     margin=args.margin, robustness=robustness,
                                     progress=progress)
    at = (result.answer or result.closest_miss).values
    maps = (feasibility_maps(requirements, axes, base, at, fmu=fmu, n=args.map_grid,
                             workers=args.workers, margin=args.margin, robustness=robustness,
                             progress=progress)
            if len(axes) > 1 else [])
    if args.plot_map is not None and maps:
        from ..controlfigures import feasibility_figure, save
        save(feasibility_figure(maps, {a.name: a.reference for a in axes},
                                result.answer.values if result.answer else None),
             args.plot_map, outputs=out)
    if args.plot_pareto is not None and front is not None:
        from ..controlfigures import pareto_figure, save
        save(pareto_figure(front, "rise time 10-90 % (ms)", "settling time, +-1 body length "
                                                             "(ms)"), args.plot_pareto,
             outputs=out)
    out.commit()
    if args.json:
        _common.print_json({**result.to_dict(), "check_command": check_command(result, args),
                            "maps": [m.to_dict() for m in maps],
                            "pareto": front.to_dict() if front is not None else None,
                            "parameters": base})
        return 0
    _print(result, maps, front, args)
    for path in plots:
        print(f"wrote {path}")
    return 0


def robustness_of(args: argparse.Namespace, fmu, base, axes):
    """The :class:`slingctl.design.Robustness` of the tolerance options, checked."""
    from ..design import Robustness
    from ..tolerance import check_toleranced
    if args.monte_carlo < 0:
        raise SlingctlError(f"--monte-carlo takes a number of sets (0: the corners), not "
                            f"{args.monte_carlo}")
    robustness = Robustness(args.tolerance, tuple(args.tolerance_on), args.monte_carlo,
                            args.seed, args.robust)
    names = robustness.names(axes)
    if len(set(names)) != len(names):
        raise SlingctlError(f"a parameter is toleranced twice: {', '.join(names)}")
    check_toleranced(names, fmu, base)
    if args.monte_carlo == 0:
        from ..tolerance import perturbations
        perturbations(names, args.tolerance)  # too many corners fails here, before any launch
    return robustness


def add_tolerance_options(parser: argparse.ArgumentParser) -> None:
    """--tolerance, --tolerance-on, --monte-carlo, --seed, --robust: the worst case."""
    from ..seeds import seed_type
    from ..tolerance import DEFAULT_TOLERANCE
    group = parser.add_argument_group(
        "worst case under a parameter tolerance",
        "The answer (or the closest miss) is launched again at the 2**n corners of +-t\n"
        "around its toleranced values (or at N Monte Carlo sets inside them) as one sweep, and\n"
        "its worst value of each requirement is printed.")
    group.add_argument("--tolerance", type=fraction_type("--tolerance", positive=True),
                       default=DEFAULT_TOLERANCE, metavar="FRACTION",
                       help="each toleranced parameter from (1 - t) to (1 + t) times its value "
                            f"(default {DEFAULT_TOLERANCE * 100:g} %%)")
    group.add_argument("--tolerance-on", action="append", default=[], metavar="NAME",
                       help="a toleranced parameter (repeatable; default: the varied ones)")
    group.add_argument("--monte-carlo", type=int, default=0, metavar="N",
                       help="N Monte Carlo sets, uniform in the box, instead of its corners "
                            "(default 0: the 2**n corners)")
    group.add_argument("--seed", type=seed_type, default=0,
                       help="seed of the Monte Carlo sets (default 0)")
    group.add_argument("--robust", action="store_true",
                       help="require it: the nearest design whose worst case meets every "
                            "requirement with the margin (each design launched with its "
                            "tolerance sets: about 9 times the launches for 3 parameters)")


def add_margin_option(parser: argparse.ArgumentParser) -> None:
    """--margin FRACTION: the slack every requirement must hold with (design, report)."""
    parser.add_argument("--margin", type=fraction_type("--margin"), default=DEFAULT_MARGIN,
                        metavar="FRACTION",
                        help="slack every requirement must hold with, relative to its limit, "
                             "e.g. 1%% (overshoot<10%% then needs 9.9 %% or less; default "
                             f"{DEFAULT_MARGIN * 100:g} %%, above the launches' read-off "
                             "error)")


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "design", help=COMMANDS["design"],
        description="Find the design nearest the reference (in log multiples of the varied "
        "parameters) whose nonlinear FMU launch meets every requirement: a grid sweep, then "
        "bisection and COBYLA from the nearest feasible grid designs; the answer is rounded "
        "toward the requirements to few significant digits and printed as it was launched, "
        "so typing it back reproduces it. Without one, say so and give the closest miss. "
        "Also a feasibility map for each pair of varied parameters (the others at the answer) and the "
        "non-dominated front of rise time against settling time over the grid, with the "
        "reference, Simulation 2 and the field-fitted design placed on it. Requirements: "
        "METRIC<LIMIT or >, <=, >= with METRIC one of overshoot, undershoot (% or a "
        "fraction up to 1), rise, peak_time, settling_abs (+-1 body length), settling_rel (2 %), "
        "settling_paper (s, ms, us), peak (m, mm).",
        epilog="example:\n  slingctl design --require 'overshoot<10%' --require "
               "'settling_abs<40ms' --require 'rise<10ms' \\\n    --vary radial.stiffnessScale "
               "--vary tension.stiffnessScale --vary web.dragScale \\\n    --plot-map "
               "docs/feasibility.png --plot-pareto docs/pareto.png",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(parser)
    parser.add_argument("--require", action="append", default=[], metavar="SPEC",
                        help="a requirement, e.g. 'overshoot<10%%' (repeatable)")
    parser.add_argument("--vary", action="append", default=[], metavar="NAME[=LO:HI]",
                        help="a parameter to vary, in its unit (default range 0.1 to 10 times "
                             "its reference value; repeatable)")
    add_margin_option(parser)
    add_tolerance_options(parser)
    parser.add_argument("--grid", type=int, default=9,
                        help="values per parameter of the search grid (default 9)")
    parser.add_argument("--map-grid", type=int, default=21,
                        help="values per parameter of each feasibility map (default 21)")
    parser.add_argument("--workers", type=int, help="processes of the sweeps (default: every "
                                                    "core)")
    parser.add_argument("--no-refine", action="store_true",
                        help="answer from the grid alone (no bisection/COBYLA)")
    parser.add_argument("--no-pareto", action="store_true", help="skip the Pareto front")
    _common.add_field_option(parser)
    parser.add_argument("--plot-map", type=output_path, metavar="FILE",
                        help="write the feasibility maps")
    parser.add_argument("--plot-pareto", type=output_path, metavar="FILE",
                        help="write the Pareto front")
    add_overwrite_option(parser)
    parser.set_defaults(run=run)
