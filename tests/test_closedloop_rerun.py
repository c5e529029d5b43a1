"""The controller `closedloop` and `synth` print can be typed back (issue 23 item 2's class):

- the printed "run it again" line (`slingctl closedloop --no-design --controller-set ...`) runs
  the same loop: every number of its JSON equals the first run's exactly, over random targets,
  line limits, webs, steps and horizons (hypothesis), and for each synthesis method;
- --travel, --rate and --sample-period are the loop's: the design's gains typed back with
  --no-design and the same options give the designed run exactly (they used to fall back to
  the controller FMU's own limits, 2 mm and 0.3 m/s: 14.7 % instead of 8.8 %);
- the "controller:" line shows every parameter that is set, limits included, with digits
  enough that typing it back (in its units) reproduces the achieved metrics to 1e-9.
"""

from __future__ import annotations

import io
import json
import math
import re
import shlex
from contextlib import redirect_stdout

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slingctl import closedloop as cl
from slingctl import parameters as params
from slingctl.cli import main
from slingctl.master import run_system

STOP = "80ms"
PREFIX = "slingctl closedloop --no-design "


def run(argv: list[str]) -> str:
    """stdout of `slingctl` with `argv` (in this process), which must exit 0."""
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(argv) == 0, argv
    return out.getvalue()


def run_json(argv: list[str]) -> dict:
    return json.loads(run([*argv, "--json"]))


def rerun_argv(line: str) -> list[str]:
    """The argv of a printed `slingctl closedloop --no-design ...` line."""
    assert line.startswith(PREFIX), line
    return shlex.split(line)[1:]


def controller_sets(text: str) -> list[str]:
    """The --controller-set options that type back a printed "controller:" line, each value
    with the unit it is shown in (``td = 77.69 ms`` -> ``controller.td=77.69ms``)."""
    line = next(li for li in text.splitlines() if li.startswith("controller: "))
    shown = line.removeprefix("controller: ").split(";")[0]
    options = []
    for part in shown.split(", "):
        name, value = (p.strip() for p in part.split(" = "))
        options += ["--controller-set", f"controller.{name}={value.replace(' ', '')}"]
    return options


def achieved_numbers(result: dict) -> dict:
    """Every number of the run's table and margins, by (column, field)."""
    numbers = {("loop", k): result[k] for k in ("gain_margin_db", "phase_margin_deg")}
    for column, row in result["table"].items():
        numbers.update({(column, k): v for k, v in row.items()
                        if isinstance(v, float) or v is None})
    return numbers


def assert_close(first: dict, second: dict, rtol: float) -> None:
    a, b = achieved_numbers(first), achieved_numbers(second)
    assert a.keys() == b.keys()
    for key, value in a.items():
        other = b[key]
        if value is None or other is None or not math.isfinite(value):
            assert value == other, key
        else:
            assert other == pytest.approx(value, rel=rtol, abs=1e-300), key


@settings(max_examples=4, deadline=None)
@given(target=st.floats(0.08, 0.2), travel_mm=st.floats(1.0, 6.0),
       rate=st.floats(0.2, 2.0), drag=st.floats(0.9, 1.2), stop_ms=st.integers(50, 100),
       finer_step=st.booleans())
def test_the_printed_command_runs_the_designed_loop_again(fmu_paths, target, travel_mm, rate,
                                                          drag, stop_ms, finer_step):
    loop = ["--target", f"{target * 100:.4f}%", "--travel", f"{travel_mm:.4f}mm", "--rate",
            f"{rate * 1e3:.2f}mm/s", "--set", f"web.dragScale={drag:.4f}", "--stop-time",
            f"{stop_ms}ms", *(["--step", "0.25ms", "--sample-period", "0.5ms"]
                              if finer_step else [])]
    designed = run_json(["closedloop", *loop])
    again = run_json(rerun_argv(designed["command"]))
    assert again == designed   # every number, the controller and the command itself
    # the case: the design's gains typed back, the loop's options as they were
    gains = [x for name in ("controller.kp", "controller.td", "controller.tf")
             for x in ("--controller-set", f"{name}={designed['controller'][name]!r}")]
    assert run_json(["closedloop", "--no-design", *loop, *gains]) == designed


def test_the_printed_controller_and_command_type_back(fmu_paths):
    text = run(["closedloop", "--stop-time", STOP])
    line = next(li for li in text.splitlines() if li.startswith("run it again: "))
    argv = rerun_argv(line.removeprefix("run it again: "))
    assert run(argv) == text
    exact = run_json(argv)
    assert exact["controller"] == {**cl.loop_parameters(cl.SAMPLE_PERIOD), "controller.kp": cl.KP,
                                   "controller.td": exact["gains"][1], "controller.tf": 5e-4}
    typed = run_json(["closedloop", "--no-design", "--stop-time", STOP,
                      *controller_sets(text)])
    assert typed["controller"].keys() == exact["controller"].keys()
    assert_close(exact, typed, rtol=1e-9)
    assert re.search(r"outputMin = -3 mm, outputMax = 3 mm, rateLimit = 0.5 m/s", text)


def test_the_loop_options_apply_without_a_design(fmu_paths):
    """--travel, --rate and --sample-period set the limits and the sample period with
    --no-design; --controller-set controller.outputMin overrides --travel's; the loop run
    again here from the reported values (slingctl's master, read by cl.achieved) gives the
    command's numbers."""
    result = run_json(["closedloop", "--no-design", "--stop-time", STOP, "--travel", "1.5mm",
                       "--rate", "0.2", "--step", "0.25ms", "--sample-period", "0.5ms",
                       "--controller-set", "controller.kp=0.5",
                       "--controller-set", "controller.td=20ms",
                       "--controller-set", "controller.outputMin=-1mm"])
    controller = result["controller"]
    assert controller == {"controller.kp": 0.5, "controller.td": 0.02,
                          "controller.samplePeriod": 5e-4, "controller.outputMin": -1e-3,
                          "controller.outputMax": 1.5e-3, "controller.rateLimit": 0.2}
    loop = run_system(cl.system(params.resolve(cl.web_fmu(), "sim1"), controller), 2.5e-4,
                      0.08, {"web": ["position.y"], "controller": ["output"]})
    line = loop["controller.output"]
    assert (line.min(), line.max()) == (pytest.approx(-1e-3, rel=1e-12),
                                        pytest.approx(1.5e-3, rel=1e-12))
    own = cl.achieved(loop.time, loop["web.position.y"], line, 1.75e-3, sample_period=5e-4,
                      limits=cl.Limits(-1e-3, 1.5e-3, 0.2))
    closed = result["table"]["closed, achieved"]
    assert closed == {k: (v if math.isfinite(v) else None) for k, v in vars(own).items()}
    assert closed["max_rate"] == pytest.approx(0.2, rel=1e-9)
    assert closed["time_at_travel_limit"] > 0.0 and closed["time_at_rate_limit"] > 0.0


@pytest.mark.parametrize("method", [
    ["pidtune", "--crossover", "300", "--form", "pid"],
    ["place", "--poles=zeta=0.7,wn=300", "--step", "0.25ms", "--sample-period", "0.5ms"],
    ["lqr", "--travel", "2.5mm", "--rate", "0.8", "--set", "spider.mass=1.7mg",
     "--monte-carlo", "2", "--seed", "7", "--require", "overshoot<15%"]],
    ids=["pidtune", "place", "lqr"])
def test_synth_prints_the_closedloop_command_of_its_controller(fmu_paths, method):
    synthesised = run_json(["synth", *method, "--stop-time", STOP])
    again = run_json(rerun_argv(synthesised["command"]))
    assert again["controller"] == synthesised["controller"]
    assert again["table"] == synthesised["table"]
    assert again["monte_carlo"] == synthesised["monte_carlo"]
    assert (again["gain_margin_db"], again["phase_margin_deg"]) == (
        synthesised["synthesis"]["gain_margin_db"], synthesised["synthesis"]["phase_margin_deg"])
    assert again["command"] == synthesised["command"]
