"""Requirements and fractions read from text (slingctl/requirements.py): a unitless fraction
above 1 (``overshoot<10``: 1000 %) is refused in one line asking for ``%`` by the parser and by
every command that takes one (issue 23 item 3); a fraction and its percent read the same."""

import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from slingctl.cli import main
from slingctl.errors import SlingctlError
from slingctl.requirements import parse_fraction, parse_requirement

FRACTION_METRICS = ("overshoot", "undershoot")
OPS = ("<", "<=", ">", ">=")
ABOVE_ONE = st.floats(1.0, 1e6, exclude_min=True).map(lambda v: f"{v:.6g}").filter(
    lambda text: float(text) > 1.0)


@given(metric=st.sampled_from(FRACTION_METRICS), op=st.sampled_from(OPS), number=ABOVE_ONE)
def test_a_unitless_fraction_limit_above_one_is_refused_asking_for_percent(metric, op, number):
    with pytest.raises(SlingctlError) as caught:
        parse_requirement(f"{metric}{op}{number}")
    message = str(caught.value)
    assert "\n" not in message and "ambiguous" in message
    assert f"{metric}{op}{number}%" in message  # the spelling that was almost surely meant


@given(metric=st.sampled_from(FRACTION_METRICS), op=st.sampled_from(OPS),
       fraction=st.floats(0.0, 1.0))
def test_a_fraction_and_its_percent_are_one_limit(metric, op, fraction):
    plain = parse_requirement(f"{metric}{op}{fraction!r}")
    percent = parse_requirement(f"{metric}{op}{fraction * 100!r}%")
    assert plain.limit == fraction
    assert percent.limit == pytest.approx(fraction, rel=1e-12, abs=1e-15)
    assert (plain.column, plain.op) == (percent.column, percent.op) == (metric, op)


@given(number=ABOVE_ONE)
def test_parse_fraction_refuses_a_plain_number_above_one(number):
    with pytest.raises(SlingctlError, match=re.escape(f"write {number}%")):
        parse_fraction(number, "--margin")
    assert parse_fraction(f"{number}%", "--margin") == pytest.approx(float(number) / 100)


def test_times_and_lengths_keep_their_units():
    """Only fractions are ambiguous without a unit: a time needs its unit anyway."""
    assert parse_requirement("rise<10ms").limit == pytest.approx(0.010)
    with pytest.raises(SlingctlError, match="not a unit of rise"):
        parse_requirement("rise<10")


@pytest.mark.parametrize("argv, asks", [
    (["design", "--require", "overshoot<10", "--vary", "web.dragScale"], "overshoot<10%"),
    (["design", "--require", "undershoot<=25", "--vary", "web.dragScale"], "undershoot<=25%"),
    (["report", "--require", "overshoot<10"], "overshoot<10%"),
    (["design", "--require", "overshoot<10%", "--vary", "web.dragScale", "--margin", "5"],
     "write 5%"),
    (["closedloop", "--target", "10"], "write 10%"),
])
def test_every_command_taking_a_fraction_refuses_it_unitless_above_one(fmu_paths, capsys,
                                                                      tmp_path, monkeypatch,
                                                                      argv, asks):
    monkeypatch.chdir(tmp_path)  # a report would go to ./report
    try:
        status = main(argv + ([] if argv[0] == "closedloop" else ["--fmu", str(fmu_paths[2])]))
    except SystemExit as stop:  # an option's value refused by argparse
        status = stop.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert status == 2 and captured.out == "" and len(lines) == 1
    assert lines[0].startswith(f"slingctl {argv[0]}: error: ") and asks in lines[0]
    assert list(tmp_path.iterdir()) == []
