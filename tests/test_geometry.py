"""Footprint gaps and time-to-collision against hand-worked cases."""
from __future__ import annotations

import math

import numpy as np
import pytest

from arena.geometry import PathHistory, pair_gap_and_ttc


def test_follower_closing_in():
    # leader heading east at 10 m/s, front at x=0 (back at -5); follower front at -15 at 15 m/s
    gap, ttc = pair_gap_and_ttc((0.0, 0.0), 90.0, 10.0, (-15.0, 0.0), 90.0, 15.0)
    assert gap == pytest.approx(10.0)
    assert ttc == pytest.approx(2.0)


def test_opposing_lanes_pass_without_conflict():
    gap, ttc = pair_gap_and_ttc((0.0, 1.6), 90.0, 10.0, (20.0, -1.6), 270.0, 10.0)
    assert ttc == math.inf
    assert gap == pytest.approx(math.hypot(20.0, 3.2 - 0.3 * 1.8 * 2), rel=1e-6)  # bumper ends are 0.6 w wide


def test_crossing_paths_meet_in_a_second():
    # east-bound front at the origin, north-bound front 10 m south-east of it, both at 10 m/s
    gap, ttc = pair_gap_and_ttc((0.0, 0.0), 90.0, 10.0, (10.0, -10.0), 0.0, 10.0)
    assert ttc == pytest.approx(1.0)
    assert gap > 10.0


def test_overlap_is_gap_and_ttc_zero():
    gap, ttc = pair_gap_and_ttc((0.0, 0.0), 90.0, 10.0, (2.0, 0.5), 90.0, 10.0)
    assert gap == 0.0 and ttc == 0.0


def test_back_follows_the_driven_path_through_a_turn():
    """A car that drove north then turned east has its back on the northbound stretch."""
    paths = PathHistory(1)
    slots = np.array([0])
    path = [(0.0, y) for y in np.arange(-10.0, 0.01, 0.5)] + [(x, 0.0) for x in np.arange(0.5, 3.01, 0.5)]
    for x, y in path:
        paths.update(slots, np.array([[x, y, 5.0, 0.0]]), 0.1)
    from arena.geometry import back_point
    bx, by = back_point(0, 3.0, 0.0, 90.0, 5.0, paths.points, paths.count, paths.head)
    assert (bx, by) == pytest.approx((0.0, -2.0), abs=1e-6)


def test_the_env_step_kernel_is_closeness_then_minima_then_scoring():
    """PairMinima.add_step (the env's one call per step) gives the minima of closeness() fed to the
    minima kernel on its own, and per ego the largest arena.scoring.closeness over its exact pairs."""
    import numpy as np

    from arena.config import NearMissConfig
    from arena.geometry import PairMinima, _accumulate_minima
    from arena.scoring import closeness

    rng = np.random.default_rng(3)
    n = 8
    lengths, widths = np.full(n, 5.0), np.full(n, 1.8)
    slots = np.arange(n)
    rows, egos = np.array([0, 3]), np.array([1, 0])
    paths_a, paths_b = PathHistory(n), PathHistory(n)
    one, other = PairMinima(2, n), PairMinima(2, n)
    thresholds = NearMissConfig()
    state = np.column_stack([rng.uniform(-12, 12, n), rng.uniform(-12, 12, n), rng.uniform(0, 12, n),
                             rng.uniform(0, 360, n)])
    seen_exact, closest = 0, 0.0
    for step in range(30):
        state[:, 0] += np.sin(np.radians(state[:, 3])) * state[:, 2] * 0.1
        state[:, 1] += np.cos(np.radians(state[:, 3])) * state[:, 2] * 0.1
        for paths in (paths_a, paths_b):
            paths.update(slots, state, 0.1)
        gap, ttc, exact = paths_a.closeness(slots, state, lengths, widths, rows, 3.0, 0.1, 12.0)
        _accumulate_minima(egos, slots, gap, ttc, exact, step, one.minima, one.first_seen, one.min_gap)
        largest = other.add_step(paths_b, slots, state, lengths, widths, rows, egos, 3.0, 0.1, 12.0, step,
                                 thresholds.ttc_threshold_s, thresholds.gap_threshold_m)
        expected = [max([closeness(float(ttc[e, o]), float(gap[e, o]), thresholds) for o in np.flatnonzero(exact[e])],
                        default=0.0) for e in range(len(rows))]
        assert largest.tolist() == expected
        seen_exact, closest = seen_exact + int(exact.sum()), max([closest, *expected])
    assert np.array_equal(one.minima, other.minima) and np.array_equal(one.first_seen, other.first_seen)
    assert np.array_equal(one.min_gap, other.min_gap)
    assert seen_exact > 0 and closest > 0.0  # the case was not empty: some pair came near
