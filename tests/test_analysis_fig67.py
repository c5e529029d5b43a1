"""The paper's Fig. 7 trends on the one-at-a-time sweep (quick grid: 0.01x-100x, 2 per decade,
plus 0.5x and 2x), never-settling runs reported as such, and the claims table."""

import math

import numpy as np
import pytest

from slingctl.analysis import claims, fig67


@pytest.fixture(scope="module")
def sweep(fmu_paths):
    frame, _ = fig67.sweep(fig67.multiples(quick=True))
    return frame


def family(frame, formulation, symbol):
    rows = frame[(frame.formulation == formulation) & (frame.parameter == symbol)
                 & (frame.multiple > 0)]
    return rows.sort_values("multiple")


FORMULATIONS = list(fig67.FORMULATIONS)


def test_grid_spans_the_papers_range_with_the_fig6_multiples():
    grid = fig67.multiples(quick=True)
    assert grid[0] == pytest.approx(0.01) and grid[-1] == pytest.approx(100.0)
    assert {0.1, 0.5, 1.0, 2.0, 10.0} <= set(np.round(grid, 9))


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_overshoot_rises_with_kr(sweep, formulation):
    overshoot = family(sweep, formulation, "Kr").overshoot.to_numpy()
    assert np.all(np.diff(overshoot) >= -1e-3)  # monotonic to 0.1 percentage point
    assert overshoot[0] < 0.01 and overshoot[-1] > 0.7


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_overshoot_falls_with_kt(sweep, formulation):
    overshoot = family(sweep, formulation, "Kt").overshoot.to_numpy()
    assert np.all(np.diff(overshoot) <= 1e-3)
    assert overshoot[0] - overshoot[-1] > 0.25


def test_overshoot_falls_with_cw_in_the_consistent_formulation(sweep):
    overshoot = family(sweep, "consistent", "Cw").overshoot.to_numpy()
    assert np.all(np.diff(overshoot) <= 1e-3)
    assert overshoot[0] > 0.5 and overshoot[-1] < 0.02


def test_overshoot_falls_with_cw_in_the_reference_while_the_spider_stays_on_the_web(sweep):
    # The reference x-drag is anti-damping (MODEL.md section 4): with much drag the x-motion
    # grows until the spider passes a radial anchor; those runs are flagged, and only there
    # does the overshoot come back.
    rows = family(sweep, "reference", "Cw")
    on_web = rows[~rows.left_web]
    assert np.all(np.diff(on_web.overshoot.to_numpy()) <= 1e-3)
    assert on_web.overshoot.iloc[0] > 0.5 and on_web.overshoot.iloc[-1] < 0.02
    off = rows[rows.left_web]
    assert len(off) and off.multiple.min() >= 5.0
    assert np.all(off.x_max > 0.03395)


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_classical_settling_minimum_over_cw_lies_near_the_reference(sweep, formulation):
    rows = family(sweep, formulation, "Cw")
    times = np.where(rows.settled, rows.settling_time_absolute, np.inf)
    best = rows.multiple.to_numpy()[np.argmin(times)]
    assert 1 / 3 <= best <= 3
    assert np.isfinite(times.min())


def test_runs_that_never_settle_are_reported_as_not_settled(sweep):
    weakest = family(sweep, "reference", "Kr").iloc[0]  # 0.01 x Kr: creeps towards rest
    assert weakest.multiple == pytest.approx(0.01)
    assert not weakest.settled and math.isnan(weakest.settling_time_absolute)
    assert not weakest.settled_paper and math.isnan(weakest.settling_time_paper)
    assert weakest.peak_time == pytest.approx(fig67.HORIZON)  # still rising at the horizon
    unsettled = sweep[~sweep.settled]
    assert unsettled.settling_time_absolute.isna().all()
    assert sweep[sweep.settled].settling_time_absolute.notna().all()


def test_kt_leaves_the_launch_before_the_rest_point_untouched(sweep):
    for formulation in FORMULATIONS:
        rows = sweep[(sweep.formulation == formulation) & (sweep.parameter == "Kt")]
        assert rows.deviation_before_crossing.max() < 1e-9
        assert np.ptp(rows.rise_time) < 1e-8


@pytest.fixture(scope="module")
def checked(sweep):
    return {entry["id"]: entry for entry in claims.evaluate(sweep)}


def test_every_claim_is_checked_for_both_formulations(checked):
    assert list(checked) == [claim.id for claim in claims.CLAIMS]
    for entry in checked.values():
        for formulation in FORMULATIONS:
            assert isinstance(entry[formulation]["holds"], bool)
            assert entry[formulation]["measured"]


@pytest.mark.parametrize("claim_id, formulation, holds", [
    ("Kr-7", "reference", True),       # overshoot 0 -> 80 % with Kr
    ("Kt-1", "reference", True),       # Kt does not affect the rise time
    ("Kt-1", "consistent", True),
    ("Kt-10", "reference", False),     # 30 % -> 8 % over Kt: the sweep ends near 3 %
    ("Cw-7", "reference", False),      # no overshoot above 10 Cw: the x-divergence
    ("Cw-7", "consistent", True),
    ("Cw-9-classical", "reference", True),
])
def test_claim_verdicts(checked, claim_id, formulation, holds):
    assert checked[claim_id][formulation]["holds"] is holds


def test_claims_markdown_lists_every_claim_with_its_verdicts(checked):
    text = claims.markdown(list(checked.values()))
    for claim_id in checked:
        assert f"| {claim_id} |" in text
    assert text.count("**holds**") + text.count("**does not hold**") == 2 * len(checked)
    assert "not settled" in checked["Kr-6-classical"]["reference"]["measured"]
