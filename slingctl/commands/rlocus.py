"""`slingctl rlocus`: the poles of each regime as one parameter varies, and where zeta crosses
chosen levels."""

from __future__ import annotations

import argparse

from ..errors import SlingctlError
from ..fileio import check_figure_path, output_path
from ..parameters import PRESETS
from ..outputs import Outputs, add_overwrite_option
from ..units import quantity_type
from . import COMMANDS, _common

DEFAULT_VALUES = 41


def add_design_options(parser: argparse.ArgumentParser) -> None:
    """--preset, --set, --fmu, --fmi-version, --json: the reference design and the FMU."""
    group = parser.add_argument_group("reference design")
    group.add_argument("--preset", default="sim1", choices=list(PRESETS),
                       help="the reference design's parameter set (default: sim1)")
    group.add_argument("--set", dest="assignments", action="append", default=[],
                       metavar="NAME=VALUE", help="set a parameter of the reference design, "
                                                  "with an optional unit (repeatable)")
    _common.add_fmu_options(group)
    group.add_argument("--json", action="store_true", help="print machine-readable JSON")


def reference_design(args: argparse.Namespace):
    """(FMU path, the reference design's parameter values) of the options."""
    from ..locate import fmu_path
    from ..parameters import resolve
    fmu = (args.fmu if args.fmu is not None else fmu_path(args.fmi_version)).resolve()
    if not fmu.is_file():
        raise SlingctlError(f"FMU not found: {fmu}. Build it with `python build_fmu.py`")
    return fmu, resolve(fmu, args.preset, None, args.assignments)


def run(args: argparse.Namespace) -> int:
    with Outputs("slingctl rlocus", args.overwrite) as out:
        return _run(args, out)


def _run(args: argparse.Namespace, out: Outputs) -> int:
    from ..paramrange import parse_range
    from ..rootlocus import root_locus
    fmu, base = reference_design(args)
    span = parse_range(args.vary, fmu, default_n=DEFAULT_VALUES, scale=args.scale)
    levels = args.zeta or None
    if levels is not None and any(not 0.0 < z <= 10.0 for z in levels):
        raise SlingctlError(f"--zeta levels are damping ratios in (0, 10], not "
                            f"{', '.join(f'{z:g}' for z in levels)}")
    if args.plot is not None:
        out.claim(check_figure_path(args.plot), "figure")
    from ..progress import for_command
    kwargs = {} if levels is None else {"zeta_levels": levels}
    locus = root_locus(span.name, span.values(), base=base, fmu=fmu, log=span.log,
                       refine=not args.no_refine, progress=for_command("rlocus", args.json),
                       **kwargs)
    if args.points:
        from ._points import check_point_names  # here: `report --help` imports this module
        check_point_names(args.points, list(locus.poles), "this locus")
        locus = _only(locus, args.points)
    if args.plot is not None:
        from ..controlfigures import root_locus_figure, save
        save(root_locus_figure(locus), args.plot, outputs=out)
        out.commit()
    if args.json:
        _common.print_json(locus.to_dict())
        return 0
    print(f"root locus over {span.name} = {span.low:g} .. {span.high:g} ({span.n} values, "
          f"{'log' if span.log else 'linear'}); reference {locus.reference_value:g}")
    print(f"\nreference design ({locus.parameter} = {locus.reference_value:g}): zeta and wn "
          "(rad/s) of each operating point's modes")
    for name in dict.fromkeys([*locus.reference_zeta, *locus.poles]):
        if name not in locus.reference_zeta:
            print(f"  {name:24s} not visited by the reference launch")
            continue
        cells = [f"{axis}: zeta {locus.reference_zeta[name][j]:.3g} wn "
                 f"{locus.reference_wn[name][j]:.4g}" for j, axis in enumerate("xy")]
        print(f"  {name:24s} " + "   ".join(cells))
    print(f"\ndamping-ratio crossings ({len(locus.crossings)}):")
    for c in locus.crossings:
        print(f"  {c.sentence(locus.parameter)}")
    if args.plot is not None:
        print(f"\nwrote {args.plot}")
    return 0


def _only(locus, names):
    from dataclasses import replace
    return replace(locus, poles={n: locus.poles[n] for n in names},
                   zeta={n: locus.zeta[n] for n in names}, wn={n: locus.wn[n] for n in names},
                   reference_poles={n: v for n, v in locus.reference_poles.items()
                                    if n in names},
                   reference_zeta={n: v for n, v in locus.reference_zeta.items() if n in names},
                   reference_wn={n: v for n, v in locus.reference_wn.items() if n in names},
                   crossings=[c for c in locus.crossings if c.point in names])


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "rlocus", help=COMMANDS["rlocus"],
        description="Run the launch at each value of one parameter, linearise it, and follow "
        "the poles of every operating point on the s-plane; report where a mode's damping "
        "ratio crosses chosen levels (refined by root finding on the linearisation). This is "
        "the parameter root locus; the Evans gain root locus of the tension-line loop is "
        "slingctl loop --rlocus.",
        epilog="examples:\n  slingctl rlocus --vary tension.stiffnessScale=0.01:100\n"
               "  slingctl rlocus --vary radial.E=1GPa:10GPa:19 --scale lin --zeta 0.3\n"
               "  slingctl rlocus --vary web.dragScale=0.1:10 --point 'above rest' "
               "--plot docs/rlocus.png",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(parser)
    parser.add_argument("--vary", required=True, metavar="NAME=LO:HI[:N]",
                        help=f"the parameter and its range, optional units (default N "
                             f"{DEFAULT_VALUES})")
    parser.add_argument("--scale", choices=["auto", "log", "lin"], default="auto",
                        help="spacing of the values (auto: log when LO > 0 and HI/LO >= 10)")
    parser.add_argument("--zeta", action="append", type=quantity_type("1", "--zeta"), default=[],
                        metavar="LEVEL",
                        help="report where a mode's zeta crosses LEVEL (repeatable; default "
                             "0.2, 0.5, 0.7, 1)")
    parser.add_argument("--point", dest="points", action="append", default=[], metavar="NAME",
                        help="only this operating point (repeatable; default every one)")
    parser.add_argument("--no-refine", action="store_true",
                        help="interpolate the crossings between grid values instead of "
                             "root finding")
    parser.add_argument("--plot", type=output_path, metavar="FILE",
                        help="write the s-plane figure (.png, .svg, .pdf)")
    add_overwrite_option(parser)
    parser.set_defaults(run=run)
