"""`slingctl metrics`: every step-response metric of a launch, in both conventions."""

from __future__ import annotations

import argparse
import math

from ..metrics import both_conventions
from ..provenance import column_units
from ..validity import check_launch
from . import COMMANDS, _common


#: (field of StepMetrics, label as the report names it, unit label, factor from SI) in table
#: order. Every time is from the release and every displacement from the release position y(0),
#: for the model and the field record alike (the absolute initial and final values, whose
#: origins differ, are in --json).
ROWS = (("rise_time", "rise time 10-90 %", "ms", 1e3),
        ("rise_start_time", "10 % crossing", "ms", 1e3),
        ("rise_end_time", "90 % crossing", "ms", 1e3),
        ("peak", "peak y_max - y(0)", "mm", 1e3), ("peak_time", "peak time", "ms", 1e3),
        ("overshoot", "overshoot", "%", 1e2), ("undershoot", "undershoot", "%", 1e2),
        ("settling_time_relative", "settling time, 2 % band", "ms", 1e3),
        ("settling_time_absolute", "settling time, ±1 BL", "ms", 1e3),
        ("settling_time_paper", "settling time, paper's rule", "ms", 1e3),
        ("step", "final value y_eq - y(0)", "mm", 1e3))
ORIGIN = ("times in ms from the release (the field record's first frame); displacements in mm "
          "from the release position y(0)")

def _cell(metrics, name: str, factor: float) -> str:
    value = getattr(metrics, name)
    return "n/a" if math.isnan(value) else f"{value * factor:.4g}"


def _print_table(columns: dict) -> None:
    header = f"{'metric':34s}" + "".join(f"{name:>22s}" for name in columns)
    print(header)
    print("-" * len(header))
    for name, label, unit, factor in ROWS:
        print(f"{label + ' [' + unit + ']':34s}" + "".join(f"{_cell(m, name, factor):>22s}"
                                                           for m in columns.values()))
    print(ORIGIN)
    labels = {name: label for name, label, _, _ in ROWS}
    reasons: dict[tuple[str, str], list[str]] = {}  # each reason once, with its columns
    for column, m in columns.items():
        for field, text in m.reasons.items():
            reasons.setdefault((field, text), []).append(column)
    if reasons:
        print("\nn/a:")
        for (field, text), where in reasons.items():
            print(f"  {labels.get(field, field)} ({', '.join(where)}): {text}")


def run(args: argparse.Namespace) -> int:
    final = _common.final_value(args)
    field = _common.load_field(args.field) if args.field else None
    sim, reading = _common.read_launch(args, final_value=final)
    trajectory, band = reading.trajectory, reading.readout.absolute_band
    model = reading.conventions()
    validity = check_launch(trajectory, sim.variables, args.preset)
    model_json = {c: m.to_dict() for c, m in model.items()}
    result = {"final_value": args.final_value, "absolute_band": band,
              "output_interval": reading.output_interval,
              "validity": validity.to_dict(), "model": model_json,
              "parameters": trajectory.parameters,
              "units": {**column_units(next(iter(model_json.values())), sim.fmu),
                        "absolute_band": "m", "output_interval": "s",
                        **column_units(trajectory.parameters, sim.fmu)}}
    columns = {f"model {c}": m for c, m in model.items()}
    if field is not None:
        measured = both_conventions(field.t, field.y, absolute_band=band)
        result["field"] = {"source": str(field.source), "final_value": "last",
                           **{c: m.to_dict() for c, m in measured.items()}}
        columns.update({f"field {c}": m for c, m in measured.items()})
    if args.json:
        _common.print_json(result)
    else:
        _print_table(columns)
        if reading.output_interval < args.output_interval:
            print(f"read on a finer grid, {reading.output_interval * 1e3:.3g} ms: the rise, the "
                  "start or a swing of this launch spans too few samples of --output-interval")
        print("\nvalidity: " + ("inside what the formulation represents" if validity.valid
                                else f"NOT VALID: {validity.reason}. To do: {validity.advice}"))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "metrics", help=COMMANDS["metrics"],
        description="Run one launch and print its step-response metrics (MODEL.md section 5) "
        "on-sample (as MATLAB stepinfo and the paper's field column) and interpolated.",
        epilog="example: slingctl metrics --preset sim2 --field "
        "../shared/data/TCR71A_kinematics.csv --json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _common.add_launch_options(parser)
    _common.add_final_value_option(parser)
    _common.add_field_option(parser)
    parser.set_defaults(run=run)
