"""Tests of slingctl.rootlocus and `slingctl rlocus`: the locus equals linearise() at each
value, the zeta crossings are where linearise() says, the arrest y-mode follows sqrt(Kt/m),
the JSON and figure, and one-line errors for bad ranges."""

import json
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.image import imread

from slingctl.cli import main
from slingctl.linearise import linearise
from slingctl.parameters import resolve
from slingctl.rootlocus import poles_vs_parameter, root_locus

PARAMETER = "tension.stiffnessScale"
VALUES = np.geomspace(0.01, 100, 9)


@pytest.fixture(scope="module")
def locus(fmu_paths):
    return root_locus(PARAMETER, VALUES, base="sim1", fmu=fmu_paths[2])


def test_locus_poles_equal_linearise_at_each_value(fmu_paths, locus):
    for k, value in enumerate(VALUES):
        values = resolve(fmu_paths[2], "sim1", {PARAMETER: float(value)})
        points = {p.name: p for p in linearise(values, fmu=fmu_paths[2])}
        for name, poles in locus.poles.items():
            if name in points:
                np.testing.assert_array_equal(poles[k], points[name].poles)
                assert locus.zeta[name][k, 1] == points[name].mode("y").zeta
            else:
                assert np.all(np.isnan(poles[k]))


def test_plain_api_gives_the_same_poles(fmu_paths, locus):
    poles = poles_vs_parameter(PARAMETER, VALUES[:3], base="sim1", fmu=fmu_paths[2])
    for name in ("release", "above rest"):
        np.testing.assert_array_equal(poles[name], locus.poles[name][:3])


def test_arrest_y_mode_follows_the_tension_stiffness(locus):
    """Above the rest point on the axis only the tension line gives y-stiffness: wn = sqrt(Kt/m)
    with Kt = 0.04581 N/m x the scale (MODEL.md sections 3 and 7), to 1 % (the radials' share
    at 0.012 mm above rest is tiny)."""
    wn = locus.wn["above rest"][:, 1]
    expected = np.sqrt(0.04581 * VALUES / 1.6e-6)
    finite = np.isfinite(wn) & (locus.zeta["above rest"][:, 1] < 1.0)
    assert finite.sum() >= 6
    np.testing.assert_allclose(wn[finite], expected[finite], rtol=0.01)
    # the launch regime does not see the tension line at all
    release = locus.poles["release"]
    np.testing.assert_array_equal(release, np.broadcast_to(release[0], release.shape))


def test_zeta_crossings_are_where_linearise_puts_them(fmu_paths, locus):
    """Each exact crossing, fed back to linearise(), gives the level to 1e-4; the arrest
    y-mode's zeta = 0.5 crossing lies below the reference (a softer line, more damping)."""
    assert locus.crossings
    for c in locus.crossings:
        assert c.kind in ("exact", "jump")
        if c.kind == "jump":  # only the regime points move discontinuously
            assert c.point.startswith(("launch, ", "arrest, ")), c
            continue
        values = resolve(fmu_paths[2], "sim1", {PARAMETER: c.value})
        points = {p.name: p for p in linearise(values, fmu=fmu_paths[2])}
        mode = points[c.point].mode(c.axis)
        assert mode.zeta == pytest.approx(c.level, abs=1e-4), c
        np.testing.assert_array_equal(c.poles, mode.poles)
    half = [c for c in locus.crossings if (c.point, c.axis, c.level) == ("above rest", "y", 0.5)]
    assert len(half) == 1 and half[0].direction == "falling"
    # zeta of a fixed-drag oscillator scales as 1/sqrt(Kt): 0.224 at x1 reaches 0.5 near x0.2
    assert half[0].multiple == pytest.approx((0.224 / 0.5) ** 2, rel=0.05)
    assert "above rest y-mode reaches zeta = 0.5 at tension.stiffnessScale x 0.2" in \
        half[0].sentence(PARAMETER)


def test_rlocus_json_and_plot(fmu_paths, capsys, tmp_path):
    plot = tmp_path / "rl.png"
    assert main(["rlocus", "--fmu", str(fmu_paths[2]), "--vary", "web.dragScale=0.5:2:5",
                 "--point", "above rest", "--zeta", "0.3", "--json", "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameter"] == "web.dragScale" and len(out["values"]) == 5 and not out["log"]
    assert list(out["points"]) == ["above rest"]
    zeta = out["points"]["above rest"]["zeta"]["y"]
    assert all(b > a for a, b in zip(zeta, zeta[1:]))  # more drag, more damping
    assert [c["level"] for c in out["crossings"]] == [0.3]
    assert imread(plot).shape[1] > 500


@pytest.mark.parametrize("vary, message", [
    ("tension.stiffnessScale=-1:100", "outside its valid range"),
    ("tension.stiffnessScale=1:1e5", "outside its valid range"),
    ("radial.nope=1:2", "unknown parameter 'radial.nope'"),
    ("web.dragScale", "is not --vary NAME=LO:HI"),
    ("web.dragScale=2:1", "LO < HI"),
    ("formulation.trueTensionDirection=0:1", "not a real-valued parameter"),
])
def test_rlocus_bad_range_is_one_line_exit_2_nothing_written(fmu_paths, capsys, tmp_path, vary,
                                                             message):
    plot = tmp_path / "rl.png"
    assert main(["rlocus", "--fmu", str(fmu_paths[2]), "--vary", vary, "--plot",
                 str(plot)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1
    assert lines[0].startswith("slingctl rlocus: error: ") and message in lines[0]
    assert not plot.exists() and list(tmp_path.iterdir()) == []


def _printed_reference(out: str) -> dict:
    """The "reference design" block of `slingctl rlocus`: point -> (x zeta, x wn, y zeta,
    y wn) as printed, or None for a point the reference launch does not visit."""
    block = out.split("reference design", 1)[1].split("\n\n", 1)[0].splitlines()[1:]
    rows = {}
    for line in block:
        name, rest = line[2:26].strip(), line[26:]
        numbers = re.findall(r"zeta (\S+) wn (\S+)", rest)
        rows[name] = None if not numbers else tuple(v for pair in numbers for v in pair)
    return rows


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(low=st.sampled_from([0.3, 0.5, 0.8]), high=st.sampled_from([1.5, 2.0, 3.0]),
       reference=st.sampled_from([0.9, 1.0, 1.25]), n=st.sampled_from([2, 3]))
def test_the_printed_reference_design_is_the_reference(fmu_paths, capsys, low, high, reference,
                                                       n):
    """Whether or not the reference value lies on the grid, the "reference design" lines are
    linearise() at the reference value itself, and so is --json's reference_zeta/wn
    (issue 23 item 4: the grid value nearest the reference was printed)."""
    argv = ["rlocus", "--fmu", str(fmu_paths[2]), "--set", f"{PARAMETER}={reference}",
            "--vary", f"{PARAMETER}={low}:{high}:{n}", "--no-refine"]
    assert main(argv) == 0
    printed = _printed_reference(capsys.readouterr().out)
    assert main(argv + ["--json"]) == 0
    points_json = json.loads(capsys.readouterr().out)["points"]
    values = resolve(fmu_paths[2], "sim1", {PARAMETER: reference})
    points = {p.name: p for p in linearise(values, fmu=fmu_paths[2])}
    for name, point in points.items():
        x, y = point.mode("x"), point.mode("y")
        assert printed[name] == (f"{x.zeta:.3g}", f"{x.wn:.4g}", f"{y.zeta:.3g}", f"{y.wn:.4g}")
    for name, point in points.items():
        x, y = point.mode("x"), point.mode("y")
        assert points_json[name]["reference_zeta"] == {"x": x.zeta, "y": y.zeta}
        assert points_json[name]["reference_wn"] == {"x": x.wn, "y": y.wn}
    assert all(printed[name] is None for name in set(printed) - set(points))


def test_lesson_s_planes_are_true_to_scale_and_locus_labels_do_not_overlap(fmu_paths):
    """Issue 26 item 10: the lessons' s-planes had unequal axis scales (zeta rays distorted,
    wn circles as ellipses) and the root locus's crossing labels overlapped."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from slingctl import Simulator
    from slingctl.linearise import linearise
    from slingctl.controlfigures import root_locus_figure
    from slingctl.figures import poles_figure
    from slingctl.rootlocus import root_locus as locus_of
    locus = locus_of("tension.stiffnessScale", np.logspace(-1, 1, 9), base="sim2",
                       zeta_levels=(0.2, 0.5), fmu=fmu_paths[2])
    with Simulator(fmu_paths[2]) as sim:
        points = linearise(trajectory=sim.launch(preset="sim1"))
    for fig in (root_locus_figure(locus), poles_figure(points)):
        FigureCanvasAgg(fig).draw()
        ax = fig.axes[0]
        width, height = ax.get_window_extent().width, ax.get_window_extent().height
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert (width / (x1 - x0)) == pytest.approx(height / (y1 - y0), rel=1e-3)
    fig = root_locus_figure(locus)
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    boxes = [t.get_window_extent(renderer) for t in fig.axes[0].texts if "zeta=" in t.get_text()]
    assert len(boxes) >= 3
    for i, a in enumerate(boxes):
        assert not any(a.overlaps(b) for b in boxes[i + 1:])
