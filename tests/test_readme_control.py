"""The README's control numbers, recomputed (issue 25 items 1, 5, 6, 7): the closed-loop
table cell by cell from `slingctl closedloop --json`, the sentences around it from their own
runs, and the frequency section's numbers from `slingctl bode`. A number changed by the code
and not in the README (or the other way round) fails here."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from slingctl import closedloop as cl
from slingctl import parameters as params
from slingctl.cli import main
from slingctl.master import run_system
from test_closedloop import canned_profile_overshoot

README = Path(__file__).resolve().parents[1] / "README.md"
#: README row label -> (field of the closed-loop JSON table, factor to the README's unit).
ROWS = {"overshoot": ("overshoot", 100.0), "rise time (10–90 %)": ("rise_time", 1e3),
        "settling, ±1 body length": ("settling_time_absolute", 1e3),
        "settling, 2 % band": ("settling_time_relative", 1e3),
        "largest line change": ("max_output", 1e3), "fastest line rate": ("max_rate", 1.0),
        "time at the travel limit": ("time_at_travel_limit", 1e3),
        "time at the rate limit": ("time_at_rate_limit", 1e3)}
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?")


def _section(title: str) -> str:
    text = README.read_text()
    start = text.index(title)
    end = text.find("\n## ", start + len(title))
    return text[start:end if end > 0 else None]


CLOSED_LOOP = _section("## Closed loop: the spider reels its tension line")
FREQUENCY = _section("### Frequency response and loop margins")


def shown(text: str, number: str) -> float:
    """The tolerance of a number as printed: half a unit of its last digit."""
    decimals = len(number.split(".")[1]) if "." in number else 0
    return 0.5 * 10.0 ** -decimals + 1e-12


def assert_reads(value: float, text: str) -> None:
    """`value` prints as the first number of `text` at the precision `text` shows."""
    number = NUMBER.search(text.replace("−", "-")).group(0)   # the README's minus sign
    assert abs(value - float(number)) <= shown(text, number), (value, text)


def claim(pattern: str, section: str = CLOSED_LOOP) -> list[str]:
    """The numbers of the README sentence matching `pattern` (its groups)."""
    match = re.search(pattern, " ".join(section.split()))
    assert match, f"the README no longer says: {pattern}"
    return list(match.groups())


@pytest.fixture(scope="module")
def closed_loop(fmu_paths):
    import io
    from contextlib import redirect_stdout
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["closedloop", "--json"]) == 0
    return json.loads(out.getvalue())


def test_the_closed_loop_table_is_the_commands(closed_loop):
    lines = [line for line in CLOSED_LOOP.splitlines() if line.startswith("| ")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    assert header[1:] == list(closed_loop["table"])
    rows = {cells[0]: cells[1:] for cells in
            ([c.strip() for c in line.strip("|").split("|")] for line in lines[1:])}
    assert set(rows) == set(ROWS)
    for label, (field, factor) in ROWS.items():
        for column, cell in zip(closed_loop["table"], rows[label]):
            value = closed_loop["table"][column].get(field)
            if cell == "n/a":
                assert value is None or not math.isfinite(value), (label, column)
            else:
                assert_reads(value * factor, cell.replace("*", ""))


def test_the_design_sentence(closed_loop):
    td, gm, pm = claim(r"\*\*td = ([\d.]+) ms\*\* \(tf = Ts = 0.5 ms\), gain margin ([\d.]+) dB, "
                       r"phase margin ([\d.]+)°")
    kp, derivative, tf, ts = closed_loop["gains"]
    assert (kp, tf, ts) == (0.2, 5e-4, 5e-4)
    assert_reads(derivative * 1e3, td)
    assert_reads(closed_loop["gain_margin_db"], gm)
    assert_reads(closed_loop["phase_margin_deg"], pm)


def test_what_the_result_shows(fmu_paths, closed_loop):
    """The limits for 29 ms, all within the first 40 ms; the canned profile's 8.8 %; without
    limits 13.4 mm reeled in during the launch, no overshoot, the rise nearly tripled; the
    swing 2.2 mm below the rest point; the 11 ms gained on the 1 body-length settling."""
    table = closed_loop["table"]
    limits_ms, first_ms = map(float, claim(r"limit for (\d+) ms, all within the first (\d+) ms"))
    closed = table["closed, achieved"]
    total = closed["time_at_travel_limit"] + closed["time_at_rate_limit"]
    assert_reads(total * 1e3, f"{limits_ms:g}")
    values = params.resolve(cl.web_fmu(), "sim1")
    record = {"web": ["position.y"], "controller": ["output"]}
    controller = {k: v for k, v in closed_loop["controller"].items()}
    run = run_system(cl.system(values, controller), cl.SAMPLE_PERIOD, 0.2, record)
    early = run.time <= first_ms * 1e-3
    first = cl.achieved(run.time[early], run["web.position.y"][early],
                        run["controller.output"][early], 1.75e-3,
                        sample_period=cl.SAMPLE_PERIOD, limits=cl.Limits.of(controller))
    assert first.time_at_travel_limit + first.time_at_rate_limit == pytest.approx(total,
                                                                                abs=1e-12)
    canned, = claim(r"then hold\) gives the same ([\d.]+) %")
    assert_reads(100 * canned_profile_overshoot(values, cl.TRAVEL, cl.RATE_LIMIT), canned)
    assert_reads(100 * closed["overshoot"], canned)
    reeled, = claim(r"controller reels in ([\d.]+) mm during the launch")
    free = run_system(cl.system(values, cl.unsaturated(controller)), cl.SAMPLE_PERIOD, 0.2,
                      record)
    k = int(np.argmax(np.abs(free["controller.output"])))
    assert_reads(abs(free["controller.output"][k]) * 1e3, reeled)
    assert free["web.position.y"][k] < 0.0, "the most line is reeled in below the rest point"
    assert 2.5 < table["closed, no limits"]["rise_time"] / table["open, achieved"][
        "rise_time"] < 3.0   # "nearly triples"
    swing, gained = claim(r"it swings ([\d.]+) mm below the rest point and the ±1 body-length "
                          r"settling gains only (\d+) ms")
    assert_reads(-run["web.position.y"][run.time > 0.02].min() * 1e3, swing)
    assert_reads((table["open, achieved"]["settling_time_absolute"]
                  - closed["settling_time_absolute"]) * 1e3, gained)


def test_more_authority(fmu_paths, capsys):
    travel, rate, slower = claim(r"±(\d+) mm at (\d+) m/s removes the overshoot but slows the "
                                 r"rise by (\d+) %")
    assert main(["closedloop", "--json", "--travel", f"{travel}e-3", "--rate", rate]) == 0
    table = json.loads(capsys.readouterr().out)["table"]
    assert table["closed, achieved"]["overshoot"] == 0.0
    assert_reads(100 * (table["closed, achieved"]["rise_time"]
                        / table["open, achieved"]["rise_time"] - 1.0), slower)


def test_slower_sampling_finds_no_design(fmu_paths):
    from slingctl.errors import SlingctlError
    gm1, pm1, gm2, pm2 = claim(r"at 1 ms the margins fail \(([\d.]+) dB / (\d+)° with tf = Ts; "
                               r"([\d.]+) dB / (\d+)° with tf kept at 0.5 ms")
    values = params.resolve(cl.web_fmu(), "sim1")
    for tf, gm, pm in ((None, gm1, pm1), (5e-4, gm2, pm2)):
        with pytest.raises(SlingctlError) as failed:
            cl.design(values, sample_period=1e-3, tf=tf)
        found = re.search(r"gain margin ([\d.]+) dB and phase margin ([\d.]+) deg",
                          str(failed.value))
        assert_reads(float(found.group(1)), gm)
        assert_reads(float(found.group(2)), pm)
    best_ts, best_fast = claim(r"at 2 ms no derivative time brings the linear arrest below "
                               r"10 % \(at best ([\d.]+) %, or ([\d.]+) % with tf = 0.5 ms\)")
    with pytest.raises(SlingctlError, match="no derivative time"):
        cl.design(values, sample_period=2e-3)
    model = cl.arrest(values)
    for tf, best in ((2e-3, best_ts), (5e-4, best_fast)):
        coarse = np.linspace(1e-3, 0.4, 400)
        overshoots = [cl.predict(model, cl.KP, td, tf, 2e-3).overshoot for td in coarse]
        k = int(np.argmin(overshoots))
        fine = np.linspace(coarse[max(k - 1, 0)], coarse[k + 1], 201)
        least = min(cl.predict(model, cl.KP, td, tf, 2e-3).overshoot for td in fine)
        assert_reads(100 * least, best)


def test_the_frequency_sections_numbers(fmu_paths, capsys):
    side, = claim(r"y > 0: tension taut, ([\d.]+) m/N", FREQUENCY)
    gain, phase = claim(r"follows the y < 0 side \((\d+) m/N, −(\d+)°\)", FREQUENCY)
    trim_dc, snapshot_dc, trim_pm, snap_pm, snap_wgc = claim(
        r"DC gain ([\d.]+) m/N \(the snapshot says ([\d.]+)\) and, with K = 1, a phase margin of "
        r"([\d.]+)° \(the snapshot: ([\d.]+)° at (\d+) rad/s\)", FREQUENCY)
    assert main(["bode", "--json", "--point", "equilibrium", "--point", "above rest", "--point",
                 "trim input.force.y=0.0002", "--trim", "input.force.y=0.2mN", "--input",
                 "input.force.y", "--input", "input.tensionRestLengthChange", "--output",
                 "position.y"]) == 0
    out = json.loads(capsys.readouterr().out)
    dc = {(r["point"], r["input"]): r["dc_gain"] for r in out["responses"]}
    margins = {m["point"]: m for m in out["margins"]}
    assert_reads(dc[("equilibrium, y > 0", "input.force.y")], side)
    assert dc[("equilibrium, y < 0", "input.force.y")] is None or math.isinf(
        dc[("equilibrium, y < 0", "input.force.y")])
    assert_reads(dc[("trim input.force.y=0.0002", "input.force.y")], trim_dc)
    assert_reads(dc[("above rest", "input.force.y")], snapshot_dc)
    assert_reads(margins["trim input.force.y=0.0002"]["phase_margin"], trim_pm)
    assert_reads(margins["above rest"]["phase_margin"], snap_pm)
    assert_reads(margins["above rest"]["gain_crossover"], snap_wgc)
    from slingctl.simulator import Simulator
    from slingctl.sinetest import sine_response
    values = {**params.resolve(fmu_paths[2], "sim1"), "release.x0": 0.0, "release.y0": 0.0,
              "release.time": 0.0}
    with Simulator(fmu_paths[2]) as sim:
        run = sine_response(sim, values, "input.force.y", "position.y", 60.0, 1e-6, 0.15)
    assert_reads(abs(run.response), gain)
    assert_reads(-math.degrees(np.angle(run.response)), phase)


LINEAR_MODELS = (Path(__file__).resolve().parents[1] / "docs" / "linear-models.md").read_text()


def _at(model, omega: float) -> complex:
    return complex(np.asarray(model.system(1j * omega)).reshape(-1)[0])


def test_the_linear_models_pages_numbers(fmu_paths):
    """docs/linear-models.md: the rest point's mean model against its sides and the driven
    FMU, the trim point, and the sine test per amplitude."""
    from slingctl.frequency import pair_response
    from slingctl.iomodel import io_model_at, linearise_io, one_sided_models
    from slingctl.simulator import Simulator
    from slingctl.sinetest import measure, sine_response
    from slingctl.trim import trim
    mean_dc, mean_gain, mean_phase, up_dc, down_gain, down_phase = claim(
        r"the mean model says ([\d.]+) m/N at DC and ([\d.]+) m/N at −([\d.]+)° at 60 rad/s, "
        r"while the web on its y > 0 side \(the tension line taut\) has ([\d.]+) m/N at DC and on "
        r"its y < 0 side .* and ([\d.]+) m/N at −([\d.]+)° at 60 rad/s", LINEAR_MODELS)
    values = params.resolve(fmu_paths[2], "sim1")
    mean = {m.name: m for m in linearise_io(values, fmu=fmu_paths[2], inputs=("input.force.y",),
                                            outputs=("position.y",))}["equilibrium"]
    up, down = one_sided_models(mean, values, fmu=fmu_paths[2])
    pair = ("input.force.y", "position.y")
    assert_reads(pair_response(mean, *pair).dc_gain, mean_dc)
    assert_reads(abs(_at(mean, 60.0)), mean_gain)
    assert_reads(-math.degrees(np.angle(_at(mean, 60.0))), mean_phase)
    assert_reads(pair_response(up, *pair).dc_gain, up_dc)
    assert_reads(abs(_at(down, 60.0)), down_gain)
    assert_reads(-math.degrees(np.angle(_at(down, 60.0))), down_phase)
    below, gain, phase = claim(r"settles ([\d.]+) mm below it and answers ([\d.]+) m/N at "
                               r"−([\d.]+)°", LINEAR_MODELS)
    at_rest = {**values, "release.x0": 0.0, "release.y0": 0.0, "release.time": 0.0}
    with Simulator(fmu_paths[2]) as sim:
        run = sine_response(sim, at_rest, *pair, 60.0, 1e-6, 0.15)
    assert_reads(-run.mean_output * 1e3, below)
    assert_reads(abs(run.response), gain)
    assert_reads(-math.degrees(np.angle(run.response)), phase)

    height, trim_dc, trim_pm = claim(r"the spider rests ([\d.]+) mm above the rest point .* Its "
                                     r"arrest has DC gain ([\d.]+) m/N and, with K = 1, a phase "
                                     r"margin of ([\d.]+)°", LINEAR_MODELS)
    held, state = trim(values, {"input.force.y": 2e-4}, fmu=fmu_paths[2])
    assert_reads(state[2] * 1e3, height)
    model = io_model_at(state, held, fmu=fmu_paths[2])
    assert_reads(pair_response(model, *pair).dc_gain, trim_dc)
    from slingctl.frequency import loop_margins, pid
    assert_reads(loop_margins(model, pid(kp=1.0)).phase_margin, trim_pm)

    omega, = claim(r"force to height at ([\d.]+) rad/s", LINEAR_MODELS)
    peak = pair_response(model, *pair).peak_frequency
    assert_reads(peak, omega)
    rows = [line for line in LINEAR_MODELS.splitlines() if re.match(r"\| [\d.]+ [µm]N \|", line)]
    assert len(rows) == 2
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        number, unit = cells[0].split()
        amplitude = float(number) * {"µN": 1e-6, "mN": 1e-3}[unit]
        point, = measure(held, state, *pair, [peak], amplitude, fmu=fmu_paths[2])
        assert_reads(point.gain, cells[1])
        assert_reads(point.model_gain, cells[2])
        assert_reads(point.phase_deg, cells[3])
        assert_reads(point.model_phase_deg, cells[4])
        assert cells[5] == ("always taut" if point.always_taut else "one went slack")
