"""The design `slingctl design` prints is a design the user can type back: its printed values,
launched here on a finer grid through the Simulator and again through `slingctl metrics`,
meet every requirement with the margin asked for (issue 23 item 2); and the README's section on
the command says what the command computes (its every number is checked against a run of the
README's own command)."""

import contextlib
import io
import itertools
import json
import re
import shlex

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slingctl.cli import main
from slingctl.design import Axis, design_to_spec
from slingctl.metrics import step_metrics
from slingctl.parameters import resolve
from slingctl.requirements import DEFAULT_MARGIN, parse_requirement
from slingctl.simulator import Simulator
from slingctl.sweep import run_sweep
from slingctl.validity import check_launch

from conftest import ROOT

README = ROOT / "README.md"
#: Independent launches read the metrics on this grid (the design reads them on 0.1 ms).
FINE_INTERVAL = 2e-5
#: How much a margin may differ between the design's 0.1 ms grid and the fine grid (the read-off
#: error of the 0.1 ms grid is below 4e-5 of each metric).
READ_OFF = 1e-4


def printed_values(sentence: str) -> dict:
    """The parameter values a design sentence names before its distance: ``NAME = VALUE`` (the
    old ``NAME x VALUE`` too, so that a test of the old output fails on its numbers)."""
    head = sentence.split(" decades from", 1)[0]
    return {name: float(value)
            for name, value in re.findall(r"([a-z]\w*\.\w+) (?:=|x) ([-+\d.eE]+)", head)}


def launched_metrics(fmu, values):
    """Metrics and validity of one launch read without the design or sweep code: a fine grid,
    the rest point as final value, interpolated."""
    with Simulator(fmu) as sim:
        trajectory = sim.launch(values, stop_time=0.2, output_interval=FINE_INTERVAL)
        metrics = step_metrics(trajectory.time, trajectory.y, final_value=0.0,
                               t0=trajectory.release_time, convention="interpolated")
        return metrics, check_launch(trajectory, sim.variables)


def assert_meets(requirements, metrics, margin):
    for r in requirements:
        value = getattr(metrics, r.column)
        assert r.met(value), f"{r.text}: the printed design reaches {value!r}"
        assert r.margin(value) >= margin - READ_OFF, f"{r.text}: margin {r.margin(value)}"


def readme_design_command() -> list[str]:
    """The `slingctl design` command of the README's design section, as argv."""
    text = README.read_text(encoding="utf-8")
    block = re.search(r"```bash\n(slingctl design --require.*?)\n```", text, re.S).group(1)
    first = block.split("\nslingctl ", 1)[0].replace("\\\n", " ")
    return shlex.split(first)[1:]


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def readme_run(fmu_paths, tmp_path_factory):
    """The README's design command (figures into a temporary folder): (argv, stdout, stderr)."""
    folder = tmp_path_factory.mktemp("design")
    argv = [str(folder / a.split("/")[-1]) if a.startswith("docs/") else a
            for a in readme_design_command()] + ["--fmu", str(fmu_paths[2])]
    status, out, err = _run(argv)
    assert status == 0, err
    return argv, out, err


def test_the_printed_design_typed_back_meets_every_requirement(fmu_paths, readme_run):
    argv, out, _ = readme_run
    requirements = [parse_requirement(argv[k + 1]) for k, a in enumerate(argv)
                    if a == "--require"]
    sentence = out.splitlines()[0]
    values = printed_values(sentence)
    assert set(values) == {"radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale"}
    base = resolve(fmu_paths[2], "sim1")
    metrics, validity = launched_metrics(fmu_paths[2], {**base, **values})
    assert validity.valid
    assert_meets(requirements, metrics, DEFAULT_MARGIN)
    # the metrics the sentence states are those of the printed design, to their digits, led by
    # the 2 % settling time beside the +-1 body-length one
    stated = dict(re.findall(r"(overshoot|settling_abs|settling_rel|rise) ([\d.]+) (?:%|ms)",
                             sentence))
    assert re.search(r"decades from the reference; settling_rel [\d.]+ ms to the 2 % band, "
                     r"settling_abs [\d.]+ ms to \+-1 body length, overshoot", sentence)
    assert float(stated["overshoot"]) == pytest.approx(100 * metrics.overshoot, abs=0.006)
    assert float(stated["settling_abs"]) == pytest.approx(1e3 * metrics.settling_time_absolute,
                                                          abs=0.006)
    assert float(stated["settling_rel"]) == pytest.approx(1e3 * metrics.settling_time_relative,
                                                          abs=0.006)
    assert float(stated["rise"]) == pytest.approx(1e3 * metrics.rise_time, abs=6e-4)
    # and the `slingctl metrics` line it prints reproduces it through the CLI
    again = next(line for line in out.splitlines() if line.startswith("launch it again: "))
    command = shlex.split(again.removeprefix("launch it again: ").split(" (")[0])
    status, text, _ = _run(command[1:] + ["--fmu", str(fmu_paths[2]), "--json"])
    assert status == 0
    reported = json.loads(text)["model"]["interpolated"]
    for r in requirements:
        assert r.met(reported[r.column]) and r.margin(reported[r.column]) >= DEFAULT_MARGIN


def corner_sets(values, tolerance=0.05):
    """The design and its 2**n corners of +-tolerance (the last name varying fastest)."""
    names = list(values)
    return [dict(values)] + [{n: values[n] * (1 + s * tolerance) for n, s in zip(names, signs)}
                             for signs in itertools.product((-1, 1), repeat=len(names))]


def corner_metrics(fmu, values, tolerance=0.05, base=None):
    """(metrics, validity) of the design and its corners, launched here one by one over `base`
    (default Simulation 1)."""
    base = resolve(fmu, "sim1") if base is None else base
    return [launched_metrics(fmu, {**base, **v}) for v in corner_sets(values, tolerance)]


def test_the_printed_worst_case_is_the_worst_own_corner(fmu_paths, readme_run):
    """The worst-case line under the answer: each requirement's worst value over the design and
    its 8 corners of +-5 %, launched here, to its printed digits; and the README says it."""
    _, out, _ = readme_run
    values = printed_values(out.splitlines()[0])
    line = out.splitlines()[1]
    assert line.startswith("worst case under +-5 % on radial.stiffnessScale, "
                           "tension.stiffnessScale, web.dragScale: the design and its 8 corners")
    own = corner_metrics(fmu_paths[2], values)
    assert all(validity.valid for _, validity in own)
    overshoot, settling, rise = _numbers(r"overshoot ([\d.]+) % \(missed.*settling_abs ([\d.]+) "
                                         r"ms \(met\), rise ([\d.]+) ms \(missed", line)
    assert float(overshoot) == pytest.approx(max(100 * m.overshoot for m, _ in own), abs=0.06)
    assert float(settling) == pytest.approx(max(1e3 * m.settling_time_absolute for m, _ in own),
                                            abs=0.006)
    assert float(rise) == pytest.approx(max(1e3 * m.rise_time for m, _ in own), abs=0.006)
    assert line.endswith("not robust to +-5 % (--robust finds the nearest design that is)")
    readme = " ".join(README.read_text(encoding="utf-8").split())
    assert (f"the worst case overshoots by {overshoot} % (stiffer radials, softer tension, less "
            f"drag) and rises in {rise} ms (the opposite corner)") in readme
    # the corner it names is the own worst one: stiffer radials, softer tension, less drag
    at = dict(re.findall(r"([a-z]\w*\.\w+) x ([\d.]+)", line.split("overshoot", 1)[1]
                         .split("settling_abs", 1)[0]))
    signs = list(itertools.product((-1, 1), repeat=3))
    worst = max(range(1, 9), key=lambda k: own[k][0].overshoot)
    assert at == {name: f"{1 + 0.05 * sign:.4g}" for name, sign in zip(values, signs[worst - 1])}
    assert at == {"radial.stiffnessScale": "1.05", "tension.stiffnessScale": "0.95",
                  "web.dragScale": "0.95"}


def test_the_readme_robust_design_meets_the_spec_at_every_corner(fmu_paths):
    """The README's `--robust` answer, launched here with its 8 corners of +-5 %: every launch
    meets every requirement with the margin, and the worst values are the README's."""
    readme = " ".join(README.read_text(encoding="utf-8").split())
    kr, kt, cw, decades, overshoot, settling, rise = (float(v) for v in _numbers(
        r"and finds \*\*radial stiffness × ([\d.]+), tension × ([\d.]+), drag × ([\d.]+)\*\* "
        r"\(([\d.]+) decades; worst case overshoot ([\d.]+) %, settling ([\d.]+) ms, rise "
        r"([\d.]+) ms\)", readme))
    values = {"radial.stiffnessScale": kr, "tension.stiffnessScale": kt, "web.dragScale": cw}
    assert decades == pytest.approx(np.linalg.norm(np.log10([kr, kt, cw])), abs=5e-4)
    own = corner_metrics(fmu_paths[2], values)
    requirements = [parse_requirement(t) for t in ("overshoot<10%", "settling_abs<40ms",
                                                   "rise<10ms")]
    for metrics, validity in own:
        assert validity.valid
        assert_meets(requirements, metrics, DEFAULT_MARGIN)
    assert overshoot == pytest.approx(max(100 * m.overshoot for m, _ in own), abs=6e-4)
    assert settling == pytest.approx(max(1e3 * m.settling_time_absolute for m, _ in own),
                                     abs=0.006)
    assert rise == pytest.approx(max(1e3 * m.rise_time for m, _ in own), abs=0.006)


def _numbers(pattern, text):
    match = re.search(pattern, text)
    assert match, f"not found: {pattern}"
    return match.groups()


def test_the_readme_states_what_the_command_computes(readme_run):
    _, out, _ = readme_run
    readme = " ".join(README.read_text(encoding="utf-8").split())
    lines = out.splitlines()
    sentence = lines[0]
    kr, kt, cw, decades, settling_rel, settling, overshoot, rise = _numbers(
        r"radial stiffness × ([\d.]+), tension × ([\d.]+), drag × ([\d.]+)\*\* \(([\d.]+) "
        r"decades from the reference; settling ([\d.]+) ms into 2 % of the step, ([\d.]+) ms "
        r"into ±1 body length, overshoot ([\d.]+) %, rise ([\d.]+) ms;", readme)
    values = printed_values(sentence)
    assert [float(kr), float(kt), float(cw)] == [values["radial.stiffnessScale"],
                                                 values["tension.stiffnessScale"],
                                                 values["web.dragScale"]]
    assert f"({decades} decades from the reference; settling_rel {settling_rel} ms to the 2 % " \
           f"band, settling_abs {settling} ms to +-1 body length, overshoot {overshoot} %, " \
           f"rise {rise} ms;" in sentence
    ref_overshoot, ref_settling = _numbers(
        r"the reference overshoots by ([\d.]+) % and settles in ([\d.]+) ms", readme)
    assert (f"reference design: overshoot {ref_overshoot} % (missed), settling_abs "
            f"{ref_settling} ms (missed)") in out
    valid, front, distinct, *ends = _numbers(
        r"of the (\d+) valid grid designs with a rise and a settling time, (\d+) are "
        r"non-dominated, and they are (\d+) distinct designs \(rise ([\d.]+) ms / settling "
        r"([\d.]+) ms to rise ([\d.]+) ms / settling ([\d.]+) ms\)", readme)
    assert f"{distinct} distinct designs ({front} of {valid} designs non-dominated; times that " \
           f"agree within 1e-06 relative, the metrics' accuracy, are one design)" in out
    rows = [tuple(float(v) for v in re.findall(r"(?:rise|settling) +([\d.]+) ms", line))
            for line in lines if line.startswith("  rise ")]
    assert len(rows) == int(distinct)
    assert [f"{v:.3g}" for v in (*rows[0], *rows[-1])] == ends
    ties, low, high = _numbers(r"the fastest halt is (\d+) designs that differ only in tension "
                               r"\(([\d.]+)–([\d.]+) ×\)", readme)
    fastest_halt = [line for line in lines if line.startswith("  rise ")][-1]
    assert fastest_halt.endswith(f"({ties} designs tied within 1e-06, tension.stiffnessScale "
                                 f"{low} to {high})")
    placed = _numbers(
        r"The reference \(([\d.]+) ms, ([\d.]+) ms\), Simulation 2 \(([\d.]+) ms, ([\d.]+) "
        r"ms\), the design fitted to the field recording \(`slingctl/analysis/fit.py`: "
        r"([\d.]+) ms, ([\d.]+) ms\) and the design found \(([\d.]+) ms, ([\d.]+) ms\) are all "
        r"dominated, by (\d+), (\d+), (\d+) and (\d+) of the (\d+) distinct front designs",
        readme)
    for k, name in enumerate(("reference", "Simulation 2", "field fit",
                              "nearest feasible design")):
        assert (f"  {name}: rise {placed[2 * k]} ms, settling {placed[2 * k + 1]} ms, "
                f"dominated by {placed[8 + k]} of the {placed[12]} distinct front designs") in lines


def test_no_design_nearer_than_the_readme_says_meets_the_spec(fmu_paths, tmp_path):
    """The README: "3,000 random designs nearer than 0.355 decades are all infeasible" (uniform
    in the ball of log multiples; here not even without a margin)."""
    readme = " ".join(README.read_text(encoding="utf-8").split())
    count, radius = _numbers(r"([\d,]+) random designs nearer than ([\d.]+) decades are all "
                             r"infeasible", readme)
    n, radius = int(count.replace(",", "")), float(radius)
    rng = np.random.default_rng(23)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    z = direction * radius * rng.random((n, 1)) ** (1 / 3)
    names = ("radial.stiffnessScale", "tension.stiffnessScale", "web.dragScale")
    sets = [dict(zip(names, (10.0 ** row).tolist())) for row in z]
    requirements = [parse_requirement(t) for t in ("overshoot<10%", "settling_abs<40ms",
                                                   "rise<10ms")]
    frame = run_sweep(sets, output=tmp_path / "near.csv", base="sim1", workers=2, progress=False,
                      fmu=fmu_paths[2]).to_dataframe()
    assert len(frame) == n and (frame.status == "ok").all()
    met = np.ones(n, dtype=bool)
    for r in requirements:
        met &= np.array([r.met(v) for v in frame[r.column]])
    assert not met.any(), f"{met.sum()} of {n} random designs meet the specification"


@settings(max_examples=5, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(overshoot=st.floats(5.0, 20.0), rise=st.floats(8.0, 12.0), settling=st.floats(15.0, 60.0),
       margin=st.sampled_from([0.0, 0.005, 0.02]))
def test_any_printed_design_meets_its_spec_with_its_margin(fmu_paths, overshoot, rise, settling,
                                                          margin):
    """For random specifications and margins over two parameters: the design the sentence
    prints, launched on a finer grid, meets every requirement with the margin."""
    requirements = [parse_requirement(t) for t in (f"overshoot<{overshoot:.2f}%",
                                                   f"rise<{rise:.2f}ms",
                                                   f"settling_abs<{settling:.1f}ms")]
    base = resolve(fmu_paths[2], "sim1")
    axes = [Axis("radial.stiffnessScale", 0.3, 3.0, 1.0), Axis("web.dragScale", 0.3, 3.0, 1.0)]
    result = design_to_spec(requirements, axes, base, fmu=fmu_paths[2], grid=4, workers=1,
                            margin=margin)
    sentence = result.sentence()
    if result.reference.feasible:
        assert sentence.startswith("the reference design already meets")
        metrics, _ = launched_metrics(fmu_paths[2], base)
        assert_meets(requirements, metrics, margin)
        return
    if not result.feasible:
        assert sentence.startswith("no design in the ranges")
        return
    values = printed_values(sentence)
    assert values == result.answer.values  # the sentence prints every digit launched
    metrics, validity = launched_metrics(fmu_paths[2], {**base, **values})
    assert validity.valid
    assert_meets(requirements, metrics, margin)
    assert f"margin of {margin * 100:g} %" in sentence
