"""A launch far beyond the usual is announced with its estimate, and shows its progress; the
estimate is checked against the launch and the file it makes."""

import re

import pytest

from slingctl import launchsize
from slingctl.cli import main
from slingctl.launchsize import LaunchSize


def _stderr_lines(capsys) -> list[str]:
    captured = capsys.readouterr()
    return [line for chunk in captured.err.splitlines() for line in chunk.split("\r") if line]


def test_a_usual_launch_says_nothing_on_stderr(fmu_paths, tmp_path, capsys):
    assert main(["launch", "-o", str(tmp_path / "a.csv")]) == 0
    assert capsys.readouterr().err == ""


def test_a_large_launch_is_announced_with_a_true_estimate_and_shows_progress(
        fmu_paths, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(launchsize, "NOTE_SECONDS", 0.01)  # "large" from a small launch on
    path = tmp_path / "a.csv"
    assert main(["launch", "--stop-time", "0.5", "-o", str(path)]) == 0
    lines = _stderr_lines(capsys)
    notes = [line for line in lines if "note:" in line]
    assert len(notes) == 1, lines
    found = re.search(r"is ([\d,]+) samples x (\d+) columns: about ([\d.]+) MB of CSV",
                      notes[0])
    assert found, notes[0]
    samples, columns, megabytes = (int(found[1].replace(",", "")), int(found[2]),
                                   float(found[3]))
    rows = path.read_text().splitlines()
    assert samples == len(rows) - 1 == 5001 and columns == len(rows[0].split(","))
    assert megabytes * 1e6 == pytest.approx(path.stat().st_size, rel=0.1)  # the real file
    assert any(line.startswith("CSV: 100%") and "5001/5001" in line for line in lines), lines


def test_a_large_model_exchange_launch_shows_its_model_time(fmu_paths, capsys, monkeypatch):
    monkeypatch.setattr(launchsize, "NOTE_SECONDS", 0.01)
    assert main(["metrics", "--interface", "me", "--stop-time", "0.05"]) == 0
    lines = _stderr_lines(capsys)
    assert sum("note:" in line and "of CSV" not in line for line in lines) == 1, lines
    assert any(line.startswith("launch (model time): 100%") for line in lines), lines


def test_under_json_only_the_estimate_is_said(fmu_paths, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(launchsize, "NOTE_SECONDS", 0.01)
    assert main(["launch", "--stop-time", "0.5", "--json", "-o", str(tmp_path / "a.csv")]) == 0
    assert [line for line in _stderr_lines(capsys) if "note:" not in line] == []


def test_a_stop_time_without_its_unit_is_announced():
    """--stop-time 200 (for 200 ms) on the 0.1 ms grid: the report's ~1 GB of CSV."""
    size = LaunchSize(samples=2_000_001, columns=27, csv=True)
    assert size.large and 0.9e9 < size.csv_bytes < 1.1e9
    note = size.note(200, 1e-4)
    assert note.startswith("--stop-time 200 s at --output-interval 0.1 ms is 2,000,001 "
                           "samples x 27 columns: about 972 MB of CSV and 5.5 min")
    assert "a time without a unit is in seconds" in note
    assert not LaunchSize(samples=2001, columns=27, csv=True).large
