"""Seed splits and intervals, against values computed by hand here (no shared code path)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from arena.splits import SPLITS, draw_training_seed, split_of, split_seeds
from arena.stats import (Z95, cluster_variance_of_mean, crossed_bootstrap, crossed_bootstrap_difference,
                         mcnemar_exact, mean_interval, paired_difference, rate_interval, wilson_interval)


def wilson_by_hand(k: float, n: float, z: float = Z95) -> tuple[float, float]:
    """The textbook form (2np + z^2 +- z sqrt(z^2 + 4np(1-p))) / (2(n + z^2))."""
    p = k / n
    root = z * math.sqrt(z * z + 4 * n * p * (1 - p))
    return (2 * n * p + z * z - root) / (2 * (n + z * z)), (2 * n * p + z * z + root) / (2 * (n + z * z))


def test_the_splits_are_disjoint_and_name_every_seed():
    ranges = sorted(SPLITS.values())
    assert all(a[1] < b[0] for a, b in zip(ranges, ranges[1:]))
    assert split_seeds("test", 3) == [0, 1, 2] and split_seeds("tune", 2, offset=5) == [100_005, 100_006]
    assert split_of(0) == "test" and split_of(150_000) == "tune" and split_of(2**30) == "train"
    assert split_of(500_000) == "other"
    rng = np.random.default_rng(0)
    assert {split_of(draw_training_seed(rng)) for _ in range(1000)} == {"train"}
    with pytest.raises(ValueError, match="unknown seed split 'val'"):
        split_seeds("val", 3)
    with pytest.raises(ValueError, match="leave its range"):
        split_seeds("test", 10, offset=99_995)


def test_wilson_never_gives_zero_width_at_zero_or_one():
    low, high = wilson_interval(0, 400)
    assert low == 0.0 and high == pytest.approx(Z95**2 / (400 + Z95**2))  # 0.0095
    low, high = wilson_interval(400, 400)
    assert high == pytest.approx(1.0) and low == pytest.approx(1 - Z95**2 / (400 + Z95**2))
    for k, n in ((5, 20), (381, 400), (1, 3)):
        assert wilson_interval(k, n) == pytest.approx(wilson_by_hand(k, n))


def test_a_clustered_rate_widens_by_its_design_effect():
    # three episodes of two drives: (1, 1), (0, 0), (1, 0). Cluster sums 2, 0, 1 around 0.5 * 2:
    # residuals 1, -1, 0; variance 3/2 * 2 / 6^2 = 1/12, twice the binomial 0.25 / 6 = 1/24
    hits, episodes = [1, 1, 0, 0, 1, 0], [7, 7, 8, 8, 9, 9]
    assert cluster_variance_of_mean(hits, episodes) == pytest.approx(1 / 12)
    rate, low, high = rate_interval(hits, episodes)
    assert rate == 0.5 and (low, high) == pytest.approx(wilson_by_hand(1.5, 3))  # n_eff = 6 / 2
    assert (low, high) != pytest.approx(rate_interval(hits)[1:])  # unclustered: narrower
    assert rate_interval(hits)[1:] == pytest.approx(wilson_by_hand(3, 6))
    # drives that agree less within their episodes than chance: deff kept at 1, never narrower
    assert rate_interval([1, 0, 1, 0], [1, 1, 2, 2])[1:] == pytest.approx(wilson_by_hand(2, 4))


def test_a_clustered_mean_interval_by_hand():
    values, episodes = [1.0, 0.5, 0.0, 0.0], [1, 1, 2, 2]
    # cluster sums 1.5 and 0 around 0.375 * 2 = 0.75: residuals +-0.75; 2/1 * 1.125 / 16
    variance = 2 * (0.75**2 + 0.75**2) / 16
    mean, low, high = mean_interval(values, episodes)
    assert mean == 0.375 and (high - mean) == pytest.approx(Z95 * math.sqrt(variance))
    assert math.isnan(mean_interval([1.0, 0.0], [3, 3])[1])  # one episode: no interval


def test_mcnemar_exact_and_the_paired_difference():
    assert mcnemar_exact(0, 0) == 1.0 and mcnemar_exact(1, 0) == 1.0
    assert mcnemar_exact(5, 0) == pytest.approx(2 / 32)
    assert mcnemar_exact(2, 8) == pytest.approx(2 * (1 + 10 + 45) / 1024)  # P(X <= 2), X ~ Bin(10, 1/2), twice
    a = [1, 1, 0, 0, 1, 0]
    b = [0, 1, 0, 1, 0, 0]
    result = paired_difference(a, b, clusters=[1, 1, 2, 2, 3, 3])
    assert result["only_a"] == 2 and result["only_b"] == 1 and result["mcnemar_p"] == 1.0
    assert result["difference"] == pytest.approx(1 / 6)
    # differences per episode 1, -1, 1 around 1/6 * 2: residuals 2/3, -4/3, 2/3; 3/2 * (24/9) / 36
    assert result["high"] - result["difference"] == pytest.approx(Z95 * math.sqrt(1.5 * (24 / 9) / 36))
    with pytest.raises(ValueError, match="pair them first"):
        paired_difference([1, 0], [1])


def test_the_difference_of_two_recipes_keeps_the_shared_episodes_paired_and_each_recipes_seed_spread():
    rng = np.random.default_rng(2)
    episodes = rng.normal(0.0, 1.0, size=300)  # traffic that moves both recipes alike
    league, control = np.tile(episodes + 0.5, (4, 1)), np.tile(episodes, (6, 1))
    difference, low, high = crossed_bootstrap_difference(league, control)
    assert difference == pytest.approx(0.5) and low == pytest.approx(0.5) and high == pytest.approx(0.5)
    # unpaired, the episodes' spread would swamp a 0.5 gap: the pairing is what makes it exact here
    _, low_one, high_one = crossed_bootstrap(control)
    assert high_one - low_one > 0.1
    # each recipe's spread between its seeds widens the interval, and it is seeded
    apart = league + np.array([[-1.0], [-0.3], [0.3], [1.0]])
    difference, low, high = crossed_bootstrap_difference(apart, control)
    assert difference == pytest.approx(0.5) and low < 0.0 < 0.5 < high
    assert crossed_bootstrap_difference(apart, control) == (difference, low, high)
    with pytest.raises(ValueError, match="300 episodes against 299"):
        crossed_bootstrap_difference(league, control[:, 1:])
    with pytest.raises(ValueError, match="gaps"):
        crossed_bootstrap_difference(league, np.full((2, 300), np.nan))
