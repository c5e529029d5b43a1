"""`slingctl metrics`: every step-response metric of a launch, in both conventions."""

from __future__ import annotations

import argparse
import math

from ..metrics import CONVENTIONS, step_metrics
from ..validity import check_launch
from . import _common

#: (field of StepMetrics, unit label, factor from SI) in table order.
ROWS = (("rise_time", "ms", 1e3), ("rise_start_time", "ms", 1e3), ("rise_end_time", "ms", 1e3),
        ("peak", "mm", 1e3), ("peak_time", "ms", 1e3), ("overshoot", "%", 1e2),
        ("undershoot", "%", 1e2), ("settling_time_relative", "ms", 1e3),
        ("settling_time_absolute", "ms", 1e3), ("settling_time_paper", "ms", 1e3),
        ("initial_value", "mm", 1e3), ("final_value", "mm", 1e3), ("step", "mm", 1e3))

def _both_conventions(t, y, final, band, t0) -> dict:
    return {c: step_metrics(t, y, final_value=final, absolute_band=band, convention=c, t0=t0)
            for c in CONVENTIONS}


def _cell(metrics, name: str, factor: float) -> str:
    value = getattr(metrics, name)
    return "n/a" if math.isnan(value) else f"{value * factor:.4g}"


def _print_table(columns: dict) -> None:
    header = f"{'metric':28s}" + "".join(f"{name:>24s}" for name in columns)
    print(header)
    print("-" * len(header))
    for name, unit, factor in ROWS:
        label = f"{name} [{unit}]"
        print(f"{label:28s}" + "".join(f"{_cell(m, name, factor):>24s}"
                                       for m in columns.values()))
    reasons = [(column, field, text) for column, m in columns.items()
               for field, text in m.reasons.items()]
    if reasons:
        print("\nn/a:")
        for column, field, text in reasons:
            print(f"  {field} ({column}): {text}")


def run(args: argparse.Namespace) -> int:
    final = _common.final_value(args)
    field = _common.load_field(args.field) if args.field else None
    sim, trajectory = _common.launch(args)
    band = float(trajectory.parameters.get("spider.bodyLength",
                                           sim.variables["spider.bodyLength"].start))
    model = _both_conventions(trajectory.time, trajectory.y, final, band,
                              trajectory.release_time)
    validity = check_launch(trajectory, sim.variables)
    result = {"final_value": args.final_value, "absolute_band": band,
              "validity": validity.to_dict(),
              "model": {c: m.to_dict() for c, m in model.items()},
              "parameters": trajectory.parameters}
    columns = {f"model {c}": m for c, m in model.items()}
    if field is not None:
        measured = _both_conventions(field.t, field.y, None, band, None)
        result["field"] = {"source": str(field.source), "final_value": "last",
                           **{c: m.to_dict() for c, m in measured.items()}}
        columns.update({f"field {c}": m for c, m in measured.items()})
    if args.json:
        _common.print_json(result)
    else:
        _print_table(columns)
        print("\nvalidity: " + ("inside what the formulation represents" if validity.valid
                                else f"NOT VALID: {validity.reason}. To do: {validity.advice}"))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "metrics", help="step-response metrics of a launch (both conventions)",
        description="Run one launch and print its step-response metrics (MODEL.md section 5) "
        "on-sample (as MATLAB stepinfo and the paper's field column) and interpolated.",
        epilog="example: slingctl metrics --preset sim2 --field "
        "../shared/data/TCR71A_kinematics.csv --json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    _common.add_final_value_option(parser)
    _common.add_field_option(parser)
    parser.set_defaults(run=run)
