"""`slingctl synth`: a controller synthesised on the linear arrest (PID loop shaping, pole
placement, LQR), verified on the nonlinear web through the SSP co-simulation."""

from __future__ import annotations

import argparse
import shutil
import tempfile
from dataclasses import asdict
from pathlib import Path

from .. import closedloop as cl
from .. import parameters as params
from ..errors import SlingctlError
from ..fileio import check_figure_path, output_path
from ..outputs import Outputs, add_overwrite_option
from ..progress import for_command
from ..units import parse_quantity, quantity_type
from . import COMMANDS, _common, _robustness

#: The methods: (help, description).
METHODS = {
    "pidtune": ("PD, PID or PI tuned to a crossover and phase margin (loop shaping)",
                "Tune the controller FMU's PD, PID (ti = 4 td) or PI so that the sampled loop "
                "(zero-order hold, one sample of delay) crosses 0 dB at --crossover with "
                "--phase-margin, as MATLAB's pidtune(sys, type, wc) with a phase-margin "
                "target."),
    "place": ("state feedback placing the arrest's poles (control.place)",
              "Place the sampled arrest's two poles by state feedback on position.y and "
              "velocity.y (control.place), run by the controller FMU as a PD without filter."),
    "lqr": ("state feedback by discrete LQR with Bryson's weights (control.dlqr)",
            "The discrete LQR of the sampled arrest with Bryson's weights (each of y, vy and "
            "the line change weighted by one over its largest acceptable value squared), run "
            "by the controller FMU as a PD without filter."),
}


def _poles(text: str):
    """--poles: ``zeta=Z,wn=W`` (each with an optional unit: ``zeta=70%,wn=0.3krad/s``) or
    complex poles ``-200+200j,-200-200j`` (rad/s); a bad one is a usage error."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    pairs = dict(p.split("=", 1) for p in parts if "=" in p)
    try:
        if pairs:
            if set(pairs) != {"zeta", "wn"} or len(parts) != 2:
                raise ValueError
            return ("zeta-wn", parse_quantity(pairs["zeta"], "1", "--poles zeta"),
                    parse_quantity(pairs["wn"], "1/s", "--poles wn"))
        return ("poles", [complex(p.replace(" ", "")) for p in parts])
    except (ValueError, SlingctlError):
        raise argparse.ArgumentTypeError(
            f"--poles '{text}': give zeta=Z,wn=W (wn in rad/s) or two poles in rad/s, e.g. "
            "-200+200j,-200-200j") from None


def _synthesise(args, model):
    from .. import synthesis as sy
    if args.method == "pidtune":
        return sy.tune_pid(model, args.crossover, args.phase_margin, form=args.form, tf=args.tf,
                           sample_period=args.sample_period_s)
    if args.method == "place":
        spec = args.poles
        poles = sy.poles_from(*spec[1:]) if spec[0] == "zeta-wn" else spec[1]
        return sy.place_poles(model, poles, sample_period=args.sample_period_s)
    return sy.lqr(model, max_y=args.max_y,
                  max_vy=model.speed if args.max_vy is None else args.max_vy,
                  max_line=args.travel if args.max_line is None else args.max_line,
                  sample_period=args.sample_period_s)


def _verdict(synthesis, runs) -> list[str]:
    closed, free = runs.achieved["closed"], runs.achieved["no limits"]
    lines = [f"linear prediction: overshoot {synthesis.closed_loop.overshoot:.1%}, arrest "
             f"zeta {synthesis.closed_loop.zeta:.3f}, wn {synthesis.closed_loop.wn:.4g} rad/s, "
             f"asking for {synthesis.closed_loop.max_output * 1e3:.3g} mm of line at up to "
             f"{synthesis.closed_loop.max_rate:.3g} m/s",
             f"nonlinear web, no limits: overshoot {free.overshoot:.1%} (largest line change "
             f"{free.max_output * 1e3:.3g} mm, fastest {free.max_rate:.3g} m/s)",
             f"nonlinear web, the spider's limits: overshoot {closed.overshoot:.1%}; the line "
             f"sat {closed.time_at_travel_limit * 1e3:.3g} ms at its travel limit and moved "
             f"{closed.time_at_rate_limit * 1e3:.3g} ms at its rate limit"]
    return lines


def _print(result: dict, synthesis) -> None:
    from .closedloop import print_table
    print(f"synthesis ({synthesis.method}) on the linear arrest: "
          + ", ".join(f"{k} = {v}" for k, v in _design_text(synthesis).items()))
    print(f"controller: kp = {synthesis.kp:.4g}, td = {synthesis.td * 1e3:.4g} ms, ti = "
          f"{synthesis.ti * 1e3:.4g} ms, tf = {synthesis.tf * 1e3:.4g} ms, Ts = "
          f"{synthesis.sample_period * 1e3:.4g} ms; communication step "
          f"{result['step'] * 1e3:.4g} ms")
    for line in synthesis.realised:
        print(f"realised: {line}")
    print(f"loop (linear arrest): gain margin {synthesis.gain_margin_db:.3g} dB, phase margin "
          f"{synthesis.phase_margin_deg:.3g} deg, closed loop {synthesis.closed_loop.stability}; "
          "poles " + ", ".join(_pole_text(p) for p in synthesis.realised_poles_s))
    print_table(result["table"])
    for line in result["verdict"]:
        print(line)
    if result.get("monte_carlo"):
        _robustness.print_result(result["monte_carlo"])


def _pole_text(pole) -> str:
    re, im = pole
    return f"{re:.4g}" if im == 0.0 else f"{re:.4g}{im:+.4g}j"


def _design_text(synthesis) -> dict:
    d = synthesis.design
    if synthesis.method == "pidtune":
        return {"form": d["form"], "crossover": f"{d['crossover_rad_s']:g} rad/s",
                "phase margin": f"{d['phase_margin_deg']:g} deg"}
    text = {"gain": f"u = -({d['gain'][0]:.4g} y + {d['gain'][1]:.4g} vy)",
            "design poles": ", ".join(_pole_text(p) for p in d["design_poles_s"])}
    if synthesis.method == "lqr":
        text = {"Bryson's largest y": f"{d['max_y_m'] * 1e3:.3g} mm",
                "vy": f"{d['max_vy_m_s']:.3g} m/s", "line": f"{d['max_line_m'] * 1e3:.3g} mm",
                **text}
    return text


def run(args: argparse.Namespace) -> int:
    from ..master import steps
    from ..ssp import read_ssp, write_ssp
    from ..synthesis import figure

    step = args.step
    args.sample_period_s = args.sample_period or step
    cl.check_sample_period(args.sample_period_s, step)
    steps(args.stop_time, step)
    progress = for_command("synth", quiet=args.json)
    with Outputs("slingctl synth", args.overwrite) as out, \
            tempfile.TemporaryDirectory(prefix="slingctl-synth-") as tmp:
        figure_path = (out.claim(check_figure_path(args.figure, suffixes=(".png",)), "figure")
                       if args.figure else None)  # it writes PNG
        ssp = out.claim(args.ssp, "SSP file") if args.ssp else None
        histograms = _robustness.claim_figure(out, args)
        web_values = params.resolve(cl.web_fmu(), args.preset, None, args.assignments)
        cl.check_step(web_values, step, args.stop_time)
        _robustness.check(args, cl.web_fmu(), web_values)
        progress("linearising the arrest")
        model = cl.arrest(web_values)
        progress(f"synthesising ({args.method})")
        synthesis = _synthesise(args, model)
        controller = synthesis.controller_parameters(args.travel, args.rate)
        written = write_ssp(Path(tmp) / "synth.ssp",
                            cl.system(web_values, controller, stop_time=args.stop_time))
        loop = read_ssp(written, Path(tmp) / "ssp")
        runs = cl.co_simulate(loop, step, args.stop_time, progress)
        result = {"method": args.method, "step": step,
                  "table": {"open, linear": synthesis.open_loop,
                            "open, achieved": runs.achieved["open"],
                            "closed, linear": synthesis.closed_loop,
                            "closed, achieved": runs.achieved["closed"],
                            "closed, no limits": runs.achieved["no limits"]},
                  "verdict": _verdict(synthesis, runs),
                  "monte_carlo": _robustness.run(args, loop, step, args.stop_time, progress)}
        if figure_path:
            with out.staged(figure_path) as path:
                from ..figures import write_figure
                write_figure(figure(model, synthesis, runs), path, "png", dpi=110)
        if histograms:
            _robustness.write_figure(out, histograms, result["monte_carlo"])
        if ssp:
            with out.staged(ssp) as path:
                shutil.copyfile(written, path)
    if args.json:
        synthesis_data = {k: v for k, v in asdict(synthesis).items()
                          if k not in ("open_loop", "closed_loop")}
        _common.print_json({**result, "synthesis": synthesis_data,
                            "table": {k: asdict(v) for k, v in result["table"].items()},
                            "web": web_values, "controller": controller})
    else:
        _print(result, synthesis)
    return 0


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="sim1", choices=list(params.PRESETS),
                        help="the web's parameter set (default: sim1)")
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="NAME=VALUE", help="set a web parameter (repeatable)")
    parser.add_argument("--travel", type=quantity_type("m", "--travel"), default=cl.TRAVEL,
                        help="line travel limit either way, m or with a unit (default 3mm)")
    parser.add_argument("--rate", type=quantity_type("m/s", "--rate"), default=cl.RATE_LIMIT,
                        help="line rate limit, m/s or with a unit (default 500mm/s)")
    parser.add_argument("--step", type=quantity_type("s", "--step"), default=cl.SAMPLE_PERIOD,
                        help="communication step, s or with a unit (default 0.5ms)")
    parser.add_argument("--sample-period", type=quantity_type("s", "--sample-period"),
                        help="controller sample period: a multiple of --step (default: --step)")
    parser.add_argument("--stop-time", type=quantity_type("s", "--stop-time"), default=0.2,
                        help="horizon, s or with a unit (default 200ms)")
    parser.add_argument("--ssp", type=output_path, metavar="PATH",
                        help="also write the loop as an SSP (for `slingctl closedloop --run`, "
                             "libcosim)")
    parser.add_argument("--figure", type=output_path, metavar="PNG",
                        help="write the design (loop Bode or pole map) and the co-simulations")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    add_overwrite_option(parser)
    _robustness.add_options(parser)


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "synth", help=COMMANDS["synth"],
        description="Synthesise a controller for the tension-line loop on the linearised "
        "arrest regime (python-control), realise it as the controller FMU's gains, and verify "
        "it: the web and the controller written as an SSP and co-simulated in slingctl's "
        "master, open loop, closed loop and closed loop without the line's limits, linear "
        "prediction against achieved. --monte-carlo N repeats the closed loop over the web's "
        "parameter tolerances.",
        epilog="examples:\n  slingctl synth pidtune --crossover 300 --phase-margin 60\n"
               "  slingctl synth place --poles zeta=0.7,wn=300 --figure place.png\n"
               "  slingctl synth lqr --max-y 1.75mm --monte-carlo 50 --workers 2",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    methods = parser.add_subparsers(dest="method", metavar="METHOD", required=True)
    for name, (short, long) in METHODS.items():
        method = methods.add_parser(name, help=short, description=long)
        if name == "pidtune":
            method.add_argument("--crossover", type=quantity_type("1/s", "--crossover"),
                                required=True, metavar="FREQUENCY",
                                help="gain crossover frequency, rad/s or with a unit, e.g. "
                                     "300rad/s (below pi/Ts)")
            method.add_argument("--phase-margin", type=quantity_type("deg", "--phase-margin"),
                                default=60.0, metavar="ANGLE",
                                help="phase margin at the crossover, deg or with a unit, e.g. "
                                     "1rad (default 60deg)")
            method.add_argument("--form", choices=("pd", "pid", "pi"), default="pd",
                                help="pd (ti = 0), pid (ti = 4 td) or pi (td = 0); default pd")
            method.add_argument("--tf", type=quantity_type("s", "--tf"), metavar="SECONDS",
                                help="derivative filter time constant (default: the sample "
                                     "period)")
        elif name == "place":
            method.add_argument("--poles", required=True, type=_poles, metavar="SPEC",
                                help="the closed-loop pole pair: zeta=Z,wn=W (wn in rad/s) "
                                     "or two poles in rad/s, e.g. -200+200j,-200-200j "
                                     "(write --poles=... when the first starts with -)")
        else:
            method.add_argument("--max-y", type=quantity_type("m", "--max-y"),
                                default=1.75e-3, metavar="LENGTH",
                                help="Bryson's largest acceptable height (default 1.75mm, one "
                                     "body length)")
            method.add_argument("--max-vy", type=quantity_type("m/s", "--max-vy"),
                                metavar="SPEED",
                                help="Bryson's largest acceptable speed, m/s or with a unit, "
                                     "e.g. 500mm/s (default: the launch's speed at the rest "
                                     "point)")
            method.add_argument("--max-line", type=quantity_type("m", "--max-line"),
                                metavar="LENGTH",
                                help="Bryson's largest acceptable line change (default: the "
                                     "travel)")
        _add_common(method)
        method.set_defaults(run=run)
