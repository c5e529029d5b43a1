"""`slingctl damping`: poles of the piecewise linearisation and equivalent second-order systems."""

from __future__ import annotations

import argparse
import math

from . import COMMANDS, _common


def _number(value: float, digits: int) -> str:
    return "n/a" if math.isnan(value) else f"{value:.{digits}g}"


def _mode_cell(mode) -> str:
    """wn and zeta per pole (as control.damp; one value for a complex pair), and a flag."""
    per_pole = mode.damp[:1] if mode.label != "real" else mode.damp
    wn = ", ".join(_number(w, 4) for w, _ in per_pole)
    zeta = ", ".join(_number(z, 3) for _, z in per_pole)
    flag = "" if mode.stability == "damped" else f" {mode.stability}"
    return f"{mode.label} wn {wn} zeta {zeta}{flag}"


def _print_points(points) -> None:
    from ..linearise import format_poles
    print("operating points (poles in s^-1; wn = |p| in rad/s and zeta = -Re p/|p| per pole, "
          "as control.damp):")
    for p in points:
        time = "" if math.isnan(p.time) else f" at {p.time * 1e3:.2f} ms"
        print(f"\n{p.name}{time}: {p.regime}; {p.kind}, {p.stability.describe()}")
        print(f"  state x {p.state[0] * 1e3:.4g} mm, vx {p.state[1]:.4g} m/s, "
              f"y {p.state[2] * 1e3:.4g} mm, vy {p.state[3]:.4g} m/s; "
              f"|A - A_fd| {p.fd_max_rel_error:.1e}")
        for axis in ("x", "y"):
            mode = p.mode(axis)
            print(f"  {axis}: {_mode_cell(mode):42s} poles {format_poles(mode)}")
        for note in p.notes:
            print(f"  note: {note}")


def _print_estimates(title: str, estimates, run_valid: bool = True) -> None:
    from ..equivalent import does_not_apply
    print(f"\n{title}:")
    print(f"  {'method':15s}{'zeta':>8s}{'wn [rad/s]':>12s}  note")
    for e in estimates:
        verdict = does_not_apply(e, run_valid)
        zeta, wn = ("n/a", "n/a") if verdict else (f"{e.zeta:.3f}", f"{e.wn:.1f}")
        print(f"  {e.method:15s}{zeta:>8s}{wn:>12s}  {verdict or e.note}")
    print("  when each applies:")
    for e in estimates:
        print(f"    {e.method}: {e.applies}")


def run(args: argparse.Namespace) -> int:
    final = _common.final_value(args)
    field = _common.load_field(args.field) if args.field else None
    sim, trajectory = _common.launch(args)
    from ..equivalent import equivalent_second_order, judged  # python-control: only here
    from ..iomodel import io_models
    from ..linearise import linearise
    from ..validity import check_launch
    valid = check_launch(trajectory, sim.variables).valid
    points = linearise(trajectory.parameters, trajectory, fmu=sim.fmu)
    models = io_models(points, trajectory.parameters, fmu=sim.fmu,
                       outputs=args.outputs or ("position.x", "position.y"))
    estimates = equivalent_second_order(trajectory, final_value=final, operating_points=points)
    field_estimates = (equivalent_second_order(field, final_value=None)
                       if field is not None else None)
    if args.json:
        result = {"operating_points": [{**p.to_dict(), "io": m.to_dict()}
                                       for p, m in zip(points, models)],
                  "equivalent": [judged(e, valid) for e in estimates],
                  "final_value": args.final_value, "parameters": trajectory.parameters}
        if field_estimates is not None:
            result["field"] = {"source": str(field.source),
                               "equivalent": [judged(e) for e in field_estimates]}
        _common.print_json(result)
        return 0
    _print_points(points)
    _print_estimates("equivalent second-order system of the launch", estimates, valid)
    if field_estimates is not None:
        _print_estimates(f"equivalent second-order system of {field.source.name}",
                         field_estimates)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "damping", help=COMMANDS["damping"],
        description="Linearise the web at the launch's operating points (release, mid-launch, "
        "just above and below the rest point, the equilibrium, and one point per further "
        "regime) and fit equivalent second-order systems to the launch (overshoot, "
        "logarithmic decrement, least squares, bilinear oscillator). Damping ratio and natural "
        "frequency are per pole, as control.damp gives them. Each point says whether it is a "
        "snapshot of the moving web, an equilibrium or a switching point. With --json each "
        "point carries its state matrix A, its modes and, under 'io', its input/output model: "
        "A, B, C, D from the FMU's directional derivatives (each checked against finite "
        "differences), B's and D's columns named by io.inputs, C's and D's rows by "
        "io.outputs, the states by io.states.",
        epilog="example: slingctl damping --preset consistent --json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    _common.add_final_value_option(parser)
    _common.add_field_option(parser)
    parser.add_argument("--output", dest="outputs", action="append", default=[],
                        metavar="NAME",
                        help="an output of the input/output models (rows of C and D) in the "
                             "JSON, repeatable (default: position.x and position.y)")
    parser.set_defaults(run=run)
