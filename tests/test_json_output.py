"""Under --json, stdout is JSON and nothing else, for every command that takes --json, also
while the FMU logs (inputs set before the release: the web FMU says they wait for it) and the
batch library runs."""

import json

import pytest

from slingctl.cli import main

LOGGING = ["--set", "release.time=5ms", "--set", "input.force.y=1e-4"]

COMMANDS = {
    "params": ["params"],
    "launch": ["launch", "-o", "l.csv", "--stop-time", "50ms", *LOGGING],
    "metrics": ["metrics", "--stop-time", "50ms", *LOGGING],
    "damping": ["damping", "--stop-time", "50ms", *LOGGING],
    "bode": ["bode", "--input", "input.force.y", "--output", "position.y", "--stop-time",
             "50ms", *LOGGING],
    "sweep": ["sweep", "--grid", "web.dragScale=1,2", "--workers", "1", "--no-progress", "-o",
              "s.csv", "--stop-time", "50ms", *LOGGING],
    "report": ["report", "-o", "rep", "--stop-time", "50ms", *LOGGING],
    "table2": ["table2"],
    "closedloop": ["closedloop", "--stop-time", "0.02", "--set", "release.time=0.005"],
    "synth": ["synth", "pidtune", "--crossover", "300", "--stop-time", "0.02", "--set",
              "release.time=0.005"],
}


@pytest.mark.parametrize("name", COMMANDS)
def test_stdout_is_only_json(name, fmu_paths, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([*COMMANDS[name], "--json"]) == 0
    out = capsys.readouterr().out
    json.loads(out)  # raises on anything before or after the document
