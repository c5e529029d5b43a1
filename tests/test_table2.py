"""Tests of slingctl.table2 and `slingctl table2`: the paper's Table 2 reproduced.

Printed values are checked to half a unit of their last printed digit; relative errors against
the paper to the stated fraction.
"""

import json
import math

import numpy as np
import pytest

from slingctl import Simulator, SlingctlError, cli
from slingctl.fielddata import default_field_data_path, load_field_data
from slingctl.table2 import (EXPLANATIONS, MATCH_TOLERANCE, PAPER_TABLE2, ROWS,
                             compute_table2, format_markdown, simulation_final_value, table2_from)
from slingctl.trajectory import Trajectory

FIELD = default_field_data_path()


def assert_printed(value, printed):
    """``value`` rounds to the printed number (half a unit of its last digit)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    assert abs(value - float(printed)) <= 0.5 * 10.0**-decimals + 1e-12, (value, printed)


@pytest.fixture(scope="module")
def table(fmu_paths):
    with Simulator(fmu_paths[2]) as sim:
        return compute_table2(sim, load_field_data(FIELD))


def cell(table, column, row):
    return next(r for r in table.rows if r.key == row).cells[column]


# MODEL.md section 5: the field record, on-sample (main) and interpolated (in brackets)
@pytest.mark.parametrize("row, on_sample, interpolated", [
    ("rise_time", "9.46", "9.84"),
    ("peak", "14.58", "14.587"),
    ("peak_time", "20.81", "20.52"),
    ("overshoot", "17.93", None),
    ("settling_time_paper", "37.84", "37.85"),
    ("settling_time_absolute", "23.65", None),
])
def test_field_column_is_model_md(table, row, on_sample, interpolated):
    c = cell(table, "field", row)
    assert_printed(c.value, on_sample)
    if interpolated is not None:
        assert_printed(c.alternative, interpolated)


@pytest.mark.parametrize("row", ["rise_time", "peak", "peak_time", "overshoot"])
def test_simulation_2_matches_the_paper_within_2_percent(table, row):
    c = cell(table, "sim2", row)
    assert c.paper == PAPER_TABLE2["sim2"][row]
    assert abs(c.value - c.paper) <= 0.02 * c.paper
    assert c.relative_error == pytest.approx((c.value - c.paper) / c.paper, rel=1e-12)
    assert c.matches and c.note == ""


def test_simulation_columns_are_model_md_section_6(table):
    # Sim 1: peak 15.07 mm, peak time 21.67 ms (the reference under Octave), overshoot ~25 %
    assert_printed(cell(table, "sim1", "peak").value, "15.07")
    assert_printed(cell(table, "sim1", "peak_time").value, "21.67")
    assert cell(table, "sim1", "overshoot").value == pytest.approx(25.0, abs=0.5)
    # Sim 2 with y(95 ms): overshoot 23.93 %; with the true final value y_eq = 0, 23.41 %
    assert_printed(cell(table, "sim2", "overshoot").value, "23.93")
    assert_printed(cell(table, "sim2", "overshoot").alternative, "23.41")
    # the peak does not depend on the final value
    for column in ("sim1", "sim2"):
        c = cell(table, column, "peak")
        assert c.alternative == pytest.approx(c.value, rel=1e-12)


def test_every_miss_is_explained_and_no_match_is(table):
    for row in table.rows:
        for column, c in row.cells.items():
            assert (c.note != "") == (not c.matches), (column, row.key, c)
            assert c.note == EXPLANATIONS.get((column, row.key), "")
    assert "21.67 ms under Octave" in cell(table, "sim1", "peak_time").note
    assert "match neither settling definition" in cell(table, "sim2", "settling_time_paper").note


def test_final_values_as_documented(table):
    field, sim1, sim2 = table.columns
    assert field.final_value == pytest.approx(12.362466e-3, abs=1e-9)  # last frame
    assert sim1.alternative_final_value == pytest.approx(0.012, abs=1e-15)  # rest point
    assert sim2.final_value == pytest.approx(11.949e-3, abs=1e-6)  # y(95 ms) - y0


def test_simulation_final_value_reads_95_ms_after_release():
    t = np.linspace(0.0, 0.2, 2001)
    y = -0.012 + t
    tr = Trajectory(time=t, values={"position.y": y}, release_time=0.01)
    assert simulation_final_value(tr) == pytest.approx(-0.012 + 0.105, abs=1e-15)
    short = Trajectory(time=t[:500], values={"position.y": y[:500]})
    with pytest.raises(SlingctlError, match="95 ms"):
        simulation_final_value(short)
    with pytest.raises(SlingctlError, match="sim2"):
        table2_from(load_field_data(FIELD), {"sim1": tr})


def test_markdown_has_every_row_and_note(table):
    text = format_markdown(table)
    lines = [line for line in text.splitlines() if line.startswith("|")]
    assert len(lines) == 2 + len(ROWS)
    assert all(line.count("|") == 14 for line in lines)  # quantity + 3 x 4 cells
    assert "1. The paper's 20.25 ms" in text


def test_cli_prints_three_columns_with_relative_errors(fmu_paths, capsys):
    assert cli.main(["table2"]) == 0
    out = capsys.readouterr().out
    header = next(line for line in out.splitlines() if line.startswith("Quantity"))
    assert header.split() == ["Quantity", "Field", "paper", "error", "(interp.)", "Sim", "1",
                              "paper", "error", "(y_eq=0)", "Sim", "2", "paper", "error",
                              "(y_eq=0)"]
    peak = next(line for line in out.splitlines() if line.startswith("Peak (mm)")).split()
    # value, paper, error, alternative for each column after the 2-word label
    assert peak[2:] == ["14.58", "14.58", "+0.0%", "(14.59)", "15.07", "15.07", "+0.0%",
                        "(15.07)", "14.81", "14.81", "+0.0%", "(14.81)"]
    overshoot = next(line for line in out.splitlines() if line.startswith("Overshoot"))
    assert overshoot.split()[6:10] == ["25.30", "[2]", "30.50", "-17.0%"]
    assert "[1] The paper's 20.25 ms" in out


def test_cli_json(fmu_paths, table, capsys):
    assert cli.main(["table2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [c["key"] for c in data["columns"]] == ["field", "sim1", "sim2"]
    assert data["match_tolerance"] == MATCH_TOLERANCE
    for row, expected in zip(data["rows"], table.rows):
        for column, c in row["cells"].items():
            want = expected.cells[column]
            assert c["value"] == pytest.approx(want.value, rel=1e-12)
            assert c["relative_error"] == pytest.approx(want.relative_error, rel=1e-9, abs=1e-15)
            assert c["matches"] == want.matches
    assert math.isclose(data["rows"][1]["cells"]["sim2"]["paper"], 14.81)


def test_cli_missing_field_file_is_one_line_exit_2(tmp_path, capsys):
    assert cli.main(["table2", "--field", str(tmp_path / "none.csv")]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "field data file not found" in lines[0]
