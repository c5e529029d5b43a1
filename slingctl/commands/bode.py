"""`slingctl bode`: frequency response per regime and input/output pair, loop margins."""

from __future__ import annotations

import argparse
import math

from ..errors import SlingctlError
from ..fileio import check_figure_path
from ..units import quantity_type
from . import COMMANDS, _common

DEFAULT_INPUTS = ("input.force.x", "input.force.y", "input.tensionRestLengthChange")
DEFAULT_OUTPUTS = ("position.x", "position.y")
PRELOADED = "pre-loaded"


def _number(value: float, digits: int = 4) -> str:
    return "n/a" if math.isnan(value) else f"{value:.{digits}g}"


def _models(args, sim, trajectory, inputs, outputs, progress):
    from ..iomodel import io_model_at, io_models
    from ..linearise import linearise
    progress("linearising at the launch's operating points")
    points = linearise(trajectory.parameters, trajectory, fmu=sim.fmu)
    models = io_models(points, trajectory.parameters, fmu=sim.fmu, inputs=inputs,
                       outputs=outputs)
    if args.preload is not None:
        from ..sinetest import preloaded_point
        values, state = preloaded_point(trajectory.parameters, args.preload, fmu=sim.fmu)
        models.append(io_model_at(state, values, fmu=sim.fmu, inputs=inputs, outputs=outputs,
                                  name=PRELOADED))
    if args.points:
        known = [m.name for m in models]
        unknown = [p for p in args.points if p not in known]
        if unknown:
            raise SlingctlError(f"unknown operating point {', '.join(unknown)} (this "
                                        f"launch has: {', '.join(known)})")
        models = [m for m in models if m.name in args.points]
    return models


def run(args: argparse.Namespace) -> int:
    if args.plot is not None:
        check_figure_path(args.plot)
    from ..iomodel import check_names
    from ..locate import fmu_path
    inputs, outputs = check_names(args.fmu or fmu_path(args.fmi_version),
                                  args.inputs or DEFAULT_INPUTS, args.outputs or DEFAULT_OUTPUTS)
    from ..progress import advance, for_command
    progress = for_command("bode", quiet=args.json)
    progress("loading python-control")
    from ..frequency import (LOOP_INPUT, LOOP_OUTPUT, loop_margins, pair_response,
                             parse_controller)
    gains, controller = parse_controller(args.controller)
    progress(f"launching preset {args.preset}")
    sim, trajectory = _common.launch(args)
    models = _models(args, sim, trajectory, inputs, outputs, progress)
    pairs = [(m, i, o) for m in models for i in m.inputs for o in m.outputs]
    responses = []
    with progress.bar(len(pairs), "frequency responses", unit="pair") as bar:
        for m, i, o in pairs:
            responses.append(pair_response(m, i, o))
            advance(bar)
    loop = LOOP_INPUT in models[0].inputs and LOOP_OUTPUT in models[0].outputs
    if loop:
        progress("loop margins per operating point")
    margins = [loop_margins(m, controller) for m in models] if loop else []
    if args.plot is not None:
        progress(f"drawing {args.plot}")
        from ..controlfigures import bode_figure, save
        save(bode_figure(responses, title=f"Frequency response ({args.preset})"), args.plot)
    if args.json:
        _common.print_json({"responses": [r.to_dict(curves=args.curves) for r in responses],
                            "controller": gains, "loop": {"output": LOOP_OUTPUT,
                                                          "input": LOOP_INPUT, "feedback":
                                                          "u = -K(s) y"},
                            "margins": [m.to_dict() for m in margins],
                            "parameters": trajectory.parameters})
        return 0
    print("frequency response per operating point (SI units: m/N, m/m; omega in rad/s)")
    print(f"{'point':24s} {'input -> output':42s} {'DC gain':>10s} {'peak':>10s} "
          f"{'at omega':>9s} {'Mr':>7s} {'bandwidth':>10s}  note")
    for r in responses:
        pair = f"{r.input.removeprefix('input.')} -> {r.output}"
        print(f"{r.point:24s} {pair:42s} {_number(r.dc_gain):>10s} {_number(r.peak_gain):>10s} "
              f"{_number(r.peak_frequency):>9s} {_number(r.resonance_ratio, 3):>7s} "
              f"{_number(r.bandwidth):>10s}  {r.note}")
    if margins:
        print(f"\nloop {LOOP_OUTPUT} -> {LOOP_INPUT}, u = -K(s) y with K: "
              f"{', '.join(f'{k}={v:g}' for k, v in gains.items())}")
        print(f"{'point':24s} {'gain margin':>12s} {'(dB)':>7s} {'phase margin':>13s} "
              f"{'w_gc':>8s} {'w_pc':>8s}  stable  note")
        for m in margins:
            print(f"{m.point:24s} {_number(m.gain_margin):>12s} {_number(m.gain_margin_db, 3):>7s} "
                  f"{_number(m.phase_margin, 3):>13s} {_number(m.gain_crossover):>8s} "
                  f"{_number(m.phase_crossover):>8s}  {'yes' if m.stable else 'no':6s}  {m.note}")
    if args.plot is not None:
        print(f"\nwrote {args.plot}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "bode", help=COMMANDS["bode"],
        description="Bode data (magnitude, phase, resonance peak and frequency, -3 dB "
        "bandwidth) of each operating point's input/output model, and the gain and phase "
        "margins of the loop from position.y to input.tensionRestLengthChange closed with a "
        "PID controller u = -K(s) y.",
        epilog="examples:\n  slingctl bode --output position.y --input input.force.y\n"
               "  slingctl bode --controller kp=0.5,kd=5e-3,tf=5e-4 --preload 2e-4 --json\n"
               "  slingctl bode --point 'above rest' --point pre-loaded --preload 2e-4 "
               "--plot docs/bode.png",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    parser.add_argument("--input", dest="inputs", action="append", default=[], metavar="NAME",
                        help="an input (repeatable; default all three)")
    parser.add_argument("--output", dest="outputs", action="append", default=[],
                        metavar="NAME", help="an output (repeatable; default position.x, "
                                             "position.y)")
    parser.add_argument("--point", dest="points", action="append", default=[], metavar="NAME",
                        help="only this operating point (repeatable; default every one)")
    parser.add_argument("--preload", type=quantity_type("N", "--preload"), metavar="FORCE",
                        help="also the static equilibrium under this constant input.force.y, "
                             f"in N or with a unit (e.g. 0.2mN), named '{PRELOADED}': every "
                             "line taut")
    parser.add_argument("--controller", default="kp=1", metavar="TERMS",
                        help="K(s) of the tension-line loop: kp=,ki=,kd=,tf= (kp in m/m, ki "
                             "in 1/s, kd in s, tf the derivative filter's time constant in s; "
                             "each with an optional unit, e.g. tf=0.5ms), comma-separated "
                             "(default kp=1)")
    parser.add_argument("--curves", action="store_true",
                        help="with --json, also every omega, magnitude and phase")
    parser.add_argument("--plot", metavar="FILE",
                        help="write the Bode plot (.png, .svg or .pdf)")
    parser.set_defaults(run=run)
