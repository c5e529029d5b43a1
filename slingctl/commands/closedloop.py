"""`slingctl closedloop`: the spider reels its tension line under a PID; SSP co-simulation."""

from __future__ import annotations

import argparse
import math
import shutil
import tempfile
from dataclasses import asdict
from pathlib import Path

from .. import closedloop as cl
from .. import parameters as params
from ..errors import SlingctlError
from ..fileio import check_figure_path, output_path
from ..master import steps
from ..outputs import Outputs, add_overwrite_option
from ..progress import for_command
from ..requirements import fraction_type
from ..ssp import read_ssp, write_ssp
from ..units import quantity_type
from . import COMMANDS, _common, _robustness

#: (row label, Achieved / LinearPrediction field, factor) of the table.
ROWS = (("overshoot [%]", "overshoot", 1e2), ("rise time [ms]", "rise_time", 1e3),
        ("settling, 1 body length [ms]", "settling_time_absolute", 1e3),
        ("settling, 2 % [ms]", "settling_time_relative", 1e3),
        ("arrest zeta", "zeta", 1.0), ("largest line change [mm]", "max_output", 1e3),
        ("fastest line rate [m/s]", "max_rate", 1.0),
        ("time at travel limit [ms]", "time_at_travel_limit", 1e3),
        ("time at rate limit [ms]", "time_at_rate_limit", 1e3))


def _cell(source, field: str, factor: float) -> str:
    value = getattr(source, field, math.nan)
    return "n/a" if not math.isfinite(value) else f"{value * factor:.4g}"


def _controller_values(args, design: cl.Design | None) -> dict:
    values = design.controller_parameters(args.travel, args.rate) if design else {}
    values.update(params.resolve(cl.controller_fmu(), "sim1", None, args.controller_set))
    return values


def _prediction(web_values: dict, controller: dict) -> tuple:
    """Linear open- and closed-loop predictions and margins for the controller's gains."""
    known = params.settable(cl.controller_fmu())
    value = {n: controller.get(n, known[n].start) for n in known}
    gains = (value["controller.kp"], value["controller.td"], value["controller.tf"],
             value["controller.samplePeriod"])
    ti = value["controller.ti"]
    model = cl.arrest(web_values)
    return (cl.predict(model, 0.0, 0.0, 0.0, gains[3]), cl.predict(model, *gains, ti),
            cl.margins(model, *gains, ti), gains)


def print_table(columns: dict) -> None:
    """What the linear columns assume, then the table of linear against achieved metrics
    (column label to LinearPrediction or Achieved; the assumptions of "closed, linear")."""
    print("the linear columns assume: " + "; ".join(columns["closed, linear"].assumptions))
    print(f"{'metric':30s}" + "".join(f"{c:>19s}" for c in columns))
    for label, field, factor in ROWS:
        print(f"{label:30s}" + "".join(f"{_cell(s, field, factor):>19s}" for s in columns.values()))


def _print(result: dict) -> None:
    kp, td, tf, ts = result["gains"]
    print(f"controller: kp = {kp:.4g}, td = {td * 1e3:.4g} ms, tf = {tf * 1e3:.4g} ms, "
          f"Ts = {ts * 1e3:.4g} ms; communication step {result['step'] * 1e3:.4g} ms")
    closed = result["table"]["closed, linear"]
    print(f"loop (linear arrest): gain margin {result['gain_margin_db']:.3g} dB, phase margin "
          f"{result['phase_margin_deg']:.3g} deg, closed loop {closed.stability}")
    print_table(result["table"])
    for line in result["verdict"]:
        print(line)
    if result["monte_carlo"]:
        _robustness.print_result(result["monte_carlo"])


def _verdict(open_run: cl.Achieved, closed_run: cl.Achieved, free_run: cl.Achieved,
             target: float) -> list[str]:
    rise = closed_run.rise_time / open_run.rise_time - 1.0
    return [f"target overshoot < {target:.0%}: {closed_run.overshoot:.1%} "
            f"({'met' if closed_run.overshoot < target else 'MISSED'}); without the line's "
            f"limits the same controller gives {free_run.overshoot:.1%}",
            f"target rise time within {cl.RISE_TOLERANCE:.0%} of the open loop: {rise:+.1%} "
            f"({'met' if abs(rise) <= cl.RISE_TOLERANCE else 'MISSED'})"]


def _check_limits(args: argparse.Namespace) -> None:
    """Refuse a line travel or rate limit that is not positive, in the options' own words (the
    controller FMU would refuse its outputMin/outputMax or rateLimit)."""
    for option, value, what in (("--travel", args.travel, "m of line either way"),
                                ("--rate", args.rate, "m/s of line")):
        if not (math.isfinite(value) and value > 0.0):
            raise SlingctlError(f"{option} must be positive ({what}), not {value:g}")


#: The options that make the SSP of a new loop; --run takes an SSP as it is.
LOOP_OPTIONS = ("--preset", "--set", "--controller-set", "--no-design", "--travel", "--rate",
                "--sample-period", "--tf", "--stop-time", "--ssp")


def run(args: argparse.Namespace) -> int:
    if args.ssp_in:
        _common.refuse_options(args, LOOP_OPTIONS, "to --run, which runs the SSP as it is "
                               "(its parameters and stop time)")
    _check_limits(args)
    step = args.step
    sample_period = args.sample_period or step
    cl.check_sample_period(sample_period, step)
    with Outputs("slingctl closedloop", args.overwrite) as out, \
            tempfile.TemporaryDirectory(prefix="slingctl-closedloop-") as tmp:
        figure = (out.claim(check_figure_path(args.figure, suffixes=(".png",)), "figure")
                  if args.figure else None)  # it writes PNG
        ssp = out.claim(args.ssp, "SSP file") if args.ssp else None  # --run refuses --ssp
        histograms = _robustness.claim_figure(out, args)
        if args.ssp_in:
            system = read_ssp(args.ssp_in, Path(tmp) / "ssp")
            web_values = dict(system.component("web").parameters)
            cl.check_step(web_values, step, system.stop_time)
            controller = dict(system.component("controller").parameters)
            _robustness.check(args, system.component("web").fmu, web_values)
        else:
            web_values = params.resolve(cl.web_fmu(), args.preset, None, args.assignments)
            cl.check_step(web_values, step, args.stop_time)
            _robustness.check(args, cl.web_fmu(), web_values)
            design = None if args.no_design else cl.design(
                web_values, target=args.target, sample_period=sample_period, tf=args.tf)
            controller = _controller_values(args, design)
            loop = cl.system(web_values, controller, stop_time=args.stop_time)
            system = read_ssp(write_ssp(Path(tmp) / "closedloop.ssp", loop), Path(tmp) / "ssp")
        stop = args.stop_time if args.ssp_in is None else system.stop_time
        steps(stop, step)
        open_prediction, closed_prediction, (gm, pm), gains = _prediction(web_values, controller)
        runs = cl.co_simulate(system, step, stop)
        open_run, closed_run, free_run = (runs.achieved[k] for k in ("open", "closed",
                                                                      "no limits"))
        result = {"step": step, "gains": gains, "gain_margin_db": gm, "phase_margin_deg": pm,
                  "table": {"open, linear": open_prediction, "open, achieved": open_run,
                            "closed, linear": closed_prediction, "closed, achieved": closed_run,
                            "closed, no limits": free_run},
                  "verdict": _verdict(open_run, closed_run, free_run, args.target),
                  "monte_carlo": _robustness.run(args, system, step, stop,
                                                 for_command("closedloop", quiet=args.json))}
        if figure:
            with out.staged(figure) as path:
                from ..figures import write_figure  # matplotlib: only to draw
                write_figure(cl.figure(runs.open_loop, runs.closed_loop, runs.body_length), path,
                             "png", dpi=110)
        if histograms:
            _robustness.write_figure(out, histograms, result["monte_carlo"])
        if ssp:
            with out.staged(ssp) as path:
                shutil.copyfile(Path(tmp) / "closedloop.ssp", path)
    if args.json:
        _common.print_json({**result, "table": {k: asdict(v) for k, v in result["table"].items()},
                            "web": web_values, "controller": controller})
    else:
        _print(result)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "closedloop", help=COMMANDS["closedloop"],
        description="Design a PID on the linearised arrest regime (python-control), write the web "
        "and the controller FMU as an SSP, run it in slingctl's fixed-step master and report "
        "linear-predicted against achieved metrics, open and closed loop, the closed loop "
        "also without the line's travel and rate limits, and the time spent at each limit.",
        epilog="example: slingctl closedloop --ssp loop.ssp --figure docs/closedloop.png",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--preset", default="sim1", choices=list(params.PRESETS),
                        help="the web's parameter set (default: sim1)")
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="NAME=VALUE", help="set a web parameter (repeatable)")
    parser.add_argument("--controller-set", action="append", default=[], metavar="NAME=VALUE",
                        help="set a controller parameter, overriding the design (repeatable), "
                             "e.g. controller.kp=0.5")
    parser.add_argument("--no-design", action="store_true",
                        help="use the controller's defaults and --controller-set, no design")
    parser.add_argument("--target", type=fraction_type("--target", positive=True),
                        default=cl.TARGET_OVERSHOOT, metavar="OVERSHOOT",
                        help="design target: overshoot, e.g. 10%% or the fraction 0.1 "
                             "(default 10 %%)")
    parser.add_argument("--travel", type=quantity_type("m", "--travel"), default=cl.TRAVEL,
                        help="line travel limit either way, in m or with a unit, e.g. 3mm "
                             "(default 3e-3)")
    parser.add_argument("--rate", type=quantity_type("m/s", "--rate"), default=cl.RATE_LIMIT,
                        help="line rate limit, in m/s or with a unit, e.g. 500mm/s (default 0.5)")
    parser.add_argument("--step", type=quantity_type("s", "--step"), default=cl.SAMPLE_PERIOD,
                        help="communication step, in s or with a unit, e.g. 0.5ms "
                             "(default 5e-4)")
    parser.add_argument("--sample-period", type=quantity_type("s", "--sample-period"),
                        help="controller sample period, in s or with a unit: a multiple of "
                             "--step (default: --step)")
    parser.add_argument("--tf", type=quantity_type("s", "--tf"), metavar="TIME",
                        help="the design's derivative filter time constant, in s or with a "
                             "unit, e.g. 0.5ms (default: the sample period)")
    parser.add_argument("--stop-time", type=quantity_type("s", "--stop-time"), default=0.2,
                        help="horizon, in s or with a unit, e.g. 200ms (default 0.2)")
    parser.add_argument("--run", dest="ssp_in", type=Path, metavar="SSP",
                        help="run this SSP (components 'web' and 'controller') instead")
    parser.add_argument("--ssp", type=output_path, metavar="PATH",
                        help="also write the SSP here")
    parser.add_argument("--figure", type=output_path, metavar="PNG",
                        help="write the open against closed loop figure here")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    add_overwrite_option(parser)
    _robustness.add_options(parser)
    parser.set_defaults(run=run)
