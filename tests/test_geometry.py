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
    """PairMinima.add_step (the env's one call per step) records the paths as PathHistory.update
    does, gives the minima of closeness() fed to the minima kernel on its own, and per ego the
    largest arena.scoring.closeness over its exact pairs."""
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
    thresholds = NearMissConfig()
    settings = dict(horizon_s=3.0, resolution_s=0.1, exact_below_m=12.0, ttc_threshold_s=thresholds.ttc_threshold_s,
                    gap_threshold_m=thresholds.gap_threshold_m, step_s=0.1)
    one, other = PairMinima(2, n, **settings), PairMinima(2, n, **settings)
    state = np.column_stack([rng.uniform(-12, 12, n), rng.uniform(-12, 12, n), rng.uniform(0, 12, n),
                             rng.uniform(0, 360, n)])
    seen_exact, closest = 0, 0.0
    for step in range(30):
        state[:, 0] += np.sin(np.radians(state[:, 3])) * state[:, 2] * 0.1
        state[:, 1] += np.cos(np.radians(state[:, 3])) * state[:, 2] * 0.1
        paths_a.update(slots, state, 0.1)  # add_step records paths_b's fronts itself
        gap, ttc, exact = paths_a.closeness(slots, state, lengths, widths, rows, 3.0, 0.1, 12.0)
        _accumulate_minima(egos, slots, gap, ttc, exact, step, one.minima, one.first_seen, one.min_gap)
        largest = other.add_step(paths_b, slots, state, lengths, widths, rows, egos, step)
        assert np.array_equal(paths_a.points, paths_b.points) and np.array_equal(paths_a.head, paths_b.head)
        expected = [max([closeness(float(ttc[e, o]), float(gap[e, o]), thresholds) for o in np.flatnonzero(exact[e])],
                        default=0.0) for e in range(len(rows))]
        assert largest.tolist() == expected
        seen_exact, closest = seen_exact + int(exact.sum()), max([closest, *expected])
    assert np.array_equal(one.minima, other.minima) and np.array_equal(one.first_seen, other.first_seen)
    assert np.array_equal(one.min_gap, other.min_gap)
    assert seen_exact > 0 and closest > 0.0  # the case was not empty: some pair came near


def _plain_polygon_gap(a, b) -> float:
    """The gap as the minimum over every vertex-edge distance, with no shortcut (the reference)."""
    from arena.geometry import _point_segment, polygons_overlap

    if polygons_overlap(a, b):
        return 0.0
    distances = [_point_segment(p[c, 0], p[c, 1], q[k, 0], q[k, 1], q[(k + 1) % len(q), 0], q[(k + 1) % len(q), 1])
                 for p, q in ((a, b), (b, a)) for c in range(len(p)) for k in range(len(q))]
    return min(distances)


def test_polygon_gap_is_the_plain_vertex_edge_minimum_bit_for_bit():
    """The two-pass gap (squared distances first) equals the plain minimum exactly, from touching
    footprints to far ones, at the net's coordinates (hundreds of metres)."""
    from arena.geometry import footprint, polygon_gap

    rng = np.random.default_rng(11)
    a, b = np.empty((8, 2)), np.empty((8, 2))
    compared = 0
    for _ in range(400):
        fx, fy = rng.uniform(400.0, 600.0, 2)
        heading = rng.uniform(0.0, 2.0 * math.pi)
        footprint(fx, fy, fx - 5.0 * math.sin(heading), fy - 5.0 * math.cos(heading), 1.8, 0.0, 0.0, a)
        reach = 10.0 ** rng.uniform(-9.0, 1.5)  # from a nanometre to 30 m beyond the first
        gx, gy = fx + (5.0 + reach) * math.sin(heading + rng.uniform(-1.0, 1.0)), fy + (5.0 + reach) * math.cos(heading)
        other = rng.uniform(0.0, 2.0 * math.pi)
        footprint(gx, gy, gx - 5.0 * math.sin(other), gy - 5.0 * math.cos(other), 1.8, 0.0, 0.0, b)
        assert polygon_gap(a, b) == _plain_polygon_gap(a, b)
        compared += polygon_gap(a, b) > 0.0
    assert compared > 100  # most pairs were apart, so the shortcut ran


def test_ttc_skips_no_step_that_would_touch(make_env):
    """closeness()'s TTC along the routes equals testing every 0.1 s step of the horizon for
    contact (footprints moved along both routes), in a real episode's traffic: the steps the
    kernel skips (fronts or enclosing circles too far apart) never held a contact."""
    from arena.geometry import _point_at, footprint, polygons_overlap

    env = make_env(n_egos=2, honest_vehicles=(16, 16))
    env.reset(seed=5)
    actions = np.random.default_rng(0)
    checked = 0
    pa, pb = np.empty((8, 2)), np.empty((8, 2))
    while env.agents and checked < 60:
        env.step({a: int(actions.integers(3)) for a in env.agents})
        ids, state = env.vehicle_states()
        rows = np.array([i for i, v in enumerate(ids) if v in env.agents], dtype=np.int64)
        if len(rows) == 0 or len(ids) < 2:
            continue
        paths = env._paths
        gap, ttc, exact = paths.closeness(env._slots, state, env._lengths, env._widths, rows, 3.0, 0.1, 5.0)
        for e, i in enumerate(rows):
            for j in np.flatnonzero(exact[e]):
                if gap[e, j] <= 0.0:
                    continue
                polylines = []
                for v in (i, j):  # the route variant nearest the front, as the kernel picks it
                    slot = env._slots[v]
                    first, count = paths.slot_first[slot], paths.slot_count[slot]
                    best = min(range(first, first + count), key=lambda q: _nearest(paths, q, state[v]))
                    polylines.append((paths.poly_start[best], paths.poly_end[best], _nearest_arc(paths, best, state[v])))
                expected = math.inf
                for k in range(1, 31):
                    t = k * 0.1
                    for (start, end, arc0), v, out in zip(polylines, (i, j), (pa, pb)):
                        s = arc0 + state[v, 2] * t
                        f = _point_at(paths.route_pts, paths.route_arc, start, end, s)
                        r = _point_at(paths.route_pts, paths.route_arc, start, end, s - env._lengths[v])
                        footprint(f[0], f[1], r[0], r[1], env._widths[v], 0.0, 0.0, out)
                    if polygons_overlap(pa, pb):
                        expected = t
                        break
                assert ttc[e, j] == expected, (ids[i], ids[j])
                checked += 1
    assert checked >= 60


def _nearest(paths, q, row) -> float:
    from arena.geometry import _project

    return _project(row[0], row[1], paths.route_pts, paths.route_arc, paths.poly_start[q], paths.poly_end[q])[0]


def _nearest_arc(paths, q, row) -> float:
    from arena.geometry import _project

    return _project(row[0], row[1], paths.route_pts, paths.route_arc, paths.poly_start[q], paths.poly_end[q])[1]
