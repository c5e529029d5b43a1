"""The README's synthesis and Monte Carlo numbers (issue 27 items 4 and 6), recomputed from the
commands it documents: the table cell by cell from `slingctl synth ... --json`, the sentences
around it, and the Monte Carlo paragraph from `closedloop --monte-carlo 20` and `synth lqr
--monte-carlo 20`. Each number must equal the recomputed value to the digits it shows."""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import pytest

from slingctl.cli import main

README = (Path(__file__).resolve().parents[1] / "README.md").read_text().replace("−", "-")
NUMBER = re.compile(r"-?\d+(?:\.\d+)?")
REQUIRE = ["--require", "overshoot<10%", "--require", "settling_abs<60ms"]


def section(title: str) -> str:
    start = README.index(f"### {title}")
    return README[start:README.index("\n#", start + 4)]


def shown(text: str, value: float) -> None:
    """`value` rounds to the number `text` as written (its decimals)."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    assert abs(value - float(text)) <= 0.5 * 10 ** -decimals + 1e-9, (text, value)


def numbers(text: str) -> list[str]:
    return NUMBER.findall(text)


def run(capsys, *argv) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def designs(fmu_paths):
    """The three documented designs' JSON (capsys is per test: stdout captured here)."""
    results = {}
    for name, argv in (("pidtune", ["synth", "pidtune", "--crossover", "300",
                                    "--phase-margin", "60"]),
                       ("place", ["synth", "place", "--poles", "zeta=0.7,wn=300"]),
                       ("lqr", ["synth", "lqr"])):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert main([*argv, "--json"]) == 0
        results[name] = json.loads(out.getvalue())
    return results


def row(text: str, label: str) -> list[list[str]]:
    """The numbers of each cell of the table row starting with `label`."""
    line = next(l for l in text.splitlines() if l.startswith(f"| {label}"))
    return [numbers(cell) for cell in line.strip("|").split("|")[1:]]


def test_the_synthesis_table(designs):
    text = section("Synthesis")
    order = ("pidtune", "place", "lqr")
    for cell, name in zip(row(text, "gains kp, td"), order):
        s = designs[name]["synthesis"]
        shown(cell[0], s["kp"])
        shown(cell[1], s["td"] * 1e3)
    for cell, name in zip(row(text, "gain / phase margin"), order):
        s = designs[name]["synthesis"]
        shown(cell[0], s["gain_margin_db"])
        shown(cell[1], s["phase_margin_deg"])
    for cell, name in zip(row(text, "overshoot: linear"), order):
        t = designs[name]["table"]
        for number, column in zip(cell, ("closed, linear", "closed, no limits",
                                         "closed, achieved")):
            shown(number, t[column]["overshoot"] * 1e2)
    for cell, name in zip(row(text, "settling ±1 body length"), order):
        shown(cell[0], designs[name]["table"]["closed, achieved"]["settling_time_absolute"] * 1e3)
    for cell, name in zip(row(text, "time at travel"), order):
        achieved = designs[name]["table"]["closed, achieved"]
        shown(cell[0], achieved["time_at_travel_limit"] * 1e3)
        shown(cell[1], achieved["time_at_rate_limit"] * 1e3)


def test_the_synthesis_sentences(designs):
    text = section("Synthesis")
    place = designs["place"]["synthesis"]
    placed = re.search(r"placed at\s+(-?[\d.]+) ± ([\d.]+)j are realised at\s+(-?[\d.]+) ± "
                       r"([\d.]+)j \(ζ ([\d.]+)", text.replace("\n", " ")).groups()
    design_pole = max(place["design"]["design_poles_s"], key=lambda p: p[1])
    realised_pole = max(place["realised_poles_s"], key=lambda p: p[1])
    for number, value in zip(placed, [*design_pole, *realised_pole,
                                      designs["place"]["table"]["closed, linear"]["zeta"]]):
        shown(number, value)
    asked = re.search(r"\(([\d.]+) to ([\d.]+) mm in the linear arrest, ([\d.]+)\s+to ([\d.]+) "
                      r"mm on the web", text.replace("\n", " ")).groups()
    linear = [d["table"]["closed, linear"]["max_output"] * 1e3 for d in designs.values()]
    free = [d["table"]["closed, no limits"]["max_output"] * 1e3 for d in designs.values()]
    for number, value in zip(asked, (min(linear), max(linear), min(free), max(free))):
        shown(number, value)
    lqr = designs["lqr"]
    peak = re.search(r"peaks ([\d.]+) mm above", text).group(1)
    shown(peak, lqr["table"]["closed, achieved"]["overshoot"] * 12.0)
    assert lqr["table"]["closed, achieved"]["overshoot"] * 12e-3 < 1.75e-3
    bryson = re.search(r"Bryson: ([\d.]+) mm, ([\d.]+) m/s, ([\d.]+) mm", text).groups()
    d = lqr["synthesis"]["design"]
    for number, value in zip(bryson, (d["max_y_m"] * 1e3, d["max_vy_m_s"], d["max_line_m"] * 1e3)):
        shown(number, value)


def test_the_monte_carlo_paragraph(fmu_paths, capsys):
    text = section("Robustness").replace("\n", " ")
    loop = run(capsys, "closedloop", "--monte-carlo", "20", *REQUIRE)
    mc = loop["monte_carlo"]
    found = re.search(r"design \(([\d.]+) % nominal\) has a median overshoot of ([\d.]+) % over "
                      r"20 sets, ([\d.]+) to ([\d.]+) % between the 5 and 95 % quantiles, worst "
                      r"([\d.]+) %; (\d+) of the 20 sets meet both requirements \((\d+) %, 95 % "
                      r"Wilson interval (\d+) to (\d+) %\)", text).groups()
    d = mc["distribution"]["overshoot"]
    share = mc["share_meeting"]
    for number, value in zip(found, (mc["rows"][0]["overshoot"] * 1e2, d["q50"] * 1e2,
                                     d["q05"] * 1e2, d["q95"] * 1e2, d["max"] * 1e2,
                                     share["meeting"], share["share"] * 1e2,
                                     share["ci95"][0] * 1e2, share["ci95"][1] * 1e2)):
        shown(number, value)
    lqr = run(capsys, "synth", "lqr", "--monte-carlo", "20", *REQUIRE)["monte_carlo"]
    meets = re.search(r"meets them in (\d+) of 20", text).group(1)
    assert int(meets) == lqr["share_meeting"]["meeting"]
