"""The Monte Carlo options of the closed-loop commands (`closedloop`, `synth`) and their
output: the loop co-simulated over the web's parameter tolerances (:mod:`slingctl.robustness`).
"""

from __future__ import annotations

import argparse
from contextlib import nullcontext

from ..fileio import check_figure_path, output_path
from ..requirements import fraction_type, parse_requirement, value_text
from ..seeds import seed_type
from . import _common

DEFAULT_TOLERANCE = 0.05   # slingctl.tolerance.DEFAULT_TOLERANCE, not imported at --help


def add_options(parser: argparse.ArgumentParser) -> None:
    """--monte-carlo, --tolerance, --tolerance-on, --seed, --require, the runner options and
    --distribution-figure."""
    group = parser.add_argument_group(
        "Monte Carlo over the web's parameter tolerances",
        "The loop is co-simulated again at N sets of the web's parameters, each toleranced\n"
        "parameter uniform in (1 - t) to (1 + t) times its value; the distribution of each\n"
        "metric, its worst case and the share of the sets meeting every requirement are\n"
        "reported.")
    group.add_argument("--monte-carlo", type=int, default=0, metavar="N",
                       help="co-simulate N Monte Carlo sets (default 0: none)")
    group.add_argument("--tolerance", type=fraction_type("--tolerance", positive=True),
                       default=DEFAULT_TOLERANCE, metavar="FRACTION",
                       help="each toleranced parameter from (1 - t) to (1 + t) times its value "
                            f"(default {DEFAULT_TOLERANCE * 100:g} %%)")
    group.add_argument("--tolerance-on", action="append", default=[], metavar="NAME",
                       help="a toleranced web parameter (repeatable; default spider.mass, "
                            "radial.E, tension.E, web.dragScale)")
    group.add_argument("--seed", type=seed_type, default=0,
                       help="seed of the Monte Carlo sets (default 0)")
    group.add_argument("--require", action="append", default=[], metavar="SPEC",
                       help="a requirement every set should meet, e.g. 'overshoot<10%%' or "
                            "'settling_abs<60ms' (repeatable; metrics overshoot, rise, "
                            "settling_abs, settling_rel; default overshoot<10%%)")
    _common.add_runner_options(group)
    group.add_argument("--distribution-figure", type=output_path, metavar="PNG",
                       help="write the histograms of the sets' overshoot and settling time")


def check(args: argparse.Namespace, web_fmu, web_values) -> None:
    """Refuse, before any co-simulation, Monte Carlo options without --monte-carlo, a negative
    count, a requirement the loop does not report, a toleranced parameter the web does not
    have (or whose value in `web_values` is 0)."""
    from ..errors import SlingctlError
    if args.monte_carlo < 0:
        raise SlingctlError(f"--monte-carlo takes a number of sets, 0 or more, not "
                            f"{args.monte_carlo}")
    if args.monte_carlo == 0:
        given = [o for o, v in (("--tolerance", args.tolerance != DEFAULT_TOLERANCE),
                                ("--tolerance-on", args.tolerance_on), ("--seed", args.seed),
                                ("--require", args.require),
                                ("--distribution-figure", args.distribution_figure),
                                ("--workers", args.workers), ("--scheduler", args.scheduler),
                                ("--local-cluster", args.local_cluster)) if v]
        if given:
            one = len(given) == 1
            raise SlingctlError(f"{' and '.join(given)} {'does' if one else 'do'} not apply "
                                f"without --monte-carlo N: add it, or drop "
                                f"{'it' if one else 'them'}")
        return
    from ..robustness import DEFAULT_TOLERANCED, check_requirements
    from ..tolerance import check_toleranced
    check_requirements(args.require)
    check_toleranced(args.tolerance_on or DEFAULT_TOLERANCED, web_fmu, web_values)


def _runner(args: argparse.Namespace):
    """The executor context the options ask for: a Dask client, or None (local)."""
    if args.scheduler or args.local_cluster:
        from ..sweep.executors import dask_client
        return dask_client(args.scheduler, args.local_cluster)
    return nullcontext(None)


def run(args: argparse.Namespace, loop, step: float, stop_time: float, progress) -> dict | None:
    """The Monte Carlo the options ask for (None without --monte-carlo)."""
    if not args.monte_carlo:
        return None
    from ..robustness import DEFAULT_REQUIREMENTS, DEFAULT_TOLERANCED, monte_carlo
    progress(f"Monte Carlo of {args.monte_carlo} sets over +-{args.tolerance * 100:g} % of the "
             "web's parameters")
    with _runner(args) as client:
        return monte_carlo(loop, samples=args.monte_carlo, step=step, stop_time=stop_time,
                           requirements=args.require or DEFAULT_REQUIREMENTS,
                           tolerance=args.tolerance,
                           parameters=args.tolerance_on or DEFAULT_TOLERANCED, seed=args.seed,
                           executor=client, workers=args.workers, progress=progress)


def print_result(result: dict) -> None:
    """The Monte Carlo in a few lines: what was drawn, each metric's spread, the worst case
    and the share meeting the requirements."""
    print(f"Monte Carlo: {result['description']}")
    for metric, label, factor, unit in (("overshoot", "overshoot", 1e2, "%"),
                                        ("settling_time_absolute", "settling, 1 body length",
                                         1e3, "ms"),
                                        ("rise_time", "rise time", 1e3, "ms")):
        d = result["distribution"][metric]
        print(f"  {label:24s} median {d['q50'] * factor:.4g} {unit}, 5-95 % "
              f"{d['q05'] * factor:.4g} to {d['q95'] * factor:.4g} {unit}, largest "
              f"{d['max'] * factor:.4g} {unit} ({d['missing']} of {d['count'] + d['missing']} "
              "without a value)")
    for text, worst in result["worst"].items():
        value = worst["value"]
        print(f"  worst case of {text}: {value_text(parse_requirement(text), value)} "
              f"(set {worst['set']}, margin {worst['margin']:+.1%})")
    share = result["share_meeting"]
    low, high = share["ci95"]
    print(f"  meeting every requirement: {share['meeting']} of {share['sets']} sets "
          f"({share['share']:.0%}; 95 % interval {low:.0%} to {high:.0%})"
          + ("" if not result["invalid"] else f"; {result['invalid']} sets failed: "
             f"{result['note']}"))


def claim_figure(out, args: argparse.Namespace):
    """--distribution-figure claimed in `out` (a PNG; refused before any work if it cannot be
    written), or None without it."""
    if not args.distribution_figure:
        return None
    return out.claim(check_figure_path(args.distribution_figure, suffixes=(".png",)), "figure")


def write_figure(out, path, result: dict) -> None:
    """The histograms into the claimed `path` (staged)."""
    from ..figures import write_figure as write
    from ..robustness import figure
    with out.staged(path) as staged:
        write(figure(result), staged, "png", dpi=110)
