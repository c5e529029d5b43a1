"""The lessons' checked answers: the check helpers judge right, wrong and missing answers, and
each lesson, executed with a wrong value in every answer cell, reports every one as WRONG."""

import re
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

LESSONS_DIR = Path(__file__).resolve().parents[1] / "docs" / "lessons"
sys.path.insert(0, str(LESSONS_DIR))

from lesson_check import check, check_choice  # noqa: E402  (docs/lessons/lesson_check.py)

LESSONS = sorted(LESSONS_DIR.glob("[0-9][0-9]-*.md"))
WRONG_NUMBER = "-1.0"            # every numerical answer in the lessons is positive
WRONG_CHOICE = "'none of these'"
CELL_TIMEOUT = 300               # s per cell: a guard against a hang, not a budget


def test_check_accepts_within_tolerance_and_names_it(capsys):
    verdict = check("rise time", 9.52, 9.54, rtol=0.01, unit="ms")
    assert verdict.right is True and bool(verdict)
    assert capsys.readouterr().out.startswith("RIGHT: rise time = 9.52 ms")
    assert "0.01 relative (1.0%)" in verdict.message


def test_check_reports_a_wrong_value_without_the_answer(capsys):
    verdict = check("rise time", 12.0, 9.54, rtol=0.01, unit="ms")
    assert verdict.right is False and not verdict
    out = capsys.readouterr().out
    assert out.startswith("WRONG: rise time = 12 ms is not within 0.01 relative")
    assert "9.54" not in out


@pytest.mark.parametrize("answer", [float("nan"), float("inf"), "9.54", True, [9.54]])
def test_check_refuses_what_is_not_a_finite_number(answer):
    assert check("rise time", answer, 9.54, atol=0.1).right is False


def test_check_without_an_answer_says_so():
    verdict = check("rise time", None, 9.54, atol=0.1, unit="ms")
    assert verdict.right is None and not verdict
    assert verdict.message.startswith("NO ANSWER YET")


def test_check_tolerances():
    assert check("x", 10.5, 10.0, rtol=0.01, atol=0.5).right is True    # the larger one applies
    assert check("x", 10.6, 10.0, rtol=0.01, atol=0.5).right is False
    assert check("vr", 303, 303, atol=0).right is True
    assert check("vr", 302, 303, atol=0).right is False
    with pytest.raises(ValueError, match="rtol"):
        check("x", 1.0, 1.0)


def test_check_choice():
    choices = ("launch", "arrest")
    assert check_choice("regime", " Launch ", "launch", choices).right is True
    wrong = check_choice("regime", "arrest", "launch", choices)
    assert wrong.right is False and wrong.message.startswith("WRONG")
    assert check_choice("regime", "rest", "launch", choices).right is False
    assert check_choice("regime", None, "launch", choices).right is None
    with pytest.raises(ValueError):
        check_choice("regime", "launch", "other", choices)


def _with_wrong_answers(path: Path):
    """The lesson as a notebook, every answer cell given a wrong value, solutions removed;
    returns it and the indices of the check cells that follow an answer cell."""
    nb = jupytext.read(path)
    cells, checks, after_answer = [], [], False
    for cell in nb.cells:
        tags = cell.metadata.get("tags", [])
        if cell.cell_type == "code" and "hide-cell" in tags:
            continue                                   # a solution: it would answer right
        if cell.cell_type != "code":
            pass
        elif "answer" in tags:
            wrong = WRONG_CHOICE if '"' in cell.source else WRONG_NUMBER
            cell.source, count = re.subn(r"=\s*None\b", f"= {wrong}", cell.source, count=1)
            assert count == 1, f"{path.name}: answer cell without '= None': {cell.source!r}"
            after_answer = True
        elif after_answer and "check" in cell.source and "remove-cell" not in tags:
            checks.append(len(cells))
            after_answer = False
        cells.append(cell)
    nb.cells = cells
    return nb, checks


@pytest.mark.parametrize("path", LESSONS, ids=[p.stem for p in LESSONS])
def test_a_wrong_answer_is_reported_wrong(fmu_paths, path):
    nb, checks = _with_wrong_answers(path)
    assert len(checks) >= 2, f"{path.name}: expected at least two checked exercises"
    NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                   resources={"metadata": {"path": str(LESSONS_DIR)}}).execute()
    for index in checks:
        out = "".join(o.get("text", "") for o in nb.cells[index].outputs
                      if o.get("output_type") == "stream")
        assert out.startswith("WRONG"), f"{path.name}, cell {index}: {out!r}"
