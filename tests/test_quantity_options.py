"""Every option that takes a quantity accepts a unit (README "Every option that takes a quantity
accepts a unit"): found programmatically in every command's and every analysis's parser, an
option holding a real number is a `slingctl.units.quantity_type`, and one whose help names a
unit is one too, or one of the compound options whose values are parsed with units (tested
here as well)."""

from __future__ import annotations

import argparse
import re

import pytest

from slingctl.analysis import ANALYSES
from slingctl.analysis.script import parser_for
from slingctl.cli import build_parser
from slingctl.frequency import parse_controller

#: A value with a unit for each declared unit, and what it is in that unit.
EXAMPLES = {"s": ("200ms", 0.2), "m": ("3mm", 3e-3), "m/s": ("500mm/s", 0.5),
            "N": ("0.2mN", 2e-4), "1": ("10%", 0.1), "1/s": ("1.5krad/s", 1500.0),
            "deg": ("0.5rad", 28.64788975654116)}
#: Help text that names a unit: "in s", ", m (", "(N)", "m/s", "as a fraction", "in %".
NAMES_A_UNIT = re.compile(r"\bin (s|m|m/s|N|Pa|%)\b|, (s|m|m/s|N)\b[ (:]|\((s|m|N)\)|"
                          r"\bm/s\b|\bfraction\b")
#: Options holding NAME=VALUE terms or ranges, each value parsed with its unit.
COMPOUND = {"--set", "--controller-set", "--controller", "--final-value", "--vary", "--grid",
            "--lhs", "--sobol", "--log-multiples", "--require"}


def parsers() -> dict[str, argparse.ArgumentParser]:
    """Every command's parser (subcommands' too) and every analysis's, by name."""
    found = {}
    todo = [("slingctl", build_parser())]
    while todo:
        name, parser = todo.pop()
        found[name] = parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                todo += [(f"{name} {sub}", p) for sub, p in action.choices.items()]
    found.update({f"slingctl analysis {a}": parser_for(a, a) for a in ANALYSES})
    return found


def options():
    return [(name, action) for name, parser in parsers().items() for action in parser._actions
            if action.option_strings]


def test_the_parsers_are_all_found():
    names = set(parsers())
    assert {"slingctl closedloop", "slingctl sobol", "slingctl bode", "slingctl fmu export",
            "slingctl synth pidtune", "slingctl synth lqr",
            "slingctl analysis fit"} <= names and len(names) > 20


def test_no_option_takes_a_bare_real_number():
    bare = [f"{name} {action.option_strings[-1]}" for name, action in options()
            if action.type is float]
    assert bare == []


def test_an_option_whose_help_names_a_unit_takes_units():
    plain = [f"{name} {action.option_strings[-1]}: {action.help}" for name, action in options()
             if action.help and NAMES_A_UNIT.search(action.help)
             and not hasattr(action.type, "unit") and action.option_strings[-1] not in COMPOUND]
    assert plain == []


def test_every_quantity_option_converts_a_value_with_a_unit():
    quantities = [(name, action) for name, action in options() if hasattr(action.type, "unit")]
    assert len(quantities) >= 20
    for name, action in quantities:
        if action.type.unit is None:  # its unit is the driven input's: tested below
            continue
        text, expected = EXAMPLES[action.type.unit]
        assert action.type(text) == pytest.approx(expected, rel=1e-12), (name, action.dest)
        with pytest.raises(argparse.ArgumentTypeError, match="kg"):  # one line naming it
            action.type("1 kg")


@pytest.mark.parametrize("argv, dest, expected", [
    (["closedloop", "--travel", "3mm", "--rate", "500mm/s", "--step", "0.5ms",
      "--sample-period", "1ms", "--stop-time", "150ms", "--target", "10%"],
     ("travel", "rate", "step", "sample_period", "stop_time", "target"),
     (3e-3, 0.5, 5e-4, 1e-3, 0.15, 0.1)),
    (["synth", "pidtune", "--crossover", "0.3krad/s", "--phase-margin", "1rad", "--rate",
      "500mm/s", "--step", "0.5ms", "--tf", "0.25ms"],
     ("crossover", "phase_margin", "rate", "step", "tf"),
     (300.0, 57.29577951308232, 0.5, 5e-4, 2.5e-4)),
    (["synth", "lqr", "--max-y", "1.75mm", "--max-vy", "500mm/s", "--max-line", "2mm"],
     ("max_y", "max_vy", "max_line"), (1.75e-3, 0.5, 2e-3)),
    (["sobol", "--stop-time", "100ms"], ("stop_time",), (0.1,)),
    (["bode", "--preload", "0.2mN"], ("preload",), (2e-4,)),
    (["rlocus", "--vary", "web.dragScale=0.5:2", "--zeta", "50%", "--zeta", "0.7"], ("zeta",),
     ([0.5, 0.7],)),
], ids=lambda v: v[0] if isinstance(v, list) else None)
def test_the_command_line_reads_the_units(argv, dest, expected):
    args = build_parser(argv).parse_args(argv)
    for name, value in zip(dest, expected):
        assert getattr(args, name) == pytest.approx(value, rel=1e-12), name


def test_the_analysis_options_read_the_units():
    args = parser_for("fit", "fit").parse_args(["--noise", "0.1mm"])
    assert args.noise == pytest.approx(1e-4, rel=1e-12)


def test_controller_terms_take_units():
    gains, _ = parse_controller("kp=50%,ki=2 1/s,kd=5ms,tf=0.5ms")
    assert gains == pytest.approx({"kp": 0.5, "ki": 2.0, "kd": 5e-3, "tf": 5e-4}, rel=1e-12)


def test_synth_pole_terms_take_units():
    args = build_parser(["synth"]).parse_args(["synth", "place", "--poles",
                                                "zeta=70%,wn=0.3krad/s"])
    kind, zeta, wn = args.poles
    assert kind == "zeta-wn" and (zeta, wn) == pytest.approx((0.7, 300.0), rel=1e-12)
    with pytest.raises(SystemExit):   # a usage error, one line
        build_parser(["synth"]).parse_args(["synth", "place", "--poles", "zeta=0.7,wn=3kg"])


def test_a_sine_amplitude_takes_the_unit_of_the_input_it_drives(fmu_paths):
    from slingctl.commands.bode import _amplitudes
    from slingctl.errors import SlingctlError
    args = build_parser(["bode"]).parse_args(["bode", "--sine", "0.1mN", "--sine", "2e-4"])
    assert _amplitudes(args, fmu_paths[2], ("input.force.y",)) == {
        "input.force.y": pytest.approx([1e-4, 2e-4], rel=1e-12)}
    with pytest.raises(SlingctlError, match="input.tensionRestLengthChange is in m: unit 'mN'"):
        _amplitudes(args, fmu_paths[2], ("input.force.y", "input.tensionRestLengthChange"))
