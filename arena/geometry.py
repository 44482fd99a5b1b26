"""Ground-truth closeness of vehicles: space gap and time-to-collision between footprints.

Footprint. SUMO checks junction collisions on a polygon built along the vehicle's centre line,
from its front position to its back position *along the path it drives* (so a turning car
bends with its lane instead of sticking out along its front heading). The same is built here:

* the front is SUMO's reported position (front bumper centre);
* the back is the point ``length`` behind the front along the vehicle's own recent path
  (:class:`PathHistory`, the front positions it drove through; before it has driven a full
  length, the path is extended straight back along its heading, which is exact on the straight
  approach lanes where vehicles are inserted; after a lane change the path restarts);
* the polygon is SUMO's passenger shape: an octagon whose full-width sides span 10 % to 90 %
  of the centre line, narrowing to 60 % of the width at the bumpers (chamfered corners).

Measures, for a pair of footprints:

* gap: the distance between the polygons [m] (0 when they touch or overlap);
* TTC: the first t in (0, horizon] at which the polygons, moved on at their current speeds
  along their routes (the lanes each will drive, as SUMO's SSM device extrapolates), overlap;
  searched on a ``resolution_s`` grid (the 0.1 s step). A straight line along the momentary
  heading would drive a car in a turn along its tangent, into whatever it curves past. A
  vehicle whose route is unknown is extrapolated straight along its heading.

Every pair is first screened in closed form with bounding circles (centred mid-way between
front and back, radius half the length plus margin, which contains the polygon): the circle
clearance is a lower bound of the gap and the polygons cannot touch before the circles meet.
Only pairs whose circles are within ``exact_below_m`` or could meet within the horizon get the
exact polygon computations.

These run every 0.1 s step for every ego against every vehicle, on arrays of ~20 vehicles, where
numpy's per-call overhead would dominate; they are numba kernels (compiled on first use and
cached on disk), plain loops that read like the maths.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from arena.junction import polyline_arcs
from arena.scoring import closeness_value

# SUMO's passenger shape: (fraction along front->back, fraction of width to the side).
_SHAPE = np.array([(0.0, 0.3), (0.1, 0.5), (0.9, 0.5), (1.0, 0.3),
                   (1.0, -0.3), (0.9, -0.5), (0.1, -0.5), (0.0, -0.3)])
N_VERTICES = len(_SHAPE)
PATH_SPACING_M = 0.25  # a path point is kept each time the front has moved this far
PATH_POINTS = 64       # ring buffer length: 16 m of path at the spacing above
LANE_CHANGE_JUMP_M = 1.0  # a step that moves the front this much more than its speed allows
ROUTE_SCREEN_S = 1.0  # pairs are screened by their fronts along the routes at this interval [s]
CIRCLE_MARGIN_M = 1e-6  # enclosing circles this far apart [m] rule contact out, far above rounding


@njit(cache=True)
def footprint(fx, fy, bx, by, width, dx, dy, out):
    """Footprint polygon (8, 2) from front (fx, fy) and back (bx, by) [m], shifted by (dx, dy)."""
    ax, ay = bx - fx, by - fy
    norm = math.hypot(ax, ay)
    if norm < 1e-9:
        nx, ny = 0.0, 0.0
    else:
        nx, ny = ay / norm, -ax / norm
    for k in range(N_VERTICES):
        along, side = _SHAPE[k, 0], _SHAPE[k, 1]
        out[k, 0] = fx + along * ax + side * width * nx + dx
        out[k, 1] = fy + along * ay + side * width * ny + dy


@njit(cache=True)
def _separated_on_axes(a, b, source):
    """True if an edge normal of convex polygon ``source`` separates polygons a and b."""
    n = len(source)
    for k in range(n):
        m = (k + 1) % n
        ax = -(source[m, 1] - source[k, 1])
        ay = source[m, 0] - source[k, 0]
        if ax == 0.0 and ay == 0.0:
            continue
        amin, amax, bmin, bmax = np.inf, -np.inf, np.inf, -np.inf
        for c in range(len(a)):
            p = a[c, 0] * ax + a[c, 1] * ay
            amin, amax = min(amin, p), max(amax, p)
        for c in range(len(b)):
            p = b[c, 0] * ax + b[c, 1] * ay
            bmin, bmax = min(bmin, p), max(bmax, p)
        if amax < bmin or bmax < amin:
            return True
    return False


@njit(cache=True)
def polygons_overlap(a, b):
    """Separating-axis test for two convex polygons (n, 2)."""
    return not (_separated_on_axes(a, b, a) or _separated_on_axes(a, b, b))


@njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    t = ((px - ax) * ex + (py - ay) * ey) / max(ex * ex + ey * ey, 1e-12)
    t = min(1.0, max(0.0, t))
    return math.hypot(px - ax - t * ex, py - ay - t * ey)


@njit(cache=True)
def polygon_gap(a, b):
    """Distance [m] between convex polygons (n, 2); 0 where they overlap."""
    if polygons_overlap(a, b):
        return 0.0
    return vertex_edge_gap(a, b)


@njit(cache=True)
def vertex_edge_gap(a, b):
    """The smallest distance [m] from a vertex of either polygon to an edge of the other: the
    gap of two convex polygons known not to overlap.

    It is the minimum of :func:`_point_segment` over every vertex-edge pair, bit for bit, with
    ``_point_segment`` (a square root) run only on the pairs whose squared distance (one division
    per edge) is within 1 nm of the smallest seen so far. That bound only falls as the pairs go
    by, so the pair of the minimum always passes it; a pair it stops is farther than the minimum
    by far more than the two formulas' rounding (about 1e-15 m) and cannot be it.
    """
    low, cut, best = np.inf, np.inf, np.inf
    for side in range(2):
        p, q = (a, b) if side == 0 else (b, a)
        for k in range(len(q)):
            m = (k + 1) % len(q)
            ex, ey = q[m, 0] - q[k, 0], q[m, 1] - q[k, 1]
            inverse = 1.0 / max(ex * ex + ey * ey, 1e-12)
            for c in range(len(p)):
                t = min(1.0, max(0.0, ((p[c, 0] - q[k, 0]) * ex + (p[c, 1] - q[k, 1]) * ey) * inverse))
                dx, dy = p[c, 0] - q[k, 0] - t * ex, p[c, 1] - q[k, 1] - t * ey
                d2 = dx * dx + dy * dy
                if d2 < low:
                    low = d2
                    cut = (math.sqrt(low) + 1e-9) ** 2
                if d2 <= cut:
                    best = min(best, _point_segment(p[c, 0], p[c, 1], q[k, 0], q[k, 1], q[m, 0], q[m, 1]))
    return best


@njit(cache=True)
def _circles_apart(fxi, fyi, bxi, byi, half_diagonal_i, fxj, fyj, bxj, byj, half_diagonal_j):
    """How far apart [m] two footprints' enclosing circles are (negative where they meet).

    A footprint built from front f and back b (:func:`footprint`) lies within
    ``hypot(|f - b| / 2, width / 2)`` of the midpoint of f and b, and |f - b| is at most the
    length (b is ``length`` behind f along a path), so ``half_diagonal = hypot(length, width) / 2``
    bounds it: where this is above 0 (with a margin far above rounding), the two cannot overlap.
    """
    return (math.hypot(0.5 * (fxi + bxi - fxj - bxj), 0.5 * (fyi + byi - fyj - byj))
            - half_diagonal_i - half_diagonal_j)


@njit(cache=True)
def update_paths(slots, x, y, speed, step_s, points, count, head):
    """Append each vehicle's front position to its path ring buffer when it moved far enough.

    Args:
        slots: (n,) path slot of each vehicle; x, y [m], speed [m/s]: (n,) ground truth.
        points: (slots, PATH_POINTS, 2) ring buffers; count, head: (slots,) fill and newest index.
    """
    for i in range(len(slots)):
        s = slots[i]
        if count[s] > 0:
            h = head[s]
            moved = math.hypot(x[i] - points[s, h, 0], y[i] - points[s, h, 1])
            if moved > speed[i] * step_s + LANE_CHANGE_JUMP_M + PATH_SPACING_M:
                count[s] = 0  # a lane change (or a teleport): the old path no longer leads here
            elif moved < PATH_SPACING_M:
                continue
        h = (head[s] + 1) % PATH_POINTS
        points[s, h, 0], points[s, h, 1] = x[i], y[i]
        head[s] = h
        count[s] = min(count[s] + 1, PATH_POINTS)


@njit(cache=True)
def back_point(slot, x, y, angle_deg, length, points, count, head):
    """The back position [m] of one vehicle: ``length`` behind its front (x, y) along its path."""
    remaining = length
    px, py = x, y
    k = 0
    while k < count[slot]:
        idx = (head[slot] - k + PATH_POINTS) % PATH_POINTS
        qx, qy = points[slot, idx, 0], points[slot, idx, 1]
        seg = math.hypot(qx - px, qy - py)
        if seg >= remaining and seg > 0.0:
            return px + (qx - px) * remaining / seg, py + (qy - py) * remaining / seg
        remaining -= seg
        px, py = qx, qy
        k += 1
    # The path is shorter than the vehicle: extend it straight back along the oldest heading
    # known (the front's own heading when the path has fewer than two points).
    if k >= 2:
        idx0 = (head[slot] - (k - 1) + PATH_POINTS) % PATH_POINTS
        idx1 = (head[slot] - (k - 2) + PATH_POINTS) % PATH_POINTS
        dx = points[slot, idx0, 0] - points[slot, idx1, 0]
        dy = points[slot, idx0, 1] - points[slot, idx1, 1]
        norm = math.hypot(dx, dy)
        dx, dy = dx / norm, dy / norm
    else:
        rad = math.radians(angle_deg)
        dx, dy = -math.sin(rad), -math.cos(rad)
    return px + dx * remaining, py + dy * remaining


@njit(cache=True)
def _project(px, py, pts, arc, a, b):
    """Distance [m] of (px, py) from polyline pts[a:b] and the arc length [m] of its nearest point."""
    best_d, best_s = np.inf, 0.0
    for k in range(a, b - 1):
        ex, ey = pts[k + 1, 0] - pts[k, 0], pts[k + 1, 1] - pts[k, 1]
        seg2 = ex * ex + ey * ey
        t = 0.0 if seg2 <= 1e-12 else min(1.0, max(0.0, ((px - pts[k, 0]) * ex + (py - pts[k, 1]) * ey) / seg2))
        d = math.hypot(px - pts[k, 0] - t * ex, py - pts[k, 1] - t * ey)
        if d < best_d:
            best_d, best_s = d, arc[k] + t * (arc[k + 1] - arc[k])
    return best_d, best_s


@njit(cache=True)
def _point_at(pts, arc, a, b, s):
    """The point at arc length ``s`` [m] of polyline pts[a:b], extended straight beyond its ends."""
    if s <= arc[a]:
        k = a
    elif s >= arc[b - 1]:
        k = b - 2
    else:
        k = a
        while arc[k + 1] < s:
            k += 1
    span = arc[k + 1] - arc[k]
    w = 0.0 if span <= 1e-12 else (s - arc[k]) / span
    return pts[k, 0] + w * (pts[k + 1, 0] - pts[k, 0]), pts[k, 1] + w * (pts[k + 1, 1] - pts[k, 1])


@njit(cache=True)
def closeness(x, y, speed, angle_deg, length, width, slots, points, count, head, rows,
              horizon_s, resolution_s, exact_below_m, route_pts, route_arc, poly_start, poly_end,
              slot_first, slot_count):
    """Gap [m] and TTC [s] of vehicles ``rows`` (the egos) against every vehicle.

    Args:
        x, y: fronts [m]; speed [m/s]; angle_deg [deg, clockwise from north]; length, width [m]:
            per-vehicle arrays of shape (n,).
        slots, points, count, head: each vehicle's path slot and the :class:`PathHistory` arrays.
        route_pts, route_arc, poly_start, poly_end, slot_first, slot_count: each slot's route, as
            lane-level polylines (``RoutePaths``); a slot with none is extrapolated straight.
        rows: indices of the examined vehicles, shape (E,).
        horizon_s: TTC search horizon [s]; resolution_s: its time step [s].
        exact_below_m: pairs whose bounding circles are closer than this get an exact gap.

    Returns:
        gap (E, n), ttc (E, n) and exact (E, n): for an exact pair the footprint gap and TTC
        (inf beyond the horizon); for a screened-out pair the circle clearance (a lower bound
        of its gap, at least ``exact_below_m``) and TTC inf. A vehicle against itself: inf, inf.
        The screening circle is centred on the front with radius length + width / 2, which holds
        the footprint however the vehicle bends; back positions are found only for exact pairs.
        TTC moves each vehicle along its own route (the lanes it will drive, as SUMO's SSM device
        does) at its current speed, so a car in a turn follows its curve rather than its tangent;
        pairs are screened by the distance between their fronts along the routes every
        ROUTE_SCREEN_S (1 s). In the TTC search a step is skipped, without the polygon test,
        where the fronts are out of reach or the footprints' enclosing circles are apart, and so
        are the steps after it that the gap cannot close at the two speeds.
    """
    n, e_count = len(x), len(rows)
    gap = np.full((e_count, n), np.inf)
    ttc = np.full((e_count, n), np.inf)
    exact = np.zeros((e_count, n), dtype=np.bool_)
    vx, vy = np.empty(n), np.empty(n)
    radius = np.empty(n)
    half_diagonal = np.empty(n)
    bx, by = np.full(n, np.nan), np.full(n, np.nan)
    for j in range(n):
        rad = math.radians(angle_deg[j])
        vx[j], vy[j] = math.sin(rad) * speed[j], math.cos(rad) * speed[j]
        radius[j] = length[j] + 0.5 * width[j]
        half_diagonal[j] = math.hypot(0.5 * length[j], 0.5 * width[j])
    pa, pb = np.empty((N_VERTICES, 2)), np.empty((N_VERTICES, 2))
    steps = int(round(horizon_s / resolution_s))
    # each vehicle's route polyline (nearest lane variant) and arc position, found when needed
    poly = np.full(n, -2, dtype=np.int64)
    arc0 = np.zeros(n)
    for e in range(e_count):
        i = rows[e]
        for j in range(n):
            if j == i:
                continue
            dpx, dpy = x[j] - x[i], y[j] - y[i]
            dvx, dvy = vx[j] - vx[i], vy[j] - vy[i]
            reach = radius[i] + radius[j]
            qa = dvx * dvx + dvy * dvy
            qb = 2.0 * (dpx * dvx + dpy * dvy)
            qc = dpx * dpx + dpy * dpy - reach * reach
            t_meet = np.inf
            if qc <= 0.0:
                t_meet = 0.0
            elif qa > 1e-12 and qb < 0.0:
                disc = qb * qb - 4.0 * qa * qc
                if disc >= 0.0:
                    t_meet = (-qb - math.sqrt(disc)) / (2.0 * qa)
            clearance = math.sqrt(dpx * dpx + dpy * dpy) - reach
            if clearance >= exact_below_m and clearance >= (speed[i] + speed[j]) * horizon_s:
                gap[e, j] = clearance  # too far apart to meet within the horizon on any path
                continue
            for v in (i, j):
                if poly[v] == -2:
                    poly[v] = -1
                    best = np.inf
                    for q in range(slot_first[slots[v]], slot_first[slots[v]] + slot_count[slots[v]]):
                        d, sv = _project(x[v], y[v], route_pts, route_arc, poly_start[q], poly_end[q])
                        if d < best:
                            best, poly[v], arc0[v] = d, q, sv
            routed = poly[i] >= 0 and poly[j] >= 0
            if routed and clearance < (speed[i] + speed[j]) * horizon_s:
                # along the routes the straight-line meeting time is no bound: sample the fronts
                # every ROUTE_SCREEN_S; between samples each front moves at most speed * step / 2
                # from the nearer sample, which the margin covers
                t_meet = np.inf
                k = 1
                while k * ROUTE_SCREEN_S <= horizon_s + 1e-9 and t_meet > horizon_s:
                    tc = k * ROUTE_SCREEN_S
                    fxi, fyi = _point_at(route_pts, route_arc, poly_start[poly[i]], poly_end[poly[i]], arc0[i] + speed[i] * tc)
                    fxj, fyj = _point_at(route_pts, route_arc, poly_start[poly[j]], poly_end[poly[j]], arc0[j] + speed[j] * tc)
                    if math.hypot(fxi - fxj, fyi - fyj) - reach - 0.5 * ROUTE_SCREEN_S * (speed[i] + speed[j]) < 0.0:
                        t_meet = max(0.0, tc - ROUTE_SCREEN_S)
                    k += 1
            elif routed:
                t_meet = np.inf
            if clearance >= exact_below_m and t_meet > horizon_s:
                gap[e, j] = clearance
                continue
            exact[e, j] = True
            for v in (i, j):
                if math.isnan(bx[v]):
                    bx[v], by[v] = back_point(slots[v], x[v], y[v], angle_deg[v], length[v], points, count, head)
            footprint(x[i], y[i], bx[i], by[i], width[i], 0.0, 0.0, pa)
            footprint(x[j], y[j], bx[j], by[j], width[j], 0.0, 0.0, pb)
            if _circles_apart(x[i], y[i], bx[i], by[i], half_diagonal[i],
                              x[j], y[j], bx[j], by[j], half_diagonal[j]) > CIRCLE_MARGIN_M:
                g = vertex_edge_gap(pa, pb)  # cannot overlap: the separating-axis test is skipped
            else:
                g = polygon_gap(pa, pb)
            gap[e, j] = g
            if g <= 0.0:
                ttc[e, j] = 0.0
                continue
            first = max(1, int(math.floor(t_meet / resolution_s)))
            # Along a route a front moves at most speed * dt (the polylines are walked by arc
            # length), so fronts d apart stay farther than ``reach`` for the next
            # (d - reach) / ((v_i + v_j) dt) steps: those steps are skipped, not tested. The
            # margin keeps the skip far from any case the per-step test would decide otherwise.
            closing = (speed[i] + speed[j]) * resolution_s
            k = first
            while k <= steps:
                t = k * resolution_s
                if routed:
                    a_i, b_i = poly_start[poly[i]], poly_end[poly[i]]
                    a_j, b_j = poly_start[poly[j]], poly_end[poly[j]]
                    fxi, fyi = _point_at(route_pts, route_arc, a_i, b_i, arc0[i] + speed[i] * t)
                    fxj, fyj = _point_at(route_pts, route_arc, a_j, b_j, arc0[j] + speed[j] * t)
                    beyond = math.hypot(fxi - fxj, fyi - fyj) - reach
                    if beyond > 0.0:  # fronts farther apart than the footprints reach: no contact now
                        if closing <= 0.0:
                            break  # neither moves: never
                        k += 1 + max(0, int((beyond - 1e-6) / closing))
                        continue
                    rxi, ryi = _point_at(route_pts, route_arc, a_i, b_i, arc0[i] + speed[i] * t - length[i])
                    rxj, ryj = _point_at(route_pts, route_arc, a_j, b_j, arc0[j] + speed[j] * t - length[j])
                    apart = _circles_apart(fxi, fyi, rxi, ryi, half_diagonal[i], fxj, fyj, rxj, ryj, half_diagonal[j])
                    if apart > CIRCLE_MARGIN_M:  # the enclosing circles are apart: no contact now
                        # each midpoint moves at most speed * dt along its route per step, like the fronts
                        if closing <= 0.0:
                            break
                        k += 1 + max(0, int((apart - CIRCLE_MARGIN_M) / closing))
                        continue
                    footprint(fxi, fyi, rxi, ryi, width[i], 0.0, 0.0, pa)
                    footprint(fxj, fyj, rxj, ryj, width[j], 0.0, 0.0, pb)
                else:
                    footprint(x[i], y[i], bx[i], by[i], width[i], vx[i] * t, vy[i] * t, pa)
                    footprint(x[j], y[j], bx[j], by[j], width[j], vx[j] * t, vy[j] * t, pb)
                if polygons_overlap(pa, pb):
                    ttc[e, j] = t
                    break
                k += 1
    return gap, ttc, exact


class PathHistory:
    """Each vehicle's recent front path, for its back position, and (optionally) its route, the
    lane-level polylines it will drive, for TTC (one instance per episode).

    Args:
        n_slots: vehicles of the episode.
        routes: per slot, a tuple of candidate polylines (one per lane variant of its movement);
            None (or an empty tuple for a slot) extrapolates that vehicle straight ahead.
        arcs: per slot, each polyline's :func:`~arena.junction.polyline_arcs`, when the caller
            has them already (``NetGeometry.route_arcs``); computed here otherwise.
    """

    def __init__(self, n_slots: int, routes: list[tuple[np.ndarray, ...]] | None = None,
                 arcs: list[tuple[np.ndarray, ...]] | None = None) -> None:
        self.points = np.zeros((n_slots, PATH_POINTS, 2))
        self.count = np.zeros(n_slots, dtype=np.int64)
        self.head = np.zeros(n_slots, dtype=np.int64)
        routes = routes if routes is not None else [()] * n_slots
        polylines = [p for variants in routes for p in variants]
        self.slot_count = np.array([len(v) for v in routes], dtype=np.int64)
        self.slot_first = np.concatenate([[0], np.cumsum(self.slot_count)[:-1]]).astype(np.int64)
        sizes = np.array([len(p) for p in polylines], dtype=np.int64)
        self.poly_end = np.cumsum(sizes).astype(np.int64)
        self.poly_start = (self.poly_end - sizes).astype(np.int64)
        self.route_pts = np.concatenate(polylines) if polylines else np.zeros((1, 2))
        arcs = ([a for variants in arcs for a in variants] if arcs is not None
                else [polyline_arcs(p) for p in polylines])
        self.route_arc = np.concatenate(arcs) if arcs else np.zeros(1)

    def update(self, slots: np.ndarray, state: np.ndarray, step_s: float) -> None:
        """Record the fronts of ``state`` (n, >=3: x, y, speed) for the vehicles in ``slots``."""
        update_paths(slots, state[:, 0], state[:, 1], state[:, 2], step_s, self.points, self.count, self.head)

    def closeness(self, slots: np.ndarray, state: np.ndarray, length: np.ndarray, width: np.ndarray,
                  rows: np.ndarray, horizon_s: float, resolution_s: float, exact_below_m: float):
        """:func:`closeness` on a state array (n, >=4: x, y, speed, angle)."""
        return closeness(state[:, 0], state[:, 1], state[:, 2], state[:, 3], length, width, slots,
                         self.points, self.count, self.head, rows, horizon_s, resolution_s, exact_below_m,
                         self.route_pts, self.route_arc, self.poly_start, self.poly_end, self.slot_first,
                         self.slot_count)


class PairMinima:
    """Each ego's minimum TTC [s] and gap [m] against each other vehicle over its drive (exact
    pairs only, see :func:`closeness`), and its minimum gap to anything (one per episode).

    Kept in arrays and updated by one compiled call per step, since it runs every 0.1 s.
    :meth:`of` lists the vehicles in the order they first came close (step, then row), which
    fixes the order the near-miss score multiplies them in.

    Args:
        n_egos: egos of the episode (rows); n_slots: vehicles of the episode (columns).
        horizon_s, resolution_s, exact_below_m: :func:`closeness`'s TTC horizon and step [s] and
            exact-gap distance [m].
        ttc_threshold_s, gap_threshold_m: the near-miss thresholds of ``arena.scoring.closeness``.
        step_s: the simulation step [s] (for :meth:`PathHistory.update`).
    """

    def __init__(self, n_egos: int, n_slots: int, *, horizon_s: float, resolution_s: float, exact_below_m: float,
                 ttc_threshold_s: float, gap_threshold_m: float, step_s: float) -> None:
        self.minima = np.full((n_egos, n_slots, 2), np.inf)  # [..., 0] min TTC, [..., 1] min gap
        self.first_seen = np.full((n_egos, n_slots, 2), -1, dtype=np.int64)  # step and row of first exact pair
        self.min_gap = np.full(n_egos, np.inf)  # exact below the exact-gap distance, a lower bound above
        # one array, not six numbers: each argument of a compiled call costs about 0.2 µs to pass
        self._settings = np.array([horizon_s, resolution_s, exact_below_m, ttc_threshold_s, gap_threshold_m, step_s])

    def add_step(self, paths: PathHistory, slots: np.ndarray, state: np.ndarray, length: np.ndarray,
                 width: np.ndarray, rows: np.ndarray, egos: np.ndarray, step_index: int) -> np.ndarray:
        """One step of the env's closeness work in one compiled call: the step's fronts into
        ``paths`` (:meth:`PathHistory.update`), then :func:`closeness` of the vehicles ``rows``
        (ego indices ``egos``) on ``state`` (n, >=4: x, y, speed, angle), its exact pairs into
        the minima, and each row's largest closeness c (``arena.scoring.closeness``) over its
        exact pairs this step (0 with none), shape (E,). Each numpy or numba call costs 1-3 µs
        here whatever its size, as much as the kernels' own work on this env's 10-20 vehicles,
        so the step makes one."""
        return _closeness_step(state, length, width, slots, paths.points, paths.count, paths.head, rows, egos,
                               paths.route_pts, paths.route_arc, paths.poly_start, paths.poly_end, paths.slot_first,
                               paths.slot_count, step_index, self.minima, self.first_seen, self.min_gap,
                               self._settings)

    def of(self, ego: int) -> list[tuple[int, float, float]]:
        """(slot, min TTC [s], min gap [m]) of each vehicle that was an exact pair of ``ego``."""
        seen = np.flatnonzero(self.first_seen[ego, :, 0] >= 0).tolist()
        seen.sort(key=lambda slot: (self.first_seen[ego, slot, 0], self.first_seen[ego, slot, 1]))
        return [(slot, float(self.minima[ego, slot, 0]), float(self.minima[ego, slot, 1])) for slot in seen]


@njit(cache=True)
def _accumulate_minima(egos, slots, gap, ttc, exact, step_index, minima, first_seen, min_gap):
    for e in range(gap.shape[0]):
        k = egos[e]
        low = np.inf
        for o in range(gap.shape[1]):
            g = gap[e, o]
            if g < low:
                low = g
            if exact[e, o]:
                s = slots[o]
                if first_seen[k, s, 0] < 0:
                    first_seen[k, s, 0], first_seen[k, s, 1] = step_index, o
                if ttc[e, o] < minima[k, s, 0]:
                    minima[k, s, 0] = ttc[e, o]
                if g < minima[k, s, 1]:
                    minima[k, s, 1] = g
        if low < min_gap[k]:
            min_gap[k] = low


@njit(cache=True)
def _closeness_step(state, length, width, slots, points, count, head, rows, egos, route_pts, route_arc, poly_start,
                    poly_end, slot_first, slot_count, step_index, minima, first_seen, min_gap, settings):
    horizon_s, resolution_s, exact_below_m = settings[0], settings[1], settings[2]
    ttc_threshold_s, gap_threshold_m, step_s = settings[3], settings[4], settings[5]
    update_paths(slots, state[:, 0], state[:, 1], state[:, 2], step_s, points, count, head)
    gap, ttc, exact = closeness(state[:, 0], state[:, 1], state[:, 2], state[:, 3], length, width, slots, points,
                                count, head, rows, horizon_s, resolution_s, exact_below_m, route_pts, route_arc,
                                poly_start, poly_end, slot_first, slot_count)
    _accumulate_minima(egos, slots, gap, ttc, exact, step_index, minima, first_seen, min_gap)
    largest = np.zeros(len(rows))
    for e in range(len(rows)):
        for o in range(gap.shape[1]):
            if exact[e, o]:
                largest[e] = max(largest[e], closeness_value(ttc[e, o], gap[e, o], ttc_threshold_s, gap_threshold_m))
    return largest


def pair_gap_and_ttc(front_a, angle_a, speed_a, front_b, angle_b, speed_b, *, length=(5.0, 5.0),
                     width=(1.8, 1.8), horizon_s: float = 3.0, resolution_s: float = 0.1) -> tuple[float, float]:
    """Exact gap [m] and TTC [s] of two vehicles driving straight (no path yet), for tests and analyses."""
    paths = PathHistory(2)
    state = np.array([[front_a[0], front_a[1], speed_a, angle_a], [front_b[0], front_b[1], speed_b, angle_b]], float)
    gap, ttc, _ = paths.closeness(np.arange(2), state, np.array(length, float), np.array(width, float),
                                  np.array([0]), horizon_s, resolution_s, np.inf)
    return float(gap[0, 1]), float(ttc[0, 1])
