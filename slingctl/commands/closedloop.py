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
from ..fileio import output_path
from ..figures import write_figure
from ..master import run_system, steps
from ..outputs import Outputs, add_overwrite_option
from ..requirements import fraction_type
from ..ssp import read_ssp, write_ssp
from . import _common

RECORD = {"web": ["position.y", "velocity.y"], "controller": ["output"]}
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
    model = cl.arrest(web_values)
    return (cl.predict(model, 0.0, 0.0, 0.0, gains[3]), cl.predict(model, *gains),
            cl.margins(model, *gains), gains)


def _print(result: dict) -> None:
    kp, td, tf, ts = result["gains"]
    print(f"controller: kp = {kp:.4g}, td = {td * 1e3:.4g} ms, tf = {tf * 1e3:.4g} ms, "
          f"Ts = {ts * 1e3:.4g} ms; communication step {result['step'] * 1e3:.4g} ms")
    closed = result["table"]["closed, linear"]
    print(f"loop (linear arrest): gain margin {result['gain_margin_db']:.3g} dB, phase margin "
          f"{result['phase_margin_deg']:.3g} deg, closed loop {closed.stability}")
    print("the linear columns assume: " + "; ".join(closed.assumptions))
    columns = result["table"]
    print(f"{'metric':30s}" + "".join(f"{c:>19s}" for c in columns))
    for label, field, factor in ROWS:
        print(f"{label:30s}" + "".join(f"{_cell(s, field, factor):>19s}" for s in columns.values()))
    for line in result["verdict"]:
        print(line)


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
        figure = out.claim(args.figure, "figure") if args.figure else None
        ssp = out.claim(args.ssp, "SSP file") if args.ssp else None  # --run refuses --ssp
        if args.ssp_in:
            system = read_ssp(args.ssp_in, Path(tmp) / "ssp")
            web_values = dict(system.component("web").parameters)
            cl.check_step(web_values, step, system.stop_time)
            controller = dict(system.component("controller").parameters)
        else:
            web_values = params.resolve(cl.web_fmu(), args.preset, None, args.assignments)
            cl.check_step(web_values, step, args.stop_time)
            design = None if args.no_design else cl.design(
                web_values, target=args.target, sample_period=sample_period, tf=args.tf)
            controller = _controller_values(args, design)
            loop = cl.system(web_values, controller, stop_time=args.stop_time)
            system = read_ssp(write_ssp(Path(tmp) / "closedloop.ssp", loop), Path(tmp) / "ssp")
        stop = args.stop_time if args.ssp_in is None else system.stop_time
        steps(stop, step)
        cl.check_sample_period(controller.get("controller.samplePeriod", sample_period), step)
        open_prediction, closed_prediction, (gm, pm), gains = _prediction(web_values, controller)
        closed = run_system(system, step, stop, RECORD)
        held = {**controller, "controller.kp": 0.0, "controller.td": 0.0, "controller.ti": 0.0,
                "controller.tf": 0.0}
        opened = run_system(cl.system(web_values, held, stop_time=stop), step, stop, RECORD)
        free = run_system(cl.system(web_values, cl.unsaturated(controller), stop_time=stop),
                          step, stop, RECORD)
        band = float(web_values.get("spider.bodyLength",
                                    params.settable(cl.web_fmu())["spider.bodyLength"].start))
        limits = cl.Limits.of(controller)
        open_run, closed_run, free_run = (
            cl.achieved(r.time, r["web.position.y"], r["controller.output"], band,
                        sample_period=gains[3], limits=limit)
            for r, limit in ((opened, limits), (closed, limits), (free, None)))
        result = {"step": step, "gains": gains, "gain_margin_db": gm, "phase_margin_deg": pm,
                  "table": {"open, linear": open_prediction, "open, achieved": open_run,
                            "closed, linear": closed_prediction, "closed, achieved": closed_run,
                            "closed, no limits": free_run},
                  "verdict": _verdict(open_run, closed_run, free_run, args.target)}
        if figure:
            with out.staged(figure) as path:
                write_figure(cl.figure(opened, closed, band), path, "png", dpi=110)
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
        "closedloop", help="the spider reels its tension line under a PID (SSP co-simulation)",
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
    parser.add_argument("--travel", type=float, default=cl.TRAVEL,
                        help="line travel limit either way, m (default 3e-3)")
    parser.add_argument("--rate", type=float, default=cl.RATE_LIMIT,
                        help="line rate limit, m/s (default 0.5)")
    parser.add_argument("--step", type=float, default=cl.SAMPLE_PERIOD,
                        help="communication step, s (default 5e-4)")
    parser.add_argument("--sample-period", type=float,
                        help="controller sample period, s: a multiple of --step (default: --step)")
    parser.add_argument("--tf", type=float, metavar="SECONDS",
                        help="the design's derivative filter time constant, s (default: the "
                             "sample period)")
    parser.add_argument("--stop-time", type=float, default=0.2, help="horizon, s (default 0.2)")
    parser.add_argument("--run", dest="ssp_in", type=Path, metavar="SSP",
                        help="run this SSP (components 'web' and 'controller') instead")
    parser.add_argument("--ssp", type=output_path, metavar="PATH",
                        help="also write the SSP here")
    parser.add_argument("--figure", type=output_path, metavar="PNG",
                        help="write the open against closed loop figure here")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    add_overwrite_option(parser)
    parser.set_defaults(run=run)
