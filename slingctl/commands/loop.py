"""`slingctl loop`: loop analysis of the tension-line loop per operating point: margins, delay
and disk margins, Ms and Mt, Nyquist count, Evans gain root locus; Nyquist, Nichols,
sensitivity and root-locus figures."""

from __future__ import annotations

import argparse
import math

from ..errors import SlingctlError
from ..fileio import check_figure_path, output_path
from ..outputs import Outputs, add_overwrite_option
from . import COMMANDS, _common, _points

FIGURES = (("rlocus", "Evans gain root locus of k L"), ("nyquist", "Nyquist diagram of L"),
           ("nichols", "Nichols chart of L"),
           ("sensitivity", "|S| and |T| against frequency"))
DEFAULT_GAINS = "0.01:100:401"


def parse_gains(text: str):
    """``"LO:HI[:N]"`` -> N log-spaced gain multiples from LO to HI (both > 0)."""
    import numpy as np
    parts = text.split(":")
    try:
        low, high = float(parts[0]), float(parts[1])
        n = int(parts[2]) if len(parts) == 3 else 401
    except (ValueError, IndexError):
        raise SlingctlError(f"--gains takes LO:HI[:N] (e.g. {DEFAULT_GAINS}), not "
                            f"'{text}'") from None
    if len(parts) > 3 or not (0.0 < low < high and math.isfinite(high)) or n < 2:
        raise SlingctlError(f"--gains takes LO:HI[:N] with 0 < LO < HI and N >= 2 (e.g. "
                            f"{DEFAULT_GAINS}), not '{text}'")
    return np.logspace(math.log10(low), math.log10(high), n)


def run(args: argparse.Namespace) -> int:
    with Outputs("slingctl loop", args.overwrite) as out:
        return _run(args, out)


def _run(args: argparse.Namespace, out: Outputs) -> int:
    from ..progress import advance, for_command
    figures = {name: getattr(args, name) for name, _ in FIGURES
               if getattr(args, name) is not None}
    for path in figures.values():   # before any work
        out.claim(check_figure_path(path), "figure")
    gains = parse_gains(args.gains)
    progress = for_command("loop", quiet=args.json)
    progress("loading python-control")
    from ..frequency import LOOP_INPUT, SAMPLED_MEASURED, parse_controller
    from ..loopanalysis import UNITS, analyse_loop
    terms, controller = parse_controller(args.controller)
    progress(f"launching preset {args.preset}")
    sim, trajectory = _common.launch(args)
    points = _points.operating_points(args, sim, trajectory, progress)
    models = _points.models_at(points, sim.fmu, (LOOP_INPUT,), SAMPLED_MEASURED)
    analyses = []
    with progress.bar(len(models), "loop analyses", unit="point") as bar:
        for model, _ in models:
            analyses.append(analyse_loop(model, controller, gains))
            advance(bar)
    if figures and all(a.open for a in analyses):
        raise SlingctlError("the tension line is slack at every point chosen: no loop to draw "
                            "(choose an arrest point, --preload or --trim)")
    if figures:
        from .. import loopfigures
        from ..controlfigures import save
        for name, path in figures.items():
            progress(f"drawing {path}")
            draw = getattr(loopfigures, {"rlocus": "gain_locus_figure"}.get(
                name, f"{name}_figure"))
            save(draw(analyses, args.controller), path, outputs=out)
        out.commit()
    if args.json:
        _common.print_json({"controller": terms, "loop": {
            "output": "position.y", "input": LOOP_INPUT, "feedback": "u = -K y",
            "sampled": "ts" in terms, "measured": list(SAMPLED_MEASURED if "ts" in terms
                                                        else SAMPLED_MEASURED[:1])},
            "units": UNITS,
            "points": [{"name": m.name, "kind": m.kind, "regime": m.regime,
                        "state": m.state.tolist(), "note": m.note} for m, _ in models],
            "analyses": [a.to_dict(curves=args.curves) for a in analyses],
            "parameters": trajectory.parameters})
        return 0
    _print(models, analyses, terms)
    for path in figures.values():
        print(f"wrote {path}")
    return 0


def _n(value: float, digits: int = 4) -> str:
    return "n/a" if math.isnan(value) else f"{value:.{digits}g}"


def _print(models, analyses, terms) -> None:
    sampled = "ts" in terms
    print(f"loop position.y -> input.tensionRestLengthChange, u = -K y, K: "
          f"{', '.join(f'{k}={v:g}' for k, v in terms.items())}"
          + (" (sampled: zero-order hold, one sample of delay)" if sampled else ""))
    print("where each model holds: docs/linear-models.md (snapshots: no steady state; "
          "equilibria: --trim/--preload)")
    w = max([22] + [len(a.point) for a in analyses])
    print(f"\n{'point':{w}s} {'GM (dB)':>8s} {'PM (deg)':>8s} {'w_gc':>7s} {'delay (ms)':>10s} "
          f"{'disk a':>7s} {'DGM (dB)':>8s} {'DPM (deg)':>9s} {'Ms':>6s} {'Mt':>6s} "
          f"{'N':>2s} {'P':>2s} {'Z':>2s}  locus crosses at k")
    for a in analyses:
        if a.open:
            print(f"{a.point:{w}s} the tension line is slack here: the loop is open")
            continue
        m = a.margins
        crossings = ", ".join(f"{k:.4g}" for k in a.locus_crossings) or "never"
        print(f"{a.point:{w}s} {_n(m.gain_margin_db, 3):>8s} {_n(m.phase_margin, 3):>8s} "
              f"{_n(m.gain_crossover):>7s} {_n(a.delay_margin * 1e3):>10s} "
              f"{_n(a.disk_margin, 3):>7s} {_n(a.disk_gain_margin_db, 3):>8s} "
              f"{_n(a.disk_phase_margin, 3):>9s} {_n(a.ms, 3):>6s} {_n(a.mt, 3):>6s} "
              f"{a.encirclements:>2d} {a.open_loop_unstable:>2d} {a.closed_loop_unstable:>2d}"
              f"  {crossings}")
    print("\nunits: GM, DGM in dB; PM, DPM in degrees; w_gc in rad/s; delay margin PM/w_gc in "
          "ms; Ms = max|S|, Mt = max|T| (ratios); N clockwise encirclements of -1, P unstable "
          "poles of L, Z = N + P unstable closed-loop poles")
    print("\nclosed loop on the whole linear model (every state, the controller's too):")
    for a in analyses:
        print(f"  {a.point:{w}s} {a.margins.stability.describe()}"
              + (f"; {a.margins.note}" if a.margins.note else ""))


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "loop", help=COMMANDS["loop"],
        description="The loop from position.y to input.tensionRestLengthChange closed as "
        "u = -K y with any controller (continuous K(s), or the controller FMU's sampled PID "
        "with its zero-order hold and one sample of delay), at each operating point, on the "
        "minimal realisation of the plant (the x-mode, which the line cannot reach, left "
        "out): gain and phase margins, the delay margin PM/w_gc, python-control's disk "
        "margins, the peaks Ms of S = 1/(1+L) and Mt of T = L/(1+L), the Nyquist count, and "
        "the Evans root locus of k L over gain multiples k (slingctl rlocus is the parameter "
        "root locus). The launch's points are snapshots of a moving web; --trim and --preload "
        "add true equilibria (docs/linear-models.md).",
        epilog="examples:\n  slingctl loop --point 'above rest' --controller kp=1\n"
               "  slingctl loop --preload 0.2mN --point pre-loaded "
               "--controller kp=0.2,td=77.7ms,tf=0.5ms,ts=0.5ms --json\n"
               "  slingctl loop --point 'above rest' --controller kp=0.2,kd=1.554e-2,tf=5e-4 "
               "--rlocus docs/loop-rlocus.png --nyquist docs/loop-nyquist.png "
               "--nichols docs/loop-nichols.png --sensitivity docs/loop-sensitivity.png",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    _points.add_point_options(parser)
    parser.add_argument("--controller", default="kp=1", metavar="TERMS",
                        help="K, as for slingctl bode: kp=,ki=,kd=,tf= (continuous) or "
                             "kp=,ti=,td=,tf=,ts= (the controller FMU's sampled PID), "
                             "optional units (default kp=1)")
    parser.add_argument("--gains", default=DEFAULT_GAINS, metavar="LO:HI[:N]",
                        help=f"gain multiples k of the root locus, log-spaced (default "
                             f"{DEFAULT_GAINS})")
    for name, what in FIGURES:
        parser.add_argument(f"--{name}", type=output_path, metavar="FILE",
                            help=f"write the {what} (.png, .svg or .pdf)")
    parser.add_argument("--curves", action="store_true",
                        help="with --json, also L, S, T on the frequency grid and the locus")
    add_overwrite_option(parser)
    parser.set_defaults(run=run)
