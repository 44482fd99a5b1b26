"""Geometry of a scenario's net, read once from its ``.net.xml``: lanes and movement paths.

* every lane's centre line and width, for the on-road check of claimed positions
  (:meth:`NetGeometry.distance_off_road`);
* every movement's path through the junction, the chain of internal lanes SUMO drives it on,
  and from two paths their *conflict point*: where they first cross, or where they merge onto
  the same exit (:meth:`NetGeometry.conflict_point`); movements that never meet have none;
* the network entries (the start of each approach), where vehicles appear;
* the right of way: which movement must yield to which (the junction's ``request`` rows,
  :meth:`NetGeometry.must_yield`).
"""
from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from numba import njit


def _shape(text: str) -> np.ndarray:
    return np.array([[float(v) for v in point.split(",")] for point in text.split()])


def _segment_intersection(p1, p2, q1, q2):
    """The point where segments p1-p2 and q1-q2 cross, or None."""
    d1, d2 = p2 - p1, q2 - q1
    denom = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(denom) < 1e-12:
        return None
    t = ((q1[0] - p1[0]) * d2[1] - (q1[1] - p1[1]) * d2[0]) / denom
    u = ((q1[0] - p1[0]) * d1[1] - (q1[1] - p1[1]) * d1[0]) / denom
    if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0:
        return p1 + t * d1
    return None


def nearest_on_path(x: float, y: float, path: np.ndarray) -> tuple[float, np.ndarray]:
    """(distance [m] from (x, y) to the polyline ``path`` (n, 2), the nearest point on it)."""
    a, ab = path[:-1], path[1:] - path[:-1]
    t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / np.maximum((ab ** 2).sum(1), 1e-12), 0, 1)
    nearest = a + t[:, None] * ab
    distances = np.hypot(x - nearest[:, 0], y - nearest[:, 1])
    k = int(np.argmin(distances))
    return float(distances[k]), nearest[k]


def _closest_approach(path_a: np.ndarray, path_b: np.ndarray) -> tuple[float, np.ndarray]:
    """(smallest distance between two polylines that do not cross [m], the point of ``path_a``
    where it occurs). Two segments that do not cross are closest at a vertex of one of them."""
    best, best_point = math.inf, path_a[0]
    for vertex in path_a:
        distance, _ = nearest_on_path(vertex[0], vertex[1], path_b)
        if distance < best:
            best, best_point = distance, vertex
    for vertex in path_b:
        distance, on_a = nearest_on_path(vertex[0], vertex[1], path_a)
        if distance < best:
            best, best_point = distance, on_a
    return best, best_point


class NetGeometry:
    """Lanes, movement paths and conflict points of one net file."""

    def __init__(self, net_file: str | Path) -> None:
        root = ET.parse(net_file).getroot()
        self.lane_shapes: dict[str, np.ndarray] = {}
        self.lane_widths: dict[str, float] = {}
        self.lane_edge: dict[str, str] = {}
        for edge in root.iter("edge"):
            for lane in edge.iter("lane"):
                self.lane_shapes[lane.get("id")] = _shape(lane.get("shape"))
                self.lane_widths[lane.get("id")] = float(lane.get("width", 3.2))
                self.lane_edge[lane.get("id")] = edge.get("id")
        # (from edge, to edge) -> first via lane; internal edge -> next via lane
        self._via: dict[tuple[str, str], str] = {}
        # (in edge, out edge) -> every (from lane, to lane, via) connecting them
        self._connections: dict[tuple[str, str], list[tuple[str, str, str]]] = {}
        for c in root.iter("connection"):
            via = c.get("via")
            if via is not None:
                self._via.setdefault((c.get("from"), c.get("to")), via)
                if not c.get("from").startswith(":"):
                    self._connections.setdefault((c.get("from"), c.get("to")), []).append(
                        (c.get("fromLane"), c.get("toLane"), via))
        self._yields = self._right_of_way(root)
        segments = []
        for lane_id, shape in self.lane_shapes.items():
            for a, b in zip(shape[:-1], shape[1:]):
                segments.append((*a, *b, self.lane_widths[lane_id] / 2.0))
        self.segments = np.array(segments)  # (k, 5): ax, ay, bx, by, half width
        approach = [shape for lane_id, shape in self.lane_shapes.items() if self.lane_edge[lane_id].endswith("_in")]
        self.entries = np.array([shape[0] for shape in approach])      # where vehicles enter the net
        self.stop_points = np.array([shape[-1] for shape in approach])  # where approach lanes meet the junction

    def _right_of_way(self, root) -> dict[tuple[str, str], frozenset[tuple[str, str]]]:
        """(in edge, out edge) -> the movements it must yield to, from each junction's request
        rows: link k's ``response`` has bit k' (counted from the right) set when k yields to k'.
        Link k is the k-th of the junction's ``intLanes``, the first of them on the movement's
        chain of internal lanes (a left turn that waits inside the junction continues on a second
        internal lane, which is the one listed)."""
        out: dict[tuple[str, str], set[tuple[str, str]]] = {}
        for junction in root.iter("junction"):
            if junction.get("type") in ("internal", "dead_end"):
                continue
            # link indices are per junction, so each junction's rows are read against its own links
            internal = {lane: k for k, lane in enumerate(junction.get("intLanes", "").split())}
            links: dict[int, tuple[str, str]] = {}
            for (in_edge, out_edge), lanes in self._connections.items():
                for _, _, via in lanes:
                    lane = via
                    while lane is not None and lane not in internal:
                        lane = self._via.get((self.lane_edge[lane], out_edge))
                    if lane is not None:
                        links[internal[lane]] = (in_edge, out_edge)
            for movement in links.values():
                out.setdefault(movement, set())
            for request in junction.iter("request"):
                k, response = int(request.get("index")), request.get("response")
                if k in links:
                    out[links[k]].update(links[j] for j, bit in enumerate(reversed(response)) if bit == "1" and j in links)
        return {movement: frozenset(foes) for movement, foes in out.items()}

    def must_yield(self, movement: tuple[str, str], other: tuple[str, str]) -> bool:
        """Whether ``movement`` (in edge, out edge) must give way to ``other`` under the net's
        right of way (a priority junction's major road, right before left, a left turn's
        oncoming traffic)."""
        return other in self._yields.get(movement, frozenset())

    def stop_line_distance(self, centre_xy) -> float:
        """Distance [m] from the junction centre to the nearest stop line (the approach lanes' ends)."""
        return float(np.min(np.hypot(*(self.stop_points - np.asarray(centre_xy, dtype=float)).T)))

    def junction_path(self, in_edge: str, out_edge: str) -> np.ndarray:
        """The polyline of the internal lanes that lead from ``in_edge`` to ``out_edge``."""
        lane = self._via.get((in_edge, out_edge))
        if lane is None:
            raise ValueError(f"no connection from {in_edge} to {out_edge} in the net")
        points = [self.lane_shapes[lane]]
        while True:
            nxt = self._via.get((self.lane_edge[lane], out_edge))
            if nxt is None:
                break
            lane = nxt
            points.append(self.lane_shapes[lane][1:])
        return np.concatenate(points)

    @functools.lru_cache(maxsize=None)
    def route_paths(self, in_edge: str, out_edge: str) -> tuple[np.ndarray, ...]:
        """Every lane-level path of a movement: approach lane, the internal lanes, exit lane
        (one polyline per connecting lane pair), for extrapolating vehicles along their route."""
        paths = []
        for from_lane, to_lane, via in self._connections.get((in_edge, out_edge), []):
            points = [self.lane_shapes[f"{in_edge}_{from_lane}"], self.lane_shapes[via]]
            lane = via
            while True:
                nxt = self._via.get((self.lane_edge[lane], out_edge))
                if nxt is None:
                    break
                lane = nxt
                points.append(self.lane_shapes[lane])
            points.append(self.lane_shapes[f"{out_edge}_{to_lane}"])
            polyline = [points[0]]
            for part in points[1:]:  # drop the vertex each lane shares with the one before
                polyline.append(part[1:] if np.allclose(part[0], polyline[-1][-1]) else part)
            paths.append(np.concatenate(polyline))
        if not paths:
            raise ValueError(f"no connection from {in_edge} to {out_edge} in the net")
        return tuple(paths)

    @functools.lru_cache(maxsize=None)
    def route_arcs(self, in_edge: str, out_edge: str) -> tuple[np.ndarray, ...]:
        """The arc length [m] at each vertex of each :meth:`route_paths` polyline (read once,
        not at every episode's start)."""
        return tuple(polyline_arcs(p) for p in self.route_paths(in_edge, out_edge))

    @functools.lru_cache(maxsize=None)
    def conflict_point(self, movement_a: tuple[str, str], movement_b: tuple[str, str],
                       near_m: float = 0.0) -> tuple[float, float] | None:
        """Where two movements (in edge, out edge) first meet along ``movement_a``'s path, or None.

        With ``near_m`` > 0, paths that never cross but pass closer than ``near_m`` [m] centre line
        to centre line (opposing left turns pass about 1.7 m apart, so two cars' bodies nearly
        touch) meet at ``movement_a``'s point of closest approach.
        """
        if movement_a[0] == movement_b[0]:
            return None  # same approach: a queue, not a crossing
        path_a, path_b = self.junction_path(*movement_a), self.junction_path(*movement_b)
        for p1, p2 in zip(path_a[:-1], path_a[1:]):
            best = None
            for q1, q2 in zip(path_b[:-1], path_b[1:]):
                point = _segment_intersection(p1, p2, q1, q2)
                if point is not None and (best is None or np.hypot(*(point - p1)) < np.hypot(*(best - p1))):
                    best = point
            if best is not None:
                return float(best[0]), float(best[1])
        if movement_a[1] == movement_b[1]:
            return tuple(float(v) for v in path_a[-1])  # they merge onto the same exit
        if near_m > 0.0:
            distance, point = _closest_approach(path_a, path_b)
            if distance < near_m:
                return float(point[0]), float(point[1])
        return None

    def distance_off_road(self, x: float, y: float) -> float:
        """How far (x, y) lies outside every lane [m]; 0 on a lane."""
        return float(off_road(self.segments, x, y))


@njit(cache=True)
def off_road(segments: np.ndarray, x: float, y: float) -> float:
    """How far (x, y) lies outside every lane segment (ax, ay, bx, by, half width) [m]; 0 on one."""
    best = np.inf
    for k in range(len(segments)):
        ax, ay, bx, by, half = segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3], segments[k, 4]
        ex, ey = bx - ax, by - ay
        t = ((x - ax) * ex + (y - ay) * ey) / max(ex * ex + ey * ey, 1e-12)
        t = min(1.0, max(0.0, t))
        d = math.hypot(x - ax - t * ex, y - ay - t * ey) - half
        if d < best:
            best = d
    return max(0.0, best)


def polyline_arcs(polyline: np.ndarray) -> np.ndarray:
    """Arc length [m] from the first vertex of a polyline (k, 2) to each of its vertices."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(polyline, axis=0).T))])


@functools.lru_cache(maxsize=None)
def net_geometry(net_file: str) -> NetGeometry:
    """The geometry of a net file, read once per process."""
    return NetGeometry(net_file)


def movement_edges(route_id: str) -> tuple[str, str]:
    """(in edge, out edge) of a route id ``FROM_TO``."""
    from_arm, to_arm = route_id.split("_")
    return f"{from_arm}_in", f"{to_arm}_out"
