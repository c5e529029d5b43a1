"""Monte Carlo of a closed loop over the web's tolerances (issue 27 item 6).

A Monte Carlo of 20 sets of the closed-loop design: the sets are the uniform draws made here
again, each row is the co-simulation of its set (libcosim running that set's SSP for the
worst one, the closedloop command's own co-simulation for the nominal), the summary follows
from the rows by numpy and the Wilson formula, a Dask cluster gives the same rows, and the
command reports it; bad input is one line, exit 2, nothing written.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from fmpy import read_model_description
from hypothesis import given, settings, strategies as st

from slingctl import closedloop as cl
from slingctl import parameters as params
from slingctl import robustness as rb
from slingctl.cli import main
from slingctl.requirements import parse_requirement
from slingctl.ssp import read_ssp, write_ssp
from test_closedloop import run_libcosim

STEP = cl.SAMPLE_PERIOD
STOP = 0.2
SAMPLES = 20
REQUIREMENTS = ["overshoot<10%", "settling_abs<60ms"]


@pytest.fixture(scope="module")
def loop(fmu_paths):
    values = params.resolve(fmu_paths[2], "sim1")
    return cl.system(values, cl.design(values).controller_parameters())


@pytest.fixture(scope="module")
def mc(loop):
    return rb.monte_carlo(loop, samples=SAMPLES, step=STEP, stop_time=STOP,
                          requirements=REQUIREMENTS)


def test_the_sets_are_uniform_draws_around_the_fmus_values(mc, fmu_paths):
    md = read_model_description(str(fmu_paths[2]))
    start = {v.name: float(v.start) for v in md.modelVariables if v.name in rb.DEFAULT_TOLERANCED}
    draws = np.random.default_rng(0).uniform(0.95, 1.05, (SAMPLES, len(rb.DEFAULT_TOLERANCED)))
    assert len(mc["rows"]) == SAMPLES + 1 and mc["sets"] == SAMPLES + 1
    assert mc["rows"][0]["values"] == start
    for row, draw in zip(mc["rows"][1:], draws):
        for name, m in zip(rb.DEFAULT_TOLERANCED, draw):
            assert row["values"][name] == pytest.approx(start[name] * m, rel=1e-15)
            assert row["multipliers"][name] == pytest.approx(m, rel=1e-12)


def test_each_row_is_the_co_simulation_of_its_set(mc, loop, tmp_path):
    """The worst set's SSP in libcosim gives its row's metrics; the nominal row is the
    closedloop command's co-simulation of the nominal loop."""
    worst = mc["rows"][mc["worst"]["overshoot<10%"]["set"]]
    web = {**loop.component("web").parameters, **worst["values"]}
    controller = loop.component("controller").parameters
    ssp = write_ssp(tmp_path / "worst.ssp", cl.system(web, controller))
    rows = run_libcosim(ssp)
    t = STEP * np.arange(len(rows) + 1)
    y = np.r_[-0.012, rows[:, 0]]
    line = np.r_[0.0, rows[:, 2]]
    theirs = cl.achieved(t, y, line, 1.75e-3, sample_period=STEP,
                         limits=cl.Limits.of(controller))
    for metric in ("overshoot", "settling_time_absolute", "rise_time", "time_at_travel_limit"):
        assert getattr(theirs, metric) == pytest.approx(worst[metric], abs=1e-9), metric
    nominal = cl.co_simulate(read_ssp(write_ssp(tmp_path / "nominal.ssp", loop),
                                      tmp_path / "nominal"), STEP, STOP).achieved["closed"]
    assert mc["rows"][0]["overshoot"] == pytest.approx(nominal.overshoot, abs=1e-12)


def wilson(k, n, z=1.959963984540054):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def test_the_summary_follows_from_the_rows(mc):
    rows = mc["rows"]
    overshoot = np.array([r["overshoot"] for r in rows])
    settling = np.array([r["settling_time_absolute"] for r in rows])
    d = mc["distribution"]["overshoot"]
    assert d["count"] == SAMPLES and d["max"] == overshoot[1:].max()
    assert d["q50"] == pytest.approx(np.median(overshoot[1:]), rel=1e-12)
    assert d["q95"] == pytest.approx(np.percentile(overshoot[1:], 95), rel=1e-12)
    assert mc["worst"]["overshoot<10%"]["set"] == int(np.argmax(overshoot))
    assert mc["worst"]["settling_abs<60ms"]["value"] == settling.max()
    meeting = int(np.sum((overshoot[1:] < 0.10) & (settling[1:] < 0.060)))
    share = mc["share_meeting"]
    assert share["meeting"] == meeting and share["sets"] == SAMPLES
    np.testing.assert_allclose(share["ci95"], wilson(meeting, SAMPLES), rtol=1e-9)
    assert mc["met"] == bool(np.all(overshoot < 0.10) and np.all(settling < 0.060))
    print(f"Monte Carlo of {SAMPLES}: overshoot {overshoot[0]:.2%} nominal, median "
          f"{d['q50']:.2%}, worst {overshoot.max():.2%}; {meeting} of {SAMPLES} meet both")


@settings(max_examples=30, deadline=None)
@given(values=st.lists(st.one_of(st.floats(0.0, 0.3), st.just(math.nan)), min_size=1,
                       max_size=40),
       failed=st.integers(0, 3))
def test_distribution_and_share_against_numpy(values, failed):
    rows = [{"status": "ok", "overshoot": v} for v in values] + [
        {"status": "failed", "error": "x"}] * failed
    d = rb.distribution(rows, "overshoot")
    finite = np.array([v for v in values if math.isfinite(v)])
    assert d["count"] == finite.size and d["missing"] == len(rows) - finite.size
    if finite.size:
        assert d["q05"] == pytest.approx(np.quantile(finite, 0.05), rel=1e-12, abs=1e-15)
        assert d["mean"] == pytest.approx(finite.mean(), rel=1e-12, abs=1e-15)
    else:
        assert math.isnan(d["q50"])
    share = rb.share_meeting(rows, [parse_requirement("overshoot<10%")])
    k = int(np.sum(finite < 0.10))
    assert share["meeting"] == k and share["sets"] == len(rows)
    np.testing.assert_allclose(share["ci95"], wilson(k, len(rows)), rtol=1e-9, atol=1e-12)


def test_a_dask_cluster_gives_the_inline_rows(mc, loop):
    from slingctl.sweep import dask_client
    with dask_client(local_workers=1) as client:
        on_dask = rb.monte_carlo(loop, samples=3, step=STEP, stop_time=STOP,
                                 requirements=REQUIREMENTS, executor=client)
    assert on_dask["rows"] == mc["rows"][:4]


def test_the_command_reports_the_monte_carlo(mc, fmu_paths, capsys, tmp_path):
    png = tmp_path / "mc.png"
    argv = ["closedloop", "--monte-carlo", "3", "--json", "--distribution-figure", str(png),
            *(x for r in REQUIREMENTS for x in ("--require", r))]
    assert main(argv) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert captured.err == ""   # --json: no progress either
    assert out["monte_carlo"]["rows"] == json.loads(json.dumps(mc["rows"][:4]))
    assert out["monte_carlo"]["parameters"] == list(rb.DEFAULT_TOLERANCED)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["closedloop", "--monte-carlo", "3", "--stop-time", "0.1"]) == 0
    printed = capsys.readouterr().out
    assert "Monte Carlo: +-5 % on spider.mass" in printed and "meeting every requirement" in printed


@pytest.mark.parametrize("argv, words", [
    (["--monte-carlo", "2", "--tolerance-on", "radial.Ee"], "radial.Ee"),
    (["--monte-carlo", "2", "--tolerance-on", "formulation.trueTensionDirection"],
     "only real parameters"),
    (["--monte-carlo", "2", "--require", "undershoot<1%"], "not undershoot"),
    (["--monte-carlo", "-1"], "0 or more"),
    (["--workers", "2"], "without --monte-carlo N")])
def test_bad_monte_carlo_input_is_one_line_exit_2_nothing_written(fmu_paths, capsys, tmp_path,
                                                                  argv, words):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    writes = ["--ssp", str(out_dir / "x.ssp"), "--figure", str(out_dir / "x.png"),
              "--distribution-figure", str(out_dir / "mc.png")]
    assert main(["closedloop", "--stop-time", "0.05", *argv, *writes]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert lines[-1].startswith("slingctl closedloop: error: ") and words in lines[-1], \
        captured.err
    assert captured.out == "" and list(out_dir.iterdir()) == []
