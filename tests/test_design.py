"""Tests of slingctl.design and `slingctl design`: the answer launched again on the FMU meets
every requirement, an infeasible specification is reported as such, the Pareto front is
non-dominated and places the reference as its numbers say, requirements parse, bad input."""

import json
import math

import numpy as np
import pytest

from slingctl.cli import main
from slingctl.design import (Axis, design_to_spec, dominates, feasibility_maps, non_dominated,
                             pareto_front, ties)
from slingctl.requirements import DEFAULT_MARGIN, parse_requirement
from slingctl.errors import SlingctlError
from slingctl.metrics import step_metrics
from slingctl.parameters import resolve
from slingctl.simulator import Simulator
from slingctl.validity import check_launch

SPEC = ("overshoot<10%", "settling_abs<40ms", "rise<10ms")
VARIED = ("radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale")
GRID = 5


@pytest.fixture(scope="module")
def example(fmu_paths):
    base = resolve(fmu_paths[2], "sim1")
    axes = [Axis(name, 0.1, 10.0, 1.0) for name in VARIED]
    requirements = [parse_requirement(t) for t in SPEC]
    return base, axes, requirements, design_to_spec(requirements, axes, base, fmu=fmu_paths[2],
                                                    grid=GRID, workers=2)


def _launch_metrics(fmu, values):
    """The launch's metrics read independently of the sweep code: a dense 0.02 ms grid,
    the rest point as final value, and its validity."""
    with Simulator(fmu) as sim:
        trajectory = sim.launch(values, stop_time=0.2, output_interval=2e-5)
        metrics = step_metrics(trajectory.time, trajectory.y, final_value=0.0,
                               t0=trajectory.release_time, convention="interpolated")
        validity = check_launch(trajectory, sim.variables)
    return metrics, validity


def test_the_answer_launched_on_the_fmu_meets_every_requirement(fmu_paths, example):
    base, axes, requirements, result = example
    assert result.feasible and not result.reference.feasible
    metrics, validity = _launch_metrics(fmu_paths[2], {**base, **result.answer.values})
    assert validity.valid
    assert metrics.overshoot < 0.10
    assert metrics.settling_time_absolute < 0.040
    assert metrics.rise_time < 0.010
    # the refinement only moves closer than the nearest feasible grid design
    nearest_grid = min(p.distance for p in result.grid if p.feasible)
    assert result.answer.distance <= nearest_grid
    assert result.sentence().startswith(f"the smallest change that meets {', '.join(SPEC)} is")


def test_reference_misses_the_spec_by_its_overshoot(fmu_paths, example):
    """Simulation 1 overshoots by about 25 % (MODEL.md section 6): the spec is not met."""
    _, _, _, result = example
    ref = result.reference
    assert ref.metrics["overshoot"] == pytest.approx(0.255, abs=0.01)
    assert ref.margins["overshoot<10%"] < 0 and ref.margins["rise<10ms"] > 0


def test_an_infeasible_spec_is_reported_as_such(fmu_paths):
    base = resolve(fmu_paths[2], "sim1")
    axes = [Axis(name, 0.5, 2.0, 1.0) for name in VARIED]
    requirements = [parse_requirement(t) for t in ("overshoot<1%", "rise<3ms")]
    result = design_to_spec(requirements, axes, base, fmu=fmu_paths[2], grid=3, workers=2)
    assert not result.feasible and result.answer is None
    assert not any(p.feasible for p in result.grid)
    miss = result.closest_miss
    assert miss is not None and miss.worst_margin < 0
    text = result.sentence()
    assert text.startswith("no design in the ranges") and "closest miss" in text
    # the closest miss is at least as good as every grid design
    assert miss.worst_margin >= max(p.worst_margin for p in result.grid)


def test_pareto_front_is_non_dominated_and_places_the_reference(example):
    _, _, _, result = example
    front = pareto_front(result.grid, result.reference, {"reference": result.reference})
    f = front.objectives
    members = set(front.front.tolist())
    for i in members:
        assert not any(dominates(f[j], f[i]) for j in range(len(f)) if j != i)
    tied = {j for i in members for j in front.tied[i]}
    for i in set(range(len(f))) - members:  # dominated by a front design, or one of its ties
        assert any(dominates(f[j], f[i]) for j in members) or i in tied
    for i in members:
        assert all(ties(f[i], f[j]) for j in front.tied[i])
    ref = front.placed["reference"]
    on_front = not any(dominates(f[j], ref) for j in members)
    assert (front.dominated_by["reference"] == 0) == on_front
    # the numbers: a stiffer, more damped web rises and settles faster than Simulation 1
    assert front.dominated_by["reference"] > 0
    assert front.objectives[front.front, 0].min() < ref[0]


def test_non_dominated_on_a_known_set():
    points = [[1, 5], [2, 3], [3, 4], [4, 1], [1, 5 + 1e-9], [np.nan, 0]]
    assert non_dominated(points).tolist() == [True, True, False, True, True, False]


def test_feasibility_map_agrees_with_the_answer(fmu_paths, example):
    base, axes, requirements, result = example
    maps = feasibility_maps(requirements, axes[:2], base, result.answer.values,
                            fmu=fmu_paths[2], n=4, workers=2)
    assert len(maps) == 1
    m = maps[0]
    assert m.worst_margin.shape == (4, 4)
    # feasible exactly where every margin reaches the required one
    assert np.array_equal(m.feasible, (m.worst_margin >= DEFAULT_MARGIN) & m.valid)
    assert m.fixed == {}  # two axes: nothing else fixed


@pytest.mark.parametrize("text, column, op, limit", [
    ("overshoot<10%", "overshoot", "<", 0.10), ("rise <= 10 ms", "rise_time", "<=", 0.010),
    ("settling_abs<0.04s", "settling_time_absolute", "<", 0.04),
    ("peak>14mm", "peak", ">", 0.014), ("undershoot<0.05", "undershoot", "<", 0.05)])
def test_requirements_parse(text, column, op, limit):
    r = parse_requirement(text)
    assert (r.column, r.op) == (column, op) and r.limit == pytest.approx(limit)
    assert r.met(limit * 0.5) == (op[0] == "<") and r.margin(math.nan) == -1.0


@pytest.mark.parametrize("text, message", [("overshoot 10%", "cannot read"),
                                           ("speed<3ms", "unknown metric"),
                                           ("rise<10%", "not a unit of rise")])
def test_bad_requirements_raise(text, message):
    with pytest.raises(SlingctlError, match=message):
        parse_requirement(text)


def test_design_command_json_and_figures(fmu_paths, capsys, tmp_path):
    maps, pareto = tmp_path / "map.png", tmp_path / "pareto.svg"
    argv = ["design", "--fmu", str(fmu_paths[2]), "--grid", "4", "--map-grid", "3",
            "--workers", "2", "--json", "--plot-map", str(maps), "--plot-pareto", str(pareto)]
    for t in SPEC:
        argv += ["--require", t]
    for name in VARIED[1:]:
        argv += ["--vary", name]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["maps"]) == 1 and out["pareto"]["placed"].keys() >= {
        "reference", "Simulation 2", "field fit"}
    assert out["feasible"] in (True, False) and out["sentence"]
    assert maps.stat().st_size > 10_000 and pareto.read_text().startswith("<?xml")


@pytest.mark.parametrize("argv, message", [
    (["--require", "overshoot=10%", "--vary", "web.dragScale"], "cannot read the requirement"),
    (["--require", "overshoot<10%", "--vary", "web.nope"], "unknown parameter 'web.nope'"),
    (["--require", "overshoot<10%", "--vary", "web.dragScale=0.1:1e5"], "outside its valid"),
    (["--require", "overshoot<10%", "--vary", "release.x0"], "log multiples"),
    (["--vary", "web.dragScale"], "at least one --require"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--vary", "web.dragScale=1:2"],
     "varied twice"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--tolerance", "0"],
     "--tolerance must be above 0 %"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--tolerance", "5"],
     "--tolerance 5 is ambiguous"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--tolerance-on", "web.drag"],
     "unknown parameter 'web.drag' (did you mean web.dragScale"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--tolerance-on", "radial.count"],
     "radial.count takes integer values: only real parameters take a relative tolerance"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--tolerance-on", "release.time"],
     "release.time is 0 in the reference design"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--tolerance-on", "web.dragScale",
      "--tolerance-on", "web.dragScale"], "toleranced twice"),
    (["--require", "rise<1ms", "--vary", "web.dragScale", "--monte-carlo", "-1"],
     "--monte-carlo takes a number of sets"),
])
def test_design_bad_input_is_one_line_exit_2_nothing_written(fmu_paths, capsys, tmp_path, argv,
                                                             message):
    plot = tmp_path / "pareto.png"
    try:
        status = main(["design", "--fmu", str(fmu_paths[2]), "--plot-pareto", str(plot)] + argv)
    except SystemExit as exc:  # an option's type refuses it: argparse's usage error
        status = exc.code
    assert status == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1
    assert lines[0].startswith("slingctl design: error: ") and message in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_the_report_says_the_answer(example, capsys, fmu_paths, tmp_path):
    """with_design appends the sentence and the front's placement to a report; `slingctl
    report` refuses a bad requirement before writing anything."""
    from slingctl.report import Heading, Report, render_markdown, with_design
    _, _, _, result = example
    front = pareto_front(result.grid, result.reference, {"reference": result.reference})
    report = with_design(Report({"x": 1}, {}, (Heading("t", 1),)), result, front)
    text = render_markdown(report)
    assert "## Design to a specification" in text
    assert "The smallest change that meets overshoot<10%" in text
    assert "- reference: rise 9.5" in text
    assert f"{result.worst_case_sentence()[1:]}." in text  # the answer's worst case
    assert "Worst case under +-5 % on radial.stiffnessScale, tension.stiffnessScale, " \
           "web.dragScale: the design and its 8 corners" in text
    values = ", ".join(f"{name} = {value:.12g}" for name, value in result.answer.values.items())
    assert f"is {values} (" in text  # every digit launched
    assert report.data["design"]["feasible"] is True and report.data["x"] == 1
    folder = tmp_path / "report"
    assert main(["report", "--fmu", str(fmu_paths[2]), "--require", "overshoot~3",
                 "-o", str(folder)]) == 2
    assert "cannot read the requirement" in capsys.readouterr().err
    assert not folder.exists()


def test_a_spec_the_reference_meets_needs_no_change(fmu_paths):
    base = resolve(fmu_paths[2], "sim1")
    axes = [Axis("web.dragScale", 0.5, 2.0, 1.0)]
    result = design_to_spec([parse_requirement("rise<20ms")], axes, base, fmu=fmu_paths[2],
                            grid=3, workers=2)
    assert result.reference.feasible and result.answer.distance == 0.0
    assert result.sentence().startswith("the reference design already meets rise<20ms")
