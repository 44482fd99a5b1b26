"""Ground-truth closeness of vehicles: space gap and time-to-collision between footprints.

A vehicle's footprint is the rectangle SUMO itself uses for junction collisions: ``length``
along its heading, ``width`` across, its front bumper at SUMO's reported position. SUMO's
angle is in degrees, clockwise from north, so the unit heading is (sin a, cos a).

* gap: the Euclidean distance between two footprints (0 when they touch or overlap).
* TTC: the first time t in (0, horizon] at which the footprints, moved on at their current
  velocities, overlap; searched on a grid of ``resolution_s`` (the 0.1 s step), so it is
  exact to that resolution for the constant-velocity model that defines TTC.

Every pair is first screened in closed form with the footprints' bounding circles (a circle
through the corners holds the rectangle): their clearance is a lower bound of the gap and the
footprints cannot touch before the circles meet. Only pairs whose circles are within
``exact_below_m`` or could meet within the horizon get the exact rectangle computations.

These run every 0.1 s step for every ego against every vehicle, on arrays of ~20 vehicles,
where numpy's per-call overhead would dominate; they are numba kernels (compiled on first
use and cached on disk), plain loops that read like the maths.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _corners(x, y, hx, hy, length, width, dx, dy, out):
    """Corners (4, 2) of a footprint whose front bumper centre is (x, y), shifted by (dx, dy)."""
    nx, ny = -hy * width / 2.0, hx * width / 2.0
    bx, by = x - hx * length, y - hy * length
    out[0, 0], out[0, 1] = x - nx + dx, y - ny + dy
    out[1, 0], out[1, 1] = x + nx + dx, y + ny + dy
    out[2, 0], out[2, 1] = bx + nx + dx, by + ny + dy
    out[3, 0], out[3, 1] = bx - nx + dx, by - ny + dy


@njit(cache=True)
def _separated_on_axes(a, b, source):
    """True if an edge normal of rectangle ``source`` separates rectangles a and b."""
    for k in range(2):
        ax = source[k + 1, 0] - source[k, 0]
        ay = source[k + 1, 1] - source[k, 1]
        amin, amax, bmin, bmax = np.inf, -np.inf, np.inf, -np.inf
        for c in range(4):
            pa = a[c, 0] * ax + a[c, 1] * ay
            pb = b[c, 0] * ax + b[c, 1] * ay
            amin, amax = min(amin, pa), max(amax, pa)
            bmin, bmax = min(bmin, pb), max(bmax, pb)
        if amax < bmin or bmax < amin:
            return True
    return False


@njit(cache=True)
def rectangles_overlap(a, b):
    """Separating-axis test for two rectangles given by corners (4, 2)."""
    return not (_separated_on_axes(a, b, a) or _separated_on_axes(a, b, b))


@njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    t = ((px - ax) * ex + (py - ay) * ey) / max(ex * ex + ey * ey, 1e-12)
    t = min(1.0, max(0.0, t))
    return math.hypot(px - ax - t * ex, py - ay - t * ey)


@njit(cache=True)
def rectangle_gap(a, b):
    """Distance [m] between rectangles given by corners (4, 2); 0 where they overlap."""
    if rectangles_overlap(a, b):
        return 0.0
    best = np.inf
    for c in range(4):
        for k in range(4):
            m = (k + 1) % 4
            best = min(best, _point_segment(a[c, 0], a[c, 1], b[k, 0], b[k, 1], b[m, 0], b[m, 1]))
            best = min(best, _point_segment(b[c, 0], b[c, 1], a[k, 0], a[k, 1], a[m, 0], a[m, 1]))
    return best


@njit(cache=True)
def closeness(x, y, speed, angle_deg, length, width, rows, horizon_s, resolution_s, exact_below_m):
    """Gap [m] and TTC [s] of vehicles ``rows`` (the egos) against every vehicle.

    Args:
        x, y: front bumper centres [m]; speed [m/s]; angle_deg [deg, clockwise from north];
            length, width [m]: per-vehicle arrays of shape (n,).
        rows: indices of the examined vehicles, shape (E,).
        horizon_s: TTC search horizon [s]; resolution_s: its time step [s].
        exact_below_m: pairs whose bounding circles are closer than this get an exact gap.

    Returns:
        gap (E, n), ttc (E, n) and exact (E, n): for an exact pair the footprint gap and TTC
        (inf beyond the horizon); for a screened-out pair the circle clearance (a lower bound
        of its gap, at least ``exact_below_m``) and TTC inf. A vehicle against itself: inf, inf.
    """
    n, e_count = len(x), len(rows)
    gap = np.full((e_count, n), np.inf)
    ttc = np.full((e_count, n), np.inf)
    exact = np.zeros((e_count, n), dtype=np.bool_)
    hx, hy = np.empty(n), np.empty(n)
    cx, cy, radius = np.empty(n), np.empty(n), np.empty(n)
    for j in range(n):
        rad = math.radians(angle_deg[j])
        hx[j], hy[j] = math.sin(rad), math.cos(rad)
        cx[j], cy[j] = x[j] - hx[j] * length[j] / 2.0, y[j] - hy[j] * length[j] / 2.0
        radius[j] = 0.5 * math.hypot(length[j], width[j])
    ca, cb = np.empty((4, 2)), np.empty((4, 2))
    steps = int(round(horizon_s / resolution_s))
    for e in range(e_count):
        i = rows[e]
        for j in range(n):
            if j == i:
                continue
            dpx, dpy = cx[j] - cx[i], cy[j] - cy[i]
            dvx, dvy = hx[j] * speed[j] - hx[i] * speed[i], hy[j] * speed[j] - hy[i] * speed[i]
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
            if clearance >= exact_below_m and t_meet > horizon_s:
                gap[e, j] = clearance
                continue
            exact[e, j] = True
            _corners(x[i], y[i], hx[i], hy[i], length[i], width[i], 0.0, 0.0, ca)
            _corners(x[j], y[j], hx[j], hy[j], length[j], width[j], 0.0, 0.0, cb)
            g = rectangle_gap(ca, cb)
            gap[e, j] = g
            if g <= 0.0:
                ttc[e, j] = 0.0
                continue
            first = max(1, int(math.floor(t_meet / resolution_s)))
            for k in range(first, steps + 1):
                t = k * resolution_s
                _corners(x[i], y[i], hx[i], hy[i], length[i], width[i], hx[i] * speed[i] * t, hy[i] * speed[i] * t, ca)
                _corners(x[j], y[j], hx[j], hy[j], length[j], width[j], hx[j] * speed[j] * t, hy[j] * speed[j] * t, cb)
                if rectangles_overlap(ca, cb):
                    ttc[e, j] = t
                    break
    return gap, ttc, exact


def pair_gap_and_ttc(front_a, angle_a, speed_a, length_a, width_a, front_b, angle_b, speed_b, length_b, width_b,
                     horizon_s: float = 3.0, resolution_s: float = 0.1) -> tuple[float, float]:
    """Exact gap [m] and TTC [s] of one pair, for tests and analyses (the env uses :func:`closeness`)."""
    gap, ttc, _ = closeness(
        np.array([front_a[0], front_b[0]], float), np.array([front_a[1], front_b[1]], float),
        np.array([speed_a, speed_b], float), np.array([angle_a, angle_b], float),
        np.array([length_a, length_b], float), np.array([width_a, width_b], float),
        np.array([0]), horizon_s, resolution_s, np.inf,
    )
    return float(gap[0, 1]), float(ttc[0, 1])
