"""`slingctl structure`: each regime's model: which modes each input reaches and each output
sees, the minimal realisation and zeros of each pair, unit-step responses, and each snapshot's
linear model run beside the nonlinear launch."""

from __future__ import annotations

import argparse
import math

from ..fileio import check_figure_path, output_path
from ..outputs import Outputs, add_overwrite_option
from ..units import quantity_type
from . import COMMANDS, _common, _points

DEFAULT_INPUTS = ("input.force.x", "input.force.y", "input.tensionRestLengthChange")
DEFAULT_OUTPUTS = ("position.x", "position.y")
DEFAULT_HORIZON = 0.1


def run(args: argparse.Namespace) -> int:
    with Outputs("slingctl structure", args.overwrite) as out:
        return _run(args, out)


def _run(args: argparse.Namespace, out: Outputs) -> int:
    from ..errors import SlingctlError
    from ..iomodel import check_names
    from ..progress import advance, for_command
    if args.plot is not None:  # before any work
        out.claim(check_figure_path(args.plot), "figure")
    if not (math.isfinite(args.horizon) and args.horizon > 0.0):
        raise SlingctlError(f"--horizon is a time > 0 s, not {args.horizon:g}")
    inputs, outputs = check_names(_points.named_fmu(args), args.inputs or DEFAULT_INPUTS,
                                  args.outputs or DEFAULT_OUTPUTS)
    progress = for_command("structure", quiet=args.json)
    progress("loading python-control")
    from ..linearise import SNAPSHOT, linearise
    from ..structure import launch_predictions, modes, pair_structure, step_response
    progress(f"launching preset {args.preset}")
    sim, trajectory = _common.launch(args)
    progress("linearising at the launch's operating points")
    launch_points = linearise(trajectory.parameters, trajectory, fmu=sim.fmu)
    points = _points.operating_points(args, sim, trajectory, progress, launch_points)
    models = _points.models_at(points, sim.fmu, inputs, outputs)
    report = []
    with progress.bar(len(models), "structure per point", unit="point") as bar:
        for model, _ in models:
            report.append((model, modes(model), [pair_structure(model, i, o)
                                                 for i in inputs for o in outputs]))
            advance(bar)
    chosen = {name for name, _, _ in points}
    predictions = launch_predictions([p for p in launch_points if p.name in chosen],
                                     trajectory)
    if args.plot is not None:
        progress(f"drawing {args.plot}")
        from ..controlfigures import save
        from ..loopfigures import responses_figure
        steps = []
        for model, _, pairs in report:   # one per point: normalised, the pairs share poles
            settling = sorted((p for p in pairs if p.step), key=lambda p: (
                p.input != "input.tensionRestLengthChange", p.output != "position.y"))
            if model.kind == SNAPSHOT or not settling:
                continue
            p = settling[0]
            t, y = step_response(p.minimal, args.horizon)
            final = p.step["SteadyStateValue"]
            steps.append((f"{model.name}: {p.input.removeprefix('input.')} -> {p.output}",
                          t, y / final, f"final value {final:.4g} {_unit(p.input, p.output)}"))
        save(responses_figure(trajectory, predictions, steps), args.plot, outputs=out)
        out.commit()
    if args.json:
        _common.print_json({
            "units": {"poles": "1/s", "wn": "rad/s", "zeta": "1", "controllability": "1",
                      "observability": "1", "zeros": "1/s", "A": "SI (1/s, 1/s^2)",
                      "B": "SI per input unit", "C": "SI", "start": "s", "end": "s",
                      "position_y": "m", "launch_y": "m", "max_difference": "m",
                      "peak_linear": "m", "peak_launch": "m", "time": "s",
                      "step_info": "python-control's step_info: s, output units per input "
                                   "unit, Overshoot and Undershoot in %"},
            "points": [{"name": m.name, "kind": m.kind, "regime": m.regime, "note": m.note,
                        "state": m.state.tolist(), "modes": [s.to_dict() for s in ms],
                        "pairs": [p.to_dict() for p in pairs]} for m, ms, pairs in report],
            "launch_predictions": [p.to_dict(curves=args.curves) for p in predictions],
            "parameters": trajectory.parameters})
        return 0
    _print(report, predictions)
    if args.plot is not None:
        print(f"\nwrote {args.plot}")
    return 0


def _unit(input_name: str, output_name: str) -> str:
    """The unit of a pair's gain: output per input (m/N, m/m), "SI" for other outputs."""
    per = "m" if input_name == "input.tensionRestLengthChange" else "N"
    return f"m/{per}" if output_name.startswith("position.") else f"SI/{per}"


def _zeros(values) -> str:
    return ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" if z.imag else f"{z.real:.4g}"
                     for z in values if z.imag >= 0) or "none"


def _print(report, predictions) -> None:
    for model, modes, pairs in report:
        print(f"\n{model.name} ({model.kind}; {model.regime})")
        names = list(model.inputs) + list(model.outputs)
        w = max(len(n) for n in names)
        print(f"  {'mode':32s} " + " ".join(f"{n.removeprefix('input.'):>{min(w, 26)}s}"
                                            for n in names))
        for s in modes:
            cells = [("reached" if s.controllable(n) else "NOT reached") for n in model.inputs]
            cells += [("seen" if s.observable(n) else "NOT seen") for n in model.outputs]
            print(f"  {s.name():32s} " + " ".join(f"{c:>{min(w, 26)}s}" for c in cells))
        for p in pairs:
            minimal = p.minimal
            kept = f"states {', '.join(minimal.states)}" if minimal.states else "a projection"
            removed = f"; left out: {_zeros(minimal.removed)} s^-1" if minimal.removed else ""
            step = (f"; unit step: rise {p.step['RiseTime'] * 1e3:.3g} ms, settling "
                    f"{p.step['SettlingTime'] * 1e3:.3g} ms, overshoot "
                    f"{p.step['Overshoot']:.3g} %" if p.step else "")
            pair = f"  {p.input.removeprefix('input.')} -> {p.output}"
            if not minimal.order:
                print(f"{pair}: the input does not act on the output here")
                continue
            print(f"{pair}: minimal order {minimal.order} ({kept}){removed}; transmission "
                  f"zeros {_zeros(p.transmission_zeros)}; invariant zeros "
                  f"{_zeros(p.invariant_zeros)}{step}")
    if predictions:
        print("\neach snapshot's linear model from the launch's state there (initial-condition "
              "response), against the nonlinear launch:")
        for p in predictions:
            d = p.to_dict()
            print(f"  {p.point:24s} {d['start'] * 1e3:6.2f} .. {d['end'] * 1e3:6.2f} ms: largest "
                  f"difference {d['max_difference'] * 1e3:.3g} mm; highest y {d['peak_linear'] * 1e3:.4g} mm "
                  f"(launch {d['peak_launch'] * 1e3:.4g} mm)")


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "structure", help=COMMANDS["structure"],
        description="Per operating point: each mode (pole pair) and whether each input "
        "reaches it and each output sees it (PBH tests); per input/output pair the minimal "
        "realisation every loop number is taken on (which states it keeps, which poles it "
        "leaves out), its transmission zeros and the whole model's invariant zeros, and the "
        "unit-step response's rise, settling and overshoot (python-control's step_info); "
        "each snapshot's linear model run from the launch's state there beside the nonlinear "
        "launch.",
        epilog="examples:\n  slingctl structure --point 'above rest' --output position.y\n"
               "  slingctl structure --preload 0.2mN --json\n"
               "  slingctl structure --point release --point 'above rest' --point "
               "'arrest, radial 2 slack' --preload 0.2mN --output position.y "
               "--plot docs/structure.png",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    _points.add_point_options(parser)
    parser.add_argument("--input", dest="inputs", action="append", default=[], metavar="NAME",
                        help="an input (repeatable; default all three)")
    parser.add_argument("--output", dest="outputs", action="append", default=[],
                        metavar="NAME", help="an output (repeatable; default position.x, "
                                             "position.y)")
    parser.add_argument("--horizon", type=quantity_type("s", "--horizon"),
                        default=DEFAULT_HORIZON,
                        help=f"length of the step responses drawn, s or with a unit "
                             f"(default {DEFAULT_HORIZON:g})")
    parser.add_argument("--curves", action="store_true",
                        help="with --json, also the launch predictions' samples")
    parser.add_argument("--plot", type=output_path, metavar="FILE",
                        help="write the linear responses beside the launch (.png, .svg, .pdf)")
    add_overwrite_option(parser)
    parser.set_defaults(run=run)
