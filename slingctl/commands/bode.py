"""`slingctl bode`: frequency response per regime and input/output pair, loop margins."""

from __future__ import annotations

import argparse
import math

from ..errors import SlingctlError
from ..fileio import check_figure_path, output_path
from ..outputs import Outputs, add_overwrite_option
from ..units import later_quantity_type, quantity_type, to_declared_unit
from . import COMMANDS, _common

DEFAULT_INPUTS = ("input.force.x", "input.force.y", "input.tensionRestLengthChange")
DEFAULT_OUTPUTS = ("position.x", "position.y")
PRELOADED = "pre-loaded"


def _number(value: float, digits: int = 4) -> str:
    return "n/a" if math.isnan(value) else f"{value:.{digits}g}"


def _trim_inputs(args, sim) -> dict:
    from ..parameters import parse_assignment
    from ..trim import check_inputs
    return check_inputs(dict(parse_assignment(text, sim.fmu) for text in args.trim))


def _equilibria(args, sim, trajectory, inputs, outputs) -> list:
    """(model, values) of the pre-loaded and trim points asked for."""
    from ..iomodel import io_model_at
    found = []
    if args.preload is not None:
        from ..sinetest import preloaded_point
        values, state = preloaded_point(trajectory.parameters, args.preload, fmu=sim.fmu)
        found.append((PRELOADED, values, state))
    if args.trim:
        from ..trim import trim, trim_name
        held = _trim_inputs(args, sim)
        values, state = trim(trajectory.parameters, held, fmu=sim.fmu)
        found.append((trim_name(held), values, state))
    return [(io_model_at(state, values, fmu=sim.fmu, inputs=inputs, outputs=outputs, name=name),
             values) for name, values, state in found]


def _models(args, sim, trajectory, inputs, outputs, progress) -> list:
    """(model, values) per operating point, a switching point replaced by its sides."""
    from ..iomodel import io_models, one_sided_models
    from ..linearise import linearise
    progress("linearising at the launch's operating points")
    points = linearise(trajectory.parameters, trajectory, fmu=sim.fmu)
    models = [(m, trajectory.parameters) for m in io_models(
        points, trajectory.parameters, fmu=sim.fmu, inputs=inputs, outputs=outputs)]
    models += _equilibria(args, sim, trajectory, inputs, outputs)
    if args.points:
        known = [m.name for m, _ in models]
        unknown = [p for p in args.points if p not in known]
        if unknown:
            raise SlingctlError(f"unknown operating point {', '.join(unknown)} (this "
                                        f"launch has: {', '.join(known)})")
        models = [(m, v) for m, v in models if m.name in args.points]
    return [(side, values) for model, values in models
            for side in one_sided_models(model, values, fmu=sim.fmu)]


def _amplitudes(args, fmu, inputs) -> dict[str, list[float]]:
    """Each --sine amplitude in the unit of each input it drives (a force in N, the line in
    m): refused before any work if its unit does not convert, or it is not positive."""
    from ..modeldesc import variables
    declared = variables(fmu)
    amplitudes = {name: [to_declared_unit(number, unit, declared[name].unit, f"--sine for {name}")
                         for number, unit in args.sine] for name in inputs}
    bad = [number for number, _ in args.sine if not number > 0.0]
    if bad:
        raise SlingctlError(f"--sine takes positive numbers, not {bad[0]:g}")
    return amplitudes


def _sine_tests(args, sim, models, responses, amplitudes) -> list:
    """The nonlinear FMU driven at each equilibrium with each amplitude of --sine."""
    from ..sinetest import measure
    from ..linearise import EQUILIBRIUM
    tests = []
    for model, values in models:
        if model.kind != EQUILIBRIUM:
            continue
        for r in responses:
            if r.point != model.name or not r.peak_frequency > 0.0:
                continue
            omegas = args.sine_omegas or [r.peak_frequency]
            for amplitude in amplitudes[r.input]:
                tests += [{"point": model.name, "input": r.input, "output": r.output,
                           **p.to_dict()} for p in measure(values, model.state, r.input,
                                                           r.output, omegas, amplitude,
                                                           fmu=sim.fmu)]
    return tests


def run(args: argparse.Namespace) -> int:
    if args.curves and not args.json:
        raise SlingctlError("--curves adds every omega, magnitude and phase to the JSON: it "
                            "needs --json (or write the curves as a figure with --plot FILE)")
    with Outputs("slingctl bode", args.overwrite) as out:
        return _run(args, out)


def _run(args: argparse.Namespace, out: Outputs) -> int:
    from ..iomodel import check_names
    from ..locate import fmu_path
    from ..progress import advance, for_command
    if args.plot is not None:  # before any work
        out.claim(check_figure_path(args.plot), "figure")
    fmu = args.fmu or fmu_path(args.fmi_version)
    inputs, outputs = check_names(fmu, args.inputs or DEFAULT_INPUTS,  # before the launch
                                  args.outputs or DEFAULT_OUTPUTS)
    amplitudes = _amplitudes(args, fmu, inputs)
    progress = for_command("bode", quiet=args.json)
    progress("loading python-control")
    from ..frequency import (LOOP_INPUT, LOOP_OUTPUT, loop_margins, pair_response,
                             parse_controller)
    gains, controller = parse_controller(args.controller)
    if (args.sine or args.sine_omegas) and args.preload is None and not args.trim:
        raise SlingctlError("--sine drives the FMU at an equilibrium: give --trim NAME=VALUE "
                            "(or --preload N) for the point to drive")
    bad = [v for v in args.sine_omegas if not (math.isfinite(v) and v > 0.0)]
    if bad:
        raise SlingctlError(f"--sine-omega takes positive numbers, not {bad[0]:g}")
    progress(f"launching preset {args.preset}")
    sim, trajectory = _common.launch(args)
    models = _models(args, sim, trajectory, inputs, outputs, progress)
    pairs = [(m, i, o) for m, _ in models for i in m.inputs for o in m.outputs]
    responses = []
    with progress.bar(len(pairs), "frequency responses", unit="pair") as bar:
        for m, i, o in pairs:
            responses.append(pair_response(m, i, o))
            advance(bar)
    loop = LOOP_INPUT in models[0][0].inputs and LOOP_OUTPUT in models[0][0].outputs
    if loop:
        progress("loop margins per operating point")
    margins = [loop_margins(m, controller) for m, _ in models] if loop else []
    if args.sine:
        progress("sine tests on the nonlinear FMU")
    sine = _sine_tests(args, sim, models, responses, amplitudes) if args.sine else []
    if args.plot is not None:
        progress(f"drawing {args.plot}")
        from ..controlfigures import bode_figure, save
        save(bode_figure(responses, title=f"Frequency response ({args.preset})"), args.plot,
             outputs=out)
        out.commit()
    if args.json:
        _common.print_json({"points": [{"name": m.name, "kind": m.kind, "regime": m.regime,
                                        "state": m.state.tolist(), "note": m.note}
                                       for m, _ in models],
                            "responses": [r.to_dict(curves=args.curves) for r in responses],
                            "controller": gains, "loop": {"output": LOOP_OUTPUT,
                                                          "input": LOOP_INPUT, "feedback":
                                                          "u = -K(s) y"},
                            "margins": [m.to_dict() for m in margins],
                            "sine_tests": sine, "parameters": trajectory.parameters})
        return 0
    _print(models, responses, margins, sine, gains)
    if args.plot is not None:
        print(f"\nwrote {args.plot}")
    return 0


def _print(models, responses, margins, sine, gains) -> None:
    from ..frequency import BANDWIDTH_DROP_DB, LOOP_INPUT, LOOP_OUTPUT
    print("operating points (DC gain, bandwidth and margins describe a steady state: they hold "
          "at an equilibrium):")
    for m, _ in models:
        print(f"  {m.name}: {m.kind}" + (f"; {m.note}" if m.note else ""))
    w = max([24] + [len(m.name) for m, _ in models])
    print(f"\nfrequency response per operating point (SI units: m/N, m/m; omega in rad/s; "
          f"bandwidth at {BANDWIDTH_DROP_DB:g} dB)")
    print(f"{'point':{w}s} {'input -> output':42s} {'DC gain':>10s} {'peak':>10s} "
          f"{'at omega':>9s} {'Mr':>7s} {'bandwidth':>10s}  note")
    for r in responses:
        pair = f"{r.input.removeprefix('input.')} -> {r.output}"
        print(f"{r.point:{w}s} {pair:42s} {_number(r.dc_gain):>10s} {_number(r.peak_gain):>10s} "
              f"{_number(r.peak_frequency):>9s} {_number(r.resonance_ratio, 3):>7s} "
              f"{_number(r.bandwidth):>10s}  {r.note}")
    if margins:
        print(f"\nloop {LOOP_OUTPUT} -> {LOOP_INPUT}, u = -K(s) y with K: "
              f"{', '.join(f'{k}={v:g}' for k, v in gains.items())}")
        print(f"{'point':{w}s} {'gain margin':>12s} {'(dB)':>7s} {'phase margin':>13s} "
              f"{'w_gc':>8s} {'w_pc':>8s}  closed loop")
        for m in margins:
            note = f"; {m.note}" if m.note else ""
            print(f"{m.point:{w}s} {_number(m.gain_margin):>12s} {_number(m.gain_margin_db, 3):>7s} "
                  f"{_number(m.phase_margin, 3):>13s} {_number(m.gain_crossover):>8s} "
                  f"{_number(m.phase_crossover):>8s}  {m.stability.describe()}{note}")
    if sine:
        print("\nsine test: the nonlinear FMU driven at the equilibrium, against its linear model")
        print(f"{'point':{w}s} {'input -> output':42s} {'amplitude':>10s} {'omega':>8s} "
              f"{'gain':>10s} {'linear':>10s} {'phase':>8s} {'linear':>8s}  lines")
        for t in sine:
            pair = f"{t['input'].removeprefix('input.')} -> {t['output']}"
            print(f"{t['point']:{w}s} {pair:42s} {t['amplitude']:>10.3g} {t['omega']:>8.4g} "
                  f"{t['gain']:>10.4g} {t['model_gain']:>10.4g} {t['phase_deg']:>8.1f} "
                  f"{t['model_phase_deg']:>8.1f}  "
                  f"{'always taut' if t['always_taut'] else 'one went slack'}")


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "bode", help=COMMANDS["bode"],
        description="Bode data (magnitude, phase, resonance peak and frequency, -3 dB "
        "bandwidth) of each operating point's input/output model, and the gain and phase "
        "margins of the loop from position.y to input.tensionRestLengthChange closed with a "
        "PID controller u = -K(s) y. The launch's points are snapshots of a moving web (their "
        "DC gain, bandwidth and margins describe no steady state); the rest point is a "
        "switching point, reported as its one-sided models; --trim adds a true equilibrium "
        "and --sine drives the nonlinear FMU there.",
        epilog="examples:\n  slingctl bode --output position.y --input input.force.y\n"
               "  slingctl bode --controller kp=0.5,kd=5e-3,tf=5e-4 --preload 2e-4 --json\n"
               "  slingctl bode --point 'above rest' --point pre-loaded --preload 2e-4 "
               "--plot docs/bode.png\n"
               "  slingctl bode --trim input.force.y=0.2mN --point 'trim input.force.y=0.0002' "
               "--input input.force.y --output position.y --sine 2e-6 --sine 1e-4 --sine 3e-4",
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
    parser.add_argument("--trim", action="append", default=[], metavar="NAME=VALUE",
                        help="also the equilibrium with these inputs held constant "
                             "(repeatable, one point; units accepted), e.g. "
                             "input.force.y=0.2mN or input.tensionRestLengthChange=-1mm; "
                             "named 'trim NAME=VALUE'")
    parser.add_argument("--sine", action="append", default=[], metavar="AMPLITUDE",
                        type=later_quantity_type("--sine"),
                        help="drive the nonlinear FMU at the --trim/--preload equilibrium with "
                             "a sinusoid of this amplitude, in the input's unit (N for a "
                             "force, m for the line) or with a unit, e.g. 0.1mN (repeatable: "
                             "the gain per amplitude), at the linear peak frequency or "
                             "--sine-omega")
    parser.add_argument("--sine-omega", dest="sine_omegas", action="append", default=[],
                        type=quantity_type("1/s", "--sine-omega"), metavar="RAD_PER_S",
                        help="a frequency of the --sine test, in rad/s or with a unit, e.g. "
                             "1krad/s (repeatable)")
    parser.add_argument("--controller", default="kp=1", metavar="TERMS",
                        help="K(s) of the tension-line loop: kp=,ki=,kd=,tf= (kp in m/m, ki "
                             "in 1/s, kd in s, tf the derivative filter's time constant in s; "
                             "each with an optional unit, e.g. tf=0.5ms), comma-separated "
                             "(default kp=1)")
    parser.add_argument("--curves", action="store_true",
                        help="with --json, also every omega, magnitude and phase")
    parser.add_argument("--plot", type=output_path, metavar="FILE",
                        help="write the Bode plot (.png, .svg or .pdf)")
    add_overwrite_option(parser)
    parser.set_defaults(run=run)
