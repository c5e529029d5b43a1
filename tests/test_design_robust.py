"""A design's worst case under a parameter tolerance (issue 25 item 8): the worst value of each
requirement that slingctl.tolerance reports (one sweep through the batch library, metrics as
events) is recomputed here by launching the nominal design and each corner or Monte Carlo set
directly with the Simulator on a fine grid and reading them with slingctl.metrics; and the
design `design --robust` finds meets every requirement at each of its own corners."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slingctl.cli import main
from slingctl.design import Axis, Robustness, design_to_spec
from slingctl.parameters import resolve
from slingctl.requirements import DEFAULT_MARGIN, parse_requirement
from slingctl.tolerance import perturbations, worst_case

from test_design_printed import corner_sets, launched_metrics

SPEC = ("overshoot<10%", "settling_abs<40ms", "rise<10ms")
VARIED = ("radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale")
#: Relative agreement of a metric between the sweep's events and the own launches' fine grid
#: (the read-off error of a 0.02 ms grid is below 1e-5 of each metric; events 1e-7).
READ_OFF = 1e-4


def own_launches(fmu, base, sets):
    """(metrics, valid) of each set over `base`, launched one by one with the Simulator on a
    fine grid and read by slingctl.metrics (test_design_printed.launched_metrics)."""
    return [(m, v.valid) for m, v in (launched_metrics(fmu, {**base, **s}) for s in sets)]


def assert_worst_matches(reported, own, requirements):
    for r in requirements:
        values = [getattr(m, r.column) for m, _ in own]
        worst = max(values) if r.op[0] == "<" else min(values)
        entry = reported["worst"][r.text]
        assert entry["value"] == pytest.approx(worst, rel=READ_OFF), r.text
        assert entry["margin"] == pytest.approx(r.margin(worst), abs=READ_OFF * 2)
        # the set it names is the one whose own launch is the worst
        assert getattr(own[entry["set"]][0], r.column) == pytest.approx(worst, rel=READ_OFF)


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(scales=st.lists(st.floats(0.7, 3.0), min_size=3, max_size=3),
       tolerance=st.floats(0.01, 0.1))
def test_the_corner_worst_case_is_the_worst_of_the_own_corner_launches(fmu_paths, scales,
                                                                       tolerance):
    base = resolve(fmu_paths[2], "sim1")
    nominal = dict(zip(VARIED, scales))
    requirements = [parse_requirement(t) for t in SPEC]
    reported = worst_case(nominal, SPEC, tolerance=tolerance, base=base, fmu=fmu_paths[2])
    own = own_launches(fmu_paths[2], base, corner_sets(nominal, tolerance))
    assert reported["sets"] == 9 and reported["method"] == "corners"
    assert reported["invalid"] == sum(not ok for _, ok in own)
    assert_worst_matches(reported, own, requirements)
    met = all(r.met(getattr(m, r.column)) for r in requirements for m, _ in own)
    worst_margin = min(r.margin(getattr(m, r.column)) for r in requirements for m, _ in own)
    if abs(worst_margin) > 2 * READ_OFF:  # away from the limit the verdicts agree
        assert reported["met"] == (met and all(ok for _, ok in own))


def test_monte_carlo_sets_are_uniform_in_the_box_and_seeded(fmu_paths):
    names = list(VARIED)
    draws = perturbations(names, 0.05, samples=400, seed=7)
    values = np.array([[d[n] for n in names] for d in draws])
    assert values.shape == (400, 3)
    assert values.min() >= 0.95 and values.max() <= 1.05
    # uniform: each quarter of the range holds about a quarter of the draws (binomial, 5 sigma)
    counts = np.histogram(values.ravel(), bins=4, range=(0.95, 1.05))[0]
    assert np.all(np.abs(counts - 300) < 5 * np.sqrt(1200 * 0.25 * 0.75))
    assert perturbations(names, 0.05, samples=400, seed=7) == draws
    assert perturbations(names, 0.05, samples=400, seed=8) != draws
    # and the worst case over them is the worst of the own launches of the same sets
    base = resolve(fmu_paths[2], "sim1")
    nominal = {"radial.stiffnessScale": 1.52, "tension.stiffnessScale": 1.18,
               "web.dragScale": 1.99}
    reported = worst_case(nominal, SPEC, samples=12, seed=3, base=base, fmu=fmu_paths[2])
    sets = [nominal] + [{n: nominal[n] * m[n] for n in names}
                        for m in perturbations(names, 0.05, samples=12, seed=3)]
    assert reported["method"] == "monte carlo" and reported["seed"] == 3
    assert reported["description"] == ("+-5 % on radial.stiffnessScale, tension.stiffnessScale, "
                                       "web.dragScale: the design and 12 Monte Carlo sets "
                                       "(uniform, seed 3)")
    assert_worst_matches(reported, own_launches(fmu_paths[2], base, sets),
                         [parse_requirement(t) for t in SPEC])


def test_a_toleranced_parameter_the_design_does_not_set_comes_from_the_base(fmu_paths):
    base = resolve(fmu_paths[2], "sim1")
    nominal = {"web.dragScale": 1.99}
    reported = worst_case(nominal, ["overshoot<10%"], parameters=["spider.mass"],
                          tolerance=0.1, base=base, fmu=fmu_paths[2])
    mass = 1.6e-6  # the FMU's start value (MODEL.md: m = 1.6 mg)
    assert reported["nominal"] == {"spider.mass": pytest.approx(mass)}
    own = own_launches(fmu_paths[2], base, [{**nominal, "spider.mass": mass * f}
                                           for f in (1.0, 0.9, 1.1)])
    assert_worst_matches(reported, own, [parse_requirement("overshoot<10%")])


def test_the_robust_answer_meets_every_requirement_at_each_own_corner(fmu_paths):
    """--robust on two parameters: the answer's own corner launches all meet the spec with the
    margin; the nominal answer of the same search does not (it sits on the boundary)."""
    base = resolve(fmu_paths[2], "sim1")
    requirements = [parse_requirement(t) for t in ("overshoot<15%", "rise<10ms")]
    axes = [Axis("radial.stiffnessScale", 0.5, 3.2, 1.0), Axis("web.dragScale", 0.5, 3.2, 1.0)]
    robust = design_to_spec(requirements, axes, base, fmu=fmu_paths[2], grid=4, workers=1,
                            robustness=Robustness(required=True))
    nominal = design_to_spec(requirements, axes, base, fmu=fmu_paths[2], grid=4, workers=1)
    assert robust.feasible and nominal.feasible
    assert robust.answer.distance > nominal.answer.distance
    corners = corner_sets(robust.answer.values, 0.05)
    for metrics, valid in own_launches(fmu_paths[2], base, corners):
        assert valid
        for r in requirements:
            value = getattr(metrics, r.column)
            assert r.met(value) and r.margin(value) >= DEFAULT_MARGIN - READ_OFF, (r.text, value)
    # the nominal answer's worst case is reported, and it misses: one of its corners fails
    assert not nominal.answer.worst_case["met"]
    own = own_launches(fmu_paths[2], base, corner_sets(nominal.answer.values, 0.05))
    assert any(not r.met(getattr(m, r.column)) for m, _ in own for r in requirements)
    assert_worst_matches(nominal.answer.worst_case, own, requirements)
    assert "in its worst case under +-5 % on radial.stiffnessScale, web.dragScale: the " \
           "design and its 4 corners is" in robust.sentence()
    assert nominal.worst_case_sentence().endswith(
        "not robust to +-5 % (--robust finds the nearest design that is)")


def test_design_robust_json_says_how_the_worst_case_was_evaluated(fmu_paths, capsys):
    argv = ["design", "--fmu", str(fmu_paths[2]), "--grid", "3", "--no-pareto", "--json",
            "--require", "overshoot<15%", "--require", "rise<10ms",
            "--vary", "radial.stiffnessScale=0.5:3.2", "--vary", "web.dragScale=0.5:3.2",
            "--robust", "--monte-carlo", "6", "--seed", "4", "--tolerance", "2%",
            "--map-grid", "2", "--workers", "1"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robustness"] == {
        "tolerance": 0.02, "parameters": ["radial.stiffnessScale", "web.dragScale"],
        "samples": 6, "seed": 4, "required": True,
        "description": "+-2 % on radial.stiffnessScale, web.dragScale: the design and 6 Monte "
                       "Carlo sets (uniform, seed 4)"}
    worst = out["answer"]["worst_case"]
    assert worst["met"] and worst["sets"] == 7 and worst["method"] == "monte carlo"
    base = resolve(fmu_paths[2], "sim1")
    names = ["radial.stiffnessScale", "web.dragScale"]
    sets = [out["answer"]["values"]] + [
        {n: out["answer"]["values"][n] * m[n] for n in names}
        for m in perturbations(names, 0.02, samples=6, seed=4)]
    assert_worst_matches(worst, own_launches(fmu_paths[2], base, sets),
                         [parse_requirement("overshoot<15%"), parse_requirement("rise<10ms")])


def test_the_worst_case_is_the_same_on_a_process_pool(fmu_paths):
    """Any executor of the sweep: a pool of 2 processes gives the inline sweep's worst case."""
    from slingctl.sweep import process_pool
    base = resolve(fmu_paths[2], "sim1")
    nominal = {"radial.stiffnessScale": 1.52, "web.dragScale": 1.99}
    inline = worst_case(nominal, SPEC, samples=5, seed=11, base=base, fmu=fmu_paths[2])
    with process_pool(2) as pool:
        pooled = worst_case(nominal, SPEC, samples=5, seed=11, base=base, fmu=fmu_paths[2],
                            executor=pool)
    assert pooled == inline
