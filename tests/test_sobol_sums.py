"""The Sobol indices from running sums (slingctl.analysis.sobolsums) against SALib's own
sample and analysis on the same outputs: the sample bit for bit, the point estimates to
rounding, the streamed (Poisson) bootstrap intervals as wide as SALib's (multinomial) and
covering the analytic Ishigami indices as often; and sums that do not grow with the sample."""

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from SALib.analyze import sobol as salib_analyze
from SALib.sample import sobol as salib_sample

from slingctl.analysis import sobol
from slingctl.analysis.sobolsums import SobolSums
from slingctl.errors import SlingctlError
from test_analysis_sensitivity import ISHIGAMI, ishigami, ishigami_indices


def exact_ishigami():
    """Analytic S1 and ST of the three factors, concatenated."""
    exact = ishigami_indices()
    return np.r_[exact["S1"], exact["ST"]]


def problem(factors):
    return {"num_vars": len(factors), "names": [f.name for f in factors],
            "bounds": [f.bounds() for f in factors]}


def salib(factors, y, seed, resamples=200):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return salib_analyze.analyze(problem(factors), y, calc_second_order=False,
                                     num_resamples=resamples, seed=np.random.SeedSequence(seed))


factor_lists = st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(1e-3, 1e3), st.booleans()),
                        min_size=1, max_size=5).map(lambda specs: [
                            sobol.Factor(f"f{i}", f"f{i}", 1.0, 1.0 + width, log=True) if log
                            else sobol.Factor(f"f{i}", f"f{i}", low, low + width)
                            for i, (low, width, log) in enumerate(specs)])
seeds = st.integers(0, 2 ** 32 - 1)
sizes = st.integers(1, 8).map(lambda k: 2 ** k)


@settings(max_examples=40, deadline=None)
@given(factors=factor_lists, n=sizes, seed=seeds, block=st.integers(1, 300),
       start_block=st.integers(0, 3))
def test_the_sample_is_salibs_bit_for_bit_in_any_blocks(factors, n, seed, block, start_block):
    expected = salib_sample.sample(problem(factors), n, calc_second_order=False, seed=seed)
    for i, f in enumerate(factors):
        expected[:, i] = f.value(expected[:, i])
    np.testing.assert_array_equal(sobol.sample(factors, n, seed), expected)
    start = min(start_block * block, n - 1) // block * block
    blocks = list(sobol.sample_blocks(factors, n, seed, block=block, start=start))
    assert all(len(b) == block * (len(factors) + 2) for b in blocks[:-1])
    np.testing.assert_array_equal(np.vstack(blocks), expected[start * (len(factors) + 2):])


@settings(max_examples=40, deadline=None)
@given(factors=factor_lists, n=st.integers(3, 9).map(lambda k: 2 ** k), seed=seeds,
       offset=st.floats(-1e6, 1e6), scale=st.floats(1e-6, 1e6),
       weights=st.lists(st.floats(-2, 2), min_size=5, max_size=5),
       block=st.integers(1, 200))
def test_the_point_estimates_are_salibs_to_rounding(factors, n, seed, offset, scale, weights,
                                                    block):
    """Outputs of any level and scale, a nonlinear model, the sums taken in blocks of any size:
    the same to the rounding of the outputs (whose variation keeps about 16 - log10(offset /
    scale) digits)."""
    points = sobol.sample(factors, n, seed)
    unit = np.column_stack([(np.log10(points[:, i]) if f.log else points[:, i]) - f.bounds()[0]
                            for i, f in enumerate(factors)]) / np.ptp(
        [f.bounds() for f in factors], axis=1)
    y = offset + scale * (unit @ np.array(weights[:len(factors)]) + np.sin(3 * unit[:, 0])
                          * unit[:, -1] ** 2)
    expected = salib(factors, y, seed, resamples=2)
    sums = SobolSums(len(factors), 1, seed, resamples=2)
    per_point = len(factors) + 2
    for first in range(0, n, block):
        sums.add(y[first * per_point:(first + block) * per_point, None])
    got = sums.indices()
    rounding = 1e-10 + 1e3 * np.finfo(float).eps * abs(offset) / scale
    for kind in ("S1", "ST"):
        np.testing.assert_allclose(got[kind][0], expected[kind], rtol=rounding, atol=rounding)
    table = sobol.indices(factors, {"y": y}, seed)
    np.testing.assert_allclose(table.S1, expected["S1"], rtol=rounding, atol=rounding)


def iid_saltelli(rng, n, d=3):
    """A Saltelli sample of the Ishigami factors on independent uniform base points (its own
    construction: rows A, A with column i of B, B)."""
    base = rng.uniform(-math.pi, math.pi, size=(n, 2 * d))
    rows = [base[:, :d]] + [np.where(np.arange(d) == i, base[:, d:], base[:, :d])
                            for i in range(d)] + [base[:, d:]]
    return np.stack(rows, axis=1).reshape(-1, d)


def test_the_intervals_are_salibs_width_and_cover_the_analytic_indices_as_often():
    """The streamed Poisson bootstrap against SALib's multinomial one on the same outputs: on
    independent base points (where a bootstrap's 95 % is meant) both cover the analytic
    Ishigami indices in 90-98 % of 600 intervals, within 3 points of each other; on the
    scrambled Sobol sample (less variable than independent points) both cover at least 95 %
    and the half-widths agree within 30 %."""
    exact, ours, theirs = exact_ishigami(), [], []
    for seed in range(100):
        y = ishigami(iid_saltelli(np.random.default_rng(seed), 128))
        table, reference = sobol.indices(ISHIGAMI, {"y": y}, seed), salib(ISHIGAMI, y, seed)
        ours.append(np.abs(np.r_[table.S1, table.ST] - exact) <= np.r_[table.S1_conf,
                                                                        table.ST_conf])
        theirs.append(np.abs(np.r_[reference["S1"], reference["ST"]] - exact)
                      <= np.r_[reference["S1_conf"], reference["ST_conf"]])
    assert 0.90 <= np.mean(ours) <= 0.98 and abs(np.mean(ours) - np.mean(theirs)) <= 0.03
    ratios, covered = [], []
    for seed in range(10):
        y = ishigami(sobol.sample(ISHIGAMI, 512, seed))
        table, reference = sobol.indices(ISHIGAMI, {"y": y}, seed), salib(ISHIGAMI, y, seed)
        half = np.r_[table.S1_conf, table.ST_conf]
        ratios.append(half / np.r_[reference["S1_conf"], reference["ST_conf"]])
        covered.append(np.abs(np.r_[table.S1, table.ST] - exact) <= half)
    assert np.mean(covered) >= 0.95
    assert 0.7 <= np.min(ratios) and np.max(ratios) <= 1.3


def test_the_sums_hold_the_same_numbers_for_any_number_of_launches():
    """What the client keeps of a study does not grow with it: the sums after 1 block and
    after 64 hold as many values."""
    rng = np.random.default_rng(0)
    sums = SobolSums(3, 2, seed=4)
    sums.add(rng.normal(size=(512 * 5, 2)))
    held = sums.stored_values
    for _ in range(63):
        sums.add(rng.normal(size=(512 * 5, 2)))
    assert sums.stored_values == held and sums.points == 64 * 512


def test_the_sums_survive_their_record_bit_for_bit():
    rng = np.random.default_rng(1)
    sums = SobolSums(2, 3, seed=9, resamples=17)
    sums.add(rng.normal(size=(40, 3)))
    again = SobolSums.from_record(json.loads(json.dumps(sums.record())))
    block = rng.normal(size=(20, 3))
    sums.add(block)
    again.add(block)
    np.testing.assert_array_equal(again.sums, sums.sums)
    assert again.indices().keys() == sums.indices().keys()


def test_an_output_that_does_not_vary_has_no_indices():
    sums = SobolSums(2, 2, seed=0)
    sums.add(np.column_stack([np.full(40, 3.0), np.arange(40.0) % 7]))
    result = sums.indices()
    assert np.isnan(result["S1"][0]).all() and np.isnan(result["ST_conf"][0]).all()
    assert np.isfinite(result["S1"][1]).all()


@pytest.mark.parametrize("values, message", [
    (np.ones((7, 2)), "whole base points of 4 rows and 2 columns"),
    (np.full((8, 2), np.nan), "undefined values"),
])
def test_a_bad_block_is_refused(values, message):
    with pytest.raises(SlingctlError, match=message):
        SobolSums(2, 2).add(values)
