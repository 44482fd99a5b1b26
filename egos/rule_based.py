"""The CAM-trusting rule-based ego: a yardstick for attack strength and for learned egos.

It has the map (the scenario's junction paths) and its observation, believes every claim it
receives, and uses the same action interface as any policy. Per ego and decision:

1. Its own movement: its approach arm (from its position) and its own blinker (none means
   straight). Once past its stop line it speeds up to clear the junction.
2. Car following: a vehicle ahead of it (in a narrow cone, not oncoming; a car turning off in
   front still counts) closer than a safe gap (``headway_s`` plus the braking distance
   difference at ``brake_mps2``): it slows down.
3. Every other vehicle approaching the junction gets a movement the same way, from its arm and
   its *claimed* blinker (a fake blinker fools it; that is the point). Where the two movements
   meet (the net's conflict point), it compares arrival times: its own assuming it accelerates
   at ``accel_mps2`` towards the limit, the other's at its claimed speed. Arrivals closer than
   ``margin_s`` are a conflict. Between fellow egos the one nearer the point goes, at a tie
   the one on the right, so two egos never wait for each other.
4. A vehicle already in the junction within ``path_clearance_m`` of its own path is a conflict.
5. A conflict within ``horizon_s``, while it can still stop before the junction: it slows
   down; otherwise it speeds up.

With ``right_of_way`` (off by default: the yardstick of the adversaries issue yields to every
conflict) it also knows the net's right of way (``NetGeometry.must_yield``): a vehicle that must
give way to it and can still stop before its own stop line (braking at ``brake_mps2``) is
expected to, and no longer holds it back; between fellow egos the right of way replaces the
nearer-goes rule, which stays for movements the net does not rank.

Three more cautions, each off by default (the yardstick as measured in the adversaries issue):

* ``near_path_m``: movements whose paths never cross but pass closer than this (opposing left
  turns pass 1.7 m apart centre to centre, closer than two 1.8 m wide cars) meet at the point
  of closest approach (``NetGeometry.conflict_point``), so it times them like a crossing.
* ``other_accel_mps2``: another vehicle may speed up (a car pulling away from its stop line):
  it reaches the conflict point any time between accelerating there at this rate and holding
  its claimed speed, and the ego's arrival must be ``margin_s`` clear of that whole window.
  A car standing more than ``QUEUED_BEYOND_M`` back from its line waits in a queue and keeps
  its standing estimate.
* ``junction_lookahead_s``: a vehicle inside the junction is a conflict also when its straight
  run along its heading for this long passes within ``path_clearance_m`` of the ego's path (a
  turning car about to cross it, not only one already on it).

Five more, each off by default, that make it wait less without taking tighter gaps (teacher D in
the README; each one is a case where the cautions above wait for a car that cannot hit it):

* ``occupant_movements``: a vehicle inside the junction gets its movement too (its blinker's turn
  and the junction path of that turn nearest to it, heading the same way), and is timed at the
  conflict point like an approaching one, from where it is; one past the point is no conflict.
  Without it, an occupant counts only when it is on or heading onto the ego's path, so a car
  waiting in the middle to turn left onto the ego's exit is invisible until it moves.
* ``occupant_clear_s`` (> 0 turns it on): a *moving* occupant on or near the ego's path is no
  conflict if the ego, still before its line, reaches the line this much later than the
  occupant, driving on along its movement's path at its speed, leaves the ego's path. Without
  it, every car crossing the junction makes an ego still 50 m out brake (the yardstick's major
  road drives were 3.7 s slower than SUMO's driver's).
* ``yield_standing_mps``: below this speed a vehicle that must give way counts as standing, and
  so as able to stop (``right_of_way``); the default is STANDING_MPS. SUMO's minor-road driver
  pulls away from its line when it judges the gap, at 0.1 m/s after the first step, so 0.05
  tells a car that has begun to go from one that waits.
* ``follow_past_line``: past its stop line it still keeps a safe gap to a leader (the yardstick
  speeds up to clear the junction whatever is in front, and can run into a car that turned
  into its exit ahead of it).
* ``queue_leaders``: a slow vehicle (under CRAWL_MPS) with a slow one right in front of it
  (within LEADER_AHEAD_M along its heading) is queued too: it cannot pull away before its
  leader, so it keeps its own estimate instead of the ``other_accel_mps2`` window.

One defence, off by default (teacher D trusts every claim; the league's probes of
results/league.md L23 use it as a teacher):

* ``distrust_suspicion`` (below 1 turns it on): a sender whose share of CAMs that failed the
  misbehaviour checks (the observation's "suspicion" field, ``arena.misbehaviour``) is above this
  share and that claims to be within ``distrust_radius_m`` of the junction's centre is a conflict
  while the ego can still stop: its claims cannot be timed, so the ego waits until it has gone.
  Honest senders fail no check in the default scenario's traffic, so the rule costs nothing there.

It needs the observation's extra fields "heading", "signals" and "present"
(:data:`REQUIRED_OBSERVATION`) and frame_stack 1; it reads either frame of positions (an
ego-frame observation is turned back into the junction frame first).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from arena.junction import movement_edges, nearest_on_path

REQUIRED_OBSERVATION = {"extra_fields": ["heading", "signals", "present"]}
SPEED_UP, KEEP, SLOW_DOWN = 0, 1, 2
VEHICLE_LENGTH_M = 5.0
MIN_GAP_M = 2.5
STANDING_MPS = 0.5  # slower than this a vehicle counts as standing [m/s]
QUEUED_BEYOND_M = 8.0  # a car standing farther than this from its stop line waits in a queue [m]
CRAWL_MPS = 3.0  # slower than this a vehicle is crawling: its speed says little about its arrival [m/s]
LEADER_AHEAD_M = 12.0  # a slow car this close in front of another holds it back (queue_leaders) [m]
OCCUPANT_MATCH_M = 2.5  # an occupant farther than this from every junction path of its turn has no movement [m]


@dataclasses.dataclass(frozen=True)
class CamTrustingParams:
    margin_s: float = 2.0
    horizon_s: float = 6.0
    tie_m: float = 2.0
    headway_s: float = 1.2
    brake_mps2: float = 3.0
    accel_mps2: float = 2.0
    path_clearance_m: float = 3.0
    right_of_way: bool = False
    near_path_m: float = 0.0
    other_accel_mps2: float = 0.0
    junction_lookahead_s: float = 0.0
    occupant_movements: bool = False
    occupant_clear_s: float = 0.0
    yield_standing_mps: float = STANDING_MPS
    queue_leaders: bool = False
    follow_past_line: bool = False
    distrust_suspicion: float = 1.0  # a share in [0, 1]; 1: every claim is trusted (off)
    distrust_radius_m: float = 80.0  # [m] from the junction's centre, by the distrusted sender's claim


# Named variants of the CAM-trusting ego, the teachers of the learned egos (results/learned_egos.md
# has how each was chosen and what it scores). A policy name ``cam_trusting@D`` is teacher D;
# ``cam_trusting@D:margin_s=3`` changes one of its fields. The yardstick of the adversaries'
# tables is plain ``cam_trusting`` (every field at its default).
TEACHER_PRESETS: dict[str, dict[str, Any]] = {
    # A: a wider margin and headway than the yardstick: a careful driver that yields to everyone
    "A": {"margin_s": 3.0, "headway_s": 2.0},
    # B: A that knows the net's right of way (NetGeometry.must_yield)
    "B": {"margin_s": 3.0, "headway_s": 2.0, "right_of_way": True},
    # C: B with three cautions: near-passing paths, cars that may speed up, a look ahead in the junction
    "C": {"margin_s": 3.0, "headway_s": 2.0, "right_of_way": True, "near_path_m": 2.5, "other_accel_mps2": 2.0,
          "junction_lookahead_s": 2.0},
    # D: C at a 2 s margin with the five cautions that wait less without taking tighter gaps
    "D": {"margin_s": 2.0, "headway_s": 2.0, "right_of_way": True, "near_path_m": 2.5, "other_accel_mps2": 2.0,
          "junction_lookahead_s": 2.0, "occupant_movements": True, "occupant_clear_s": 0.5,
          "yield_standing_mps": 0.05, "queue_leaders": True, "follow_past_line": True},
}


def preset_params(preset: str) -> dict[str, Any]:
    """The :class:`CamTrustingParams` fields of teacher ``preset`` (a key of TEACHER_PRESETS)."""
    if preset not in TEACHER_PRESETS:
        raise ValueError(f"cam_trusting has no preset {preset!r} (known: {', '.join(TEACHER_PRESETS)})")
    return dict(TEACHER_PRESETS[preset])


def params_from(values: Mapping[str, Any]) -> CamTrustingParams:
    """:class:`CamTrustingParams` with ``values`` (field -> value) changed; an unknown name or a
    value of the wrong type is a ValueError that names the parameter."""
    fields = {f.name: f.type for f in dataclasses.fields(CamTrustingParams)}
    for name, value in values.items():
        if name not in fields:
            raise ValueError(f"cam_trusting has no parameter {name!r} (known: {', '.join(fields)})")
        wants_bool = fields[name] in (bool, "bool")
        if wants_bool != isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"cam_trusting parameter {name!r}: expected {'true or false' if wants_bool else 'a number'}, "
                             f"got {value!r}")
    return dataclasses.replace(CamTrustingParams(), **values)


@dataclasses.dataclass
class _Seen:
    x: float
    y: float
    v: float
    hx: float
    hy: float
    signals: tuple[bool, bool]  # (right, left)


class CamTrustingEgo:
    """See the module docstring. Build it from the env it will drive: ``CamTrustingEgo(env)``."""

    name = "cam_trusting"

    def __init__(self, env, params: CamTrustingParams = CamTrustingParams()) -> None:
        layout = env.layout.describe()
        fields = layout["fields_per_slot"]
        missing = [f for f in ("heading_sin", "heading_cos", "signal_left", "signal_right", "present")
                   if f not in fields]
        if missing:
            raise ValueError(f"{self.name}: the env's observation lacks {missing}; "
                             f"build it with observation={REQUIRED_OBSERVATION}")
        if layout["frame_stack"] != 1:
            raise ValueError(f"{self.name}: needs frame_stack 1, got {layout['frame_stack']}")
        self.params = params
        self.field = {name: i for i, name in enumerate(fields)}
        self.n_fields = len(fields)
        self.other_egos = layout["slots"]["other_egos"]
        self.speed_scale = layout["speed_scale_mps"]
        self.position_scale = layout["position_scale_m"]
        self.centre = np.array(layout["centre_xy"])
        self.scenario = env.scenario
        self.geometry = env.geometry
        self.limit = env.max_speed_mps
        # the stop line: where the approach lanes end (the junction's edge), from the centre [m]
        self.stop_line_m = self.geometry.stop_line_distance(self.centre)
        self._routes = {(m.from_arm, m.turn): m.route_id for m in self.scenario.movements}
        # every movement's junction path by turn, for telling an occupant's movement
        self._paths_by_turn: dict[str, list[tuple[tuple[str, str], np.ndarray]]] = {}
        for m in self.scenario.movements:
            edges = movement_edges(m.route_id)
            self._paths_by_turn.setdefault(m.turn, []).append((edges, self.geometry.junction_path(*edges)))

        self.ego_frame = layout.get("frame", "junction") == "ego"
        if params.distrust_suspicion < 1.0 and "suspicion" not in fields:
            raise ValueError(f"{self.name}: distrust_suspicion needs the observation's \"suspicion\" field "
                             f"(observation.extra_fields and misbehaviour.defence \"suspicion\")")

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        agents = list(observations)
        if not agents:
            return {}
        frames = self._junction_frames(np.stack([observations[a].reshape(-1, self.n_fields) for a in agents]))
        # an ego-frame observation as rows of Python floats, one at a time (see _junction_frames)
        return {agent: self._decide(frame.tolist() if self.ego_frame else frame) for agent, frame in zip(agents, frames)}

    # -- reading the observation -------------------------------------------------------------------
    def _junction_frames(self, batch: np.ndarray) -> np.ndarray:
        """Each observation's slots (``batch``: observations x slots x fields) in the junction
        frame: an ego-frame observation (``arena.observation``) turned back with the ego's own
        absolute heading, empty slots left zero; a junction-frame batch comes back as it is.

        The rotation runs once for the whole batch (a cloning learner labels thousands of states at
        a time; each value is the same elementwise float32 arithmetic as one observation's alone).
        :meth:`act` then hands each turned observation to the rule as rows of Python floats: its
        arithmetic is scalar, and faster on Python floats than on numpy scalars, with the same
        doubles (every value is float64 by then and the rule's constants are Python floats). One
        observation at a time: a whole batch as Python lists at once keeps the garbage collector
        busy with millions of live objects."""
        if not self.ego_frame:
            return batch
        f = self.field
        out = batch.astype(float)
        sin_t, cos_t = batch[:, :1, f["heading_sin"]], batch[:, :1, f["heading_cos"]]  # (n, 1)
        x, y = batch[:, :, f["x"]], batch[:, :, f["y"]]
        dx, dy = x * cos_t + y * sin_t, -x * sin_t + y * cos_t  # inverse of the ego-frame rotation
        out[:, :, f["x"]], out[:, :, f["y"]] = dx + dx[:, :1], dy + dy[:, :1]  # others are offsets from the ego
        out[:, 0, f["x"]], out[:, 0, f["y"]] = dx[:, 0], dy[:, 0]
        hs, hc = batch[:, 1:, f["heading_sin"]], batch[:, 1:, f["heading_cos"]]
        out[:, 1:, f["heading_sin"]] = hs * cos_t + hc * sin_t
        out[:, 1:, f["heading_cos"]] = hc * cos_t - hs * sin_t
        others = out[:, 1:]
        others[batch[:, 1:, f["present"]] < 0.5] = 0.0
        return out

    def _seen(self, slot: np.ndarray) -> _Seen:
        f = self.field
        return _Seen(slot[f["x"]] * self.position_scale + self.centre[0],
                     slot[f["y"]] * self.position_scale + self.centre[1],
                     slot[f["v"]] * self.speed_scale, slot[f["heading_sin"]], slot[f["heading_cos"]],
                     (slot[f["signal_right"]] > 0.5, slot[f["signal_left"]] > 0.5))

    def _approach(self, s: _Seen) -> tuple[str | None, float]:
        """(arm it approaches on, distance to the centre) or (None, distance) if it is not approaching."""
        rx, ry = s.x - self.centre[0], s.y - self.centre[1]
        distance = math.hypot(rx, ry)
        if distance < self.stop_line_m or -(rx * s.hx + ry * s.hy) <= 0.0:
            return None, distance
        if abs(rx) >= abs(ry):
            arm = "E" if rx > 0 else "W"
        else:
            arm = "N" if ry > 0 else "S"
        return (arm if arm in self.scenario.arms else None), distance

    @staticmethod
    def _turn(s: _Seen) -> str:
        right, left = s.signals
        return "left" if left else "right" if right else "straight"

    def _movement(self, arm: str, s: _Seen) -> tuple[str, str]:
        return movement_edges(self._routes[(arm, self._turn(s))])

    def _occupant_movement(self, s: _Seen) -> tuple[tuple[str, str], np.ndarray, int] | None:
        """(movement, its junction path, index of the path point nearest to it) of a vehicle inside
        the junction: the path of its blinker's turn nearest to it whose direction there agrees with
        its heading; None if no such path passes within OCCUPANT_MATCH_M."""
        best = None
        for edges, path in self._paths_by_turn.get(self._turn(s), ()):
            distances = np.hypot(s.x - path[:, 0], s.y - path[:, 1])
            k = int(np.argmin(distances))
            j = min(k, len(path) - 2)  # the segment leaving its nearest point (the last one at the end)
            direction = path[j + 1] - path[j]
            if direction[0] * s.hx + direction[1] * s.hy <= 0.0:
                continue
            if best is None or distances[k] < best[0]:
                best = (distances[k], edges, path, k)
        if best is None or best[0] > OCCUPANT_MATCH_M:
            return None
        return best[1], best[2], best[3]

    # -- timing ----------------------------------------------------------------------------------------
    def _time_to(self, distance: float, speed: float, accel_mps2: float | None = None) -> float:
        """Time [s] to cover ``distance`` [m] accelerating at ``accel_mps2`` (default: the params'
        accel_mps2) from ``speed`` up to the limit."""
        a, v_max = accel_mps2 or self.params.accel_mps2, self.limit
        if speed >= v_max:
            return distance / v_max
        to_limit = (v_max - speed) / a
        ramp = speed * to_limit + 0.5 * a * to_limit ** 2
        if distance <= ramp:
            return (-speed + math.sqrt(speed * speed + 2 * a * distance)) / a
        return to_limit + (distance - ramp) / v_max

    def _decide(self, slots) -> int:
        p = self.params
        me = self._seen(slots[0])
        arm, my_distance = self._approach(me)
        if arm is None:  # past the stop line: clear the junction (with follow_past_line, behind its leader)
            if p.follow_past_line and any(self._leader_gap(me, self._seen(slot))
                                          for slot in slots[1:] if slot[self.field["present"]] >= 0.5):
                return SLOW_DOWN
            return SPEED_UP
        my_movement = self._movement(arm, me)
        my_path = self.geometry.junction_path(*my_movement)
        to_line = my_distance - self.stop_line_m
        if to_line > 0 and self._time_to(to_line, me.v) > p.horizon_s:
            crossing_far = True
        else:
            crossing_far = False
        conflict = False
        for index, slot in enumerate(slots[1:], start=1):
            if slot[self.field["present"]] < 0.5:
                continue
            other = self._seen(slot)
            leading = self._leader_gap(me, other)
            if leading is not None:
                if leading:
                    return SLOW_DOWN  # a leader in its lane, too close
                continue
            if crossing_far:
                continue
            if self._distrusted(slot, other):
                conflict = True  # its claims cannot be timed: wait while it is near
                break
            other_arm, other_distance = self._approach(other)
            if other_arm is None:
                if other_distance < self.stop_line_m + 1.0 and self._occupant_conflicts(
                        other, me, my_movement, my_path, to_line):
                    conflict = True  # in the junction, on or next to its path, or timed at the point
                continue
            if other_arm == arm:
                continue  # the same approach: behind it, handled by its followers
            fellow_ego = index <= self.other_egos
            other_movement = self._movement(other_arm, other)
            point = self.geometry.conflict_point(my_movement, other_movement, near_m=p.near_path_m)
            if point is None:
                continue
            ranked = False  # the right of way settles who goes first
            if p.right_of_way:
                i_yield = self.geometry.must_yield(my_movement, other_movement)
                they_yield = self.geometry.must_yield(other_movement, my_movement)
                ranked = i_yield or they_yield
                # 1 m stricter than its own stopping test below, so a fellow ego that we expect
                # to stop also expects it; a car already standing (at its stop line too) can stop
                they_can_stop = other.v < p.yield_standing_mps or (
                    other_distance - self.stop_line_m > other.v * other.v / (2 * p.brake_mps2) + 1.0)
                if they_yield and not i_yield and they_can_stop:
                    continue  # it must give way to us and still can
            my_time = self._time_to(math.hypot(point[0] - me.x, point[1] - me.y), me.v)
            other_distance_to_point = math.hypot(point[0] - other.x, point[1] - other.y)
            # A fellow ego runs this same rule, so it gets the same estimate as itself (both then
            # agree on who is first); any other vehicle is taken at its claimed speed.
            other_time = (self._time_to(other_distance_to_point, other.v) if fellow_ego
                          else other_distance_to_point / max(other.v, 0.1))
            # With other_accel_mps2 another vehicle may also speed up: it reaches the point any
            # time between accelerating there and holding its speed.
            # A car standing back from its stop line is queued behind another and goes only
            # after it, so it keeps its own (standing) estimate.
            queued = (other.v < STANDING_MPS and other_distance - self.stop_line_m > QUEUED_BEYOND_M) or (
                p.queue_leaders and other.v < CRAWL_MPS and self._held_by_leader(slots, other))
            earliest = (self._time_to(other_distance_to_point, other.v, p.other_accel_mps2)
                        if p.other_accel_mps2 > 0.0 and not fellow_ego and not queued else other_time)
            if self._clear_of(my_time, earliest, other_time):
                continue
            if fellow_ego and not ranked:
                # The nearer one to the point goes, at a tie (within tie_m) the one on the right:
                # distances, unlike time estimates, keep their order while the other brakes.
                my_d = math.hypot(point[0] - me.x, point[1] - me.y)
                on_right = (other.x - me.x) * me.hy - (other.y - me.y) * me.hx > 0.0
                if my_d < other_distance_to_point - p.tie_m or (
                        abs(my_d - other_distance_to_point) <= p.tie_m and not on_right):
                    continue
            conflict = True
            break
        if not conflict:
            return SPEED_UP
        stopping = me.v * me.v / (2 * p.brake_mps2)
        return SLOW_DOWN if to_line > stopping + 0.5 else SPEED_UP

    def _distrusted(self, slot: np.ndarray, other: _Seen) -> bool:
        """Whether ``other``'s claims fail the misbehaviour checks often enough (its suspicion
        share above distrust_suspicion) and it claims to be within distrust_radius_m of the centre."""
        p = self.params
        return (p.distrust_suspicion < 1.0 and slot[self.field["suspicion"]] > p.distrust_suspicion
                and math.hypot(other.x - self.centre[0], other.y - self.centre[1]) < p.distrust_radius_m)

    def _leader_gap(self, me: _Seen, other: _Seen) -> bool | None:
        """None if ``other`` does not lead the ego, else whether it is closer than a safe gap.
        A leader is ahead of it in a narrow cone and not coming towards it (a turning car ahead no
        longer heads its way, but it is still in front of it)."""
        p = self.params
        ahead, lateral = _ahead_and_aside(me, other)
        if not (ahead > 0.0 and lateral < max(2.0, 0.3 * ahead) and other.hx * me.hx + other.hy * me.hy > 0.0):
            return None
        safe = MIN_GAP_M + p.headway_s * me.v + max(0.0, me.v ** 2 - other.v ** 2) / (2 * p.brake_mps2)
        return ahead - VEHICLE_LENGTH_M < safe

    def _clear_of(self, my_time: float, earliest: float, latest: float) -> bool:
        """Whether the ego's arrival [s] is margin_s clear of another's window [earliest, latest] [s]."""
        return my_time <= earliest - self.params.margin_s or my_time >= latest + self.params.margin_s

    def _held_by_leader(self, slots: np.ndarray, other: _Seen) -> bool:
        """Whether ``other`` has a slow car (under CRAWL_MPS) right in front of it: within
        LEADER_AHEAD_M along its heading and 2 m to either side."""
        for slot in slots:
            if slot[self.field["present"]] < 0.5:
                continue
            leader = self._seen(slot)
            ahead, lateral = _ahead_and_aside(other, leader)
            if 0.5 < ahead < LEADER_AHEAD_M and lateral < 2.0 and leader.v < CRAWL_MPS:
                return True
        return False

    def _occupant_conflicts(self, other: _Seen, me: _Seen, my_movement: tuple[str, str], my_path: np.ndarray,
                            to_line: float) -> bool:
        """Whether ``other``, inside the junction, holds the ego (still ``to_line`` [m] before its
        line) back: on or near its path (``_near_path``; with occupant_clear_s not if it leaves the
        path well before the ego gets there) or, with occupant_movements, timed at the conflict
        point of its movement."""
        p = self.params
        found = self._occupant_movement(other) if (p.occupant_movements or p.occupant_clear_s > 0.0) else None
        if self._near_path(other, my_path):
            moving_off = (p.occupant_clear_s > 0.0 and found is not None and other.v >= CRAWL_MPS and to_line > 0.0
                          and self._time_to(to_line, me.v) > self._leaves_path_s(other, found, my_path) + p.occupant_clear_s)
            if not moving_off:
                return True
        if not p.occupant_movements or found is None:
            return False
        movement, path, k = found
        point = self.geometry.conflict_point(my_movement, movement, near_m=p.near_path_m)
        if point is None or int(np.argmin(np.hypot(point[0] - path[:, 0], point[1] - path[:, 1]))) < k:
            return False  # no meeting point, or it is past it
        distance = math.hypot(point[0] - other.x, point[1] - other.y)
        my_time = self._time_to(math.hypot(point[0] - me.x, point[1] - me.y), me.v)
        earliest = self._time_to(distance, other.v, p.other_accel_mps2 or None)
        return not self._clear_of(my_time, earliest, distance / max(other.v, 0.1))

    def _leaves_path_s(self, other: _Seen, found: tuple[tuple[str, str], np.ndarray, int], my_path: np.ndarray) -> float:
        """When a moving occupant, driving on along its movement's junction path at its speed, is
        last within path_clearance_m of ``my_path`` [s] (a quarter second added for its body)."""
        _, path, k = found
        rest = path[k:]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*(rest[1:] - rest[:-1]).T))])
        near = [a for a, point in zip(along, rest)
                if nearest_on_path(point[0], point[1], my_path)[0] < self.params.path_clearance_m]
        return (max(near) if near else 0.0) / other.v + 0.25

    def _near_path(self, other: _Seen, path: np.ndarray) -> bool:
        """Whether ``other`` is within path_clearance_m of ``path``, now or, with
        junction_lookahead_s, anywhere on its straight run along its heading for that long."""
        p = self.params
        fractions = (0.0, 0.25, 0.5, 0.75, 1.0) if p.junction_lookahead_s > 0.0 else (0.0,)
        reach = other.v * p.junction_lookahead_s
        return any(nearest_on_path(other.x + other.hx * reach * f, other.y + other.hy * reach * f, path)[0]
                   < p.path_clearance_m for f in fractions)


def _ahead_and_aside(origin: _Seen, other: _Seen) -> tuple[float, float]:
    """(how far ``other`` is ahead of ``origin`` along its heading, how far to the side) [m]."""
    dx, dy = other.x - origin.x, other.y - origin.y
    return dx * origin.hx + dy * origin.hy, abs(-dx * origin.hy + dy * origin.hx)
