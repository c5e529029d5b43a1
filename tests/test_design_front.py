"""The launch/halt Pareto front merges designs whose objectives agree within the metrics'
accuracy (issue 25 item 9): synthetic fronts of distinct trade-offs, each copied with noise at
the metrics' accuracy and hidden among dominated designs, come back as exactly their distinct
trade-offs, each listing its copies."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from slingctl.design import DOMINANCE_RTOL, DesignPoint, front_summary, pareto_front

#: Relative noise of the copies: the metrics' worst error against the reference integration
#: (bench/bench_metric_accuracy.py: 3.9e-7), so two copies differ by at most 2 * NOISE < rtol.
NOISE = 3.9e-7


def _design(index: int, rise: float, settling: float) -> DesignPoint:
    values = {"web.dragScale": 1.0 + 0.01 * index}
    return DesignPoint(values, dict(values), 0.001 * index,
                       {"rise_time": rise, "settling_time_absolute": settling}, {"x": 1.0},
                       True, True)


@st.composite
def noisy_fronts(draw):
    """(designs, the trade-off each copies or -1 for a dominated one, the distinct count)."""
    k = draw(st.integers(1, 8))
    # distinct trade-offs: rise up, settling down, consecutive ones 1e-4 relative apart or more
    steps = draw(st.lists(st.floats(1e-4, 0.5), min_size=2 * k, max_size=2 * k))
    rise = 1e-3 * np.cumprod(1.0 + np.array(steps[:k]))
    settling = 0.2 / np.cumprod(1.0 + np.array(steps[k:]))
    copies = draw(st.lists(st.integers(1, 9), min_size=k, max_size=k))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    rows, source = [], []
    for j in range(k):
        for _ in range(copies[j]):
            noise = 1.0 + rng.uniform(-NOISE, NOISE, 2)
            rows.append((rise[j] * noise[0], settling[j] * noise[1]))
            source.append(j)
    for _ in range(draw(st.integers(0, 20))):  # dominated: worse than one trade-off in both
        j, worse = rng.integers(k), 1.0 + rng.uniform(1e-3, 1.0, 2)
        rows.append((rise[j] * worse[0], settling[j] * worse[1]))
        source.append(-1)
    order = rng.permutation(len(rows))
    designs = [_design(int(i), *rows[i]) for i in order]
    return designs, [source[i] for i in order], k


@settings(max_examples=100, deadline=None)
@given(noisy_fronts())
def test_ties_within_the_metrics_accuracy_are_one_front_design(case):
    designs, source, k = case
    reference = _design(10_000, 1.0, 1.0)  # far behind the front
    front = pareto_front(designs, reference, {"reference": reference})
    assert len(front.front) == k
    groups = [sorted(front.tied[i]) for i in front.front]
    for j in range(k):  # each trade-off's copies are exactly one group
        copies = sorted(i for i, s in enumerate(source) if s == j)
        assert copies in groups
    # every group lists its nearest design first, and the front counts ties one by one
    for i in front.front:
        assert front.tied[i][0] == i
        assert designs[i].distance == min(designs[g].distance for g in front.tied[i])
    assert front.non_dominated == sum(s >= 0 for s in source)
    assert front.dominated_by["reference"] == k
    assert front_summary(front).startswith(f"{k} distinct designs ({front.non_dominated} of "
                                           f"{len(designs) + 1} designs non-dominated")
    # the listed front designs are distinct beyond the tolerance in some objective
    best = front.objectives[front.order()]
    assert np.all(np.diff(best[:, 0]) > 0) and np.all(np.diff(best[:, 1]) < 0)
    assert np.all(np.diff(best[:, 0]) / best[1:, 0] > DOMINANCE_RTOL - 1e-12)


def test_a_grid_holding_the_reference_counts_it_once():
    reference = _design(0, 2e-3, 5e-3)
    grid = [_design(0, 2e-3 * (1 + 4e-5), 5e-3), _design(1, 3e-3, 4e-3)]
    assert grid[0].values == reference.values
    front = pareto_front(grid, reference, {})
    assert len(front.designs) == 2 and math.isclose(front.objectives[0, 0], 2e-3 * (1 + 4e-5))
