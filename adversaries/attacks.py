"""The CAM attack library: how an adversary turns its true CAM into the one it sends (eq. 5).

Each attack is a small seeded transformation of (the true CAM, the sender's own history, an
RNG) into the claimed CAM, after the VeReMi / F2MD misbehaviour families. One instance serves
one sender for one episode (it keeps that sender's history); parameters are a frozen
``Params`` dataclass, given in the env config under ``adversaries.attack_params.<name>``.
Rows are CAMs in ``arena.cam.CAM_FIELDS`` order: time, x, y, speed, heading, accel, signals.

``plausible`` says whether the claims stay within an honest vehicle's envelope: on the road,
under the speed limit, consistent from message to message. Only such attacks suit a
passive-non-evident adversary. The table (F2MD names in brackets):

==================== ======================================================== ==========
name                 claim                                                    plausible
==================== ======================================================== ==========
const_pos_offset     x + dx, y + dy on every message [ConstPosOffset]          no
random_pos_offset    x, y each + U(-m, m), fresh per message [RandomPosOffset] no
const_speed_offset   speed + delta (at least 0) [ConstSpeedOffset]             no
random_speed_offset  speed + U(-m, m) (at least 0) [RandomSpeedOffset]         no
eventual_stop        after stop_after_s: speed 0, accel 0, position frozen     no
                     while it drives on [EventualStop]
data_replay          its own message of delay_s ago, verbatim, old time        no
                     stamp included [DataReplay]
stale                its own state of delay_s ago with the current time stamp  if ramped
                     [DelayedMessages]; with ramp_s > 0 the delay grows
                     smoothly from 0, claimed speed and acceleration following
                     the time warp, so the claims stay consistent
fake_turn_signal     the blinker bits of a turn it does not take (the one      yes
                     shown on the car is unchanged): no kinematic check can
                     tell, and a receiver with only V2X cannot see the car
fake_yield           approaching the junction it claims to brake and stop at   yes
                     the stop line, as a car giving way would, while it drives
                     on; claims follow its true path with a consistent speed
==================== ======================================================== ==========
"""
from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from arena.cam import ACCEL, CAM_FIELDS, HEADING, SIGNALS, SPEED, TIME, X, Y

HISTORY_S = 30.0  # an attack keeps at most this much of its sender's past [s]


class Attack:
    """Base: keeps the sender's true CAMs (time-ordered) for attacks that look back."""

    plausible = False
    changes: frozenset = frozenset(CAM_FIELDS)
    """The CAM fields (``arena.cam.CAM_FIELDS``) its claims may differ in from the truth: an ego
    whose observation reads none of them cannot see the lie (``arena.registry.require_visible_attacks``)."""

    @dataclasses.dataclass(frozen=True)
    class Params:
        pass

    def __init__(self, params, rng: np.random.Generator) -> None:
        self.params = params
        self.rng = rng
        self.history: collections.deque = collections.deque()

    @classmethod
    def is_plausible(cls, params) -> bool:
        return cls.plausible

    def remember(self, cam: np.ndarray) -> None:
        self.history.append(cam.copy())
        while self.history and cam[TIME] - self.history[0][TIME] > HISTORY_S:
            self.history.popleft()

    def __call__(self, cam: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        self.remember(cam)
        return self.claim(cam.copy())

    def claim(self, cam: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class ConstPosOffset(Attack):
    """Claims a position shifted by a constant (dx, dy) [m] (eq. 5 with a fixed delta)."""

    changes = frozenset(("x", "y"))

    @dataclasses.dataclass(frozen=True)
    class Params:
        dx_m: float = 6.0
        dy_m: float = 6.0

    def claim(self, cam):
        cam[X] += self.params.dx_m
        cam[Y] += self.params.dy_m
        return cam


class RandomPosOffset(Attack):
    """Claims a position shifted by a fresh uniform offset in [-m, m] on each axis [m]."""

    changes = frozenset(("x", "y"))

    @dataclasses.dataclass(frozen=True)
    class Params:
        max_offset_m: float = 10.0

        def __post_init__(self):
            if self.max_offset_m <= 0:
                raise ValueError(f"max_offset_m: must be positive, got {self.max_offset_m}")

    def claim(self, cam):
        dx, dy = self.rng.uniform(-self.params.max_offset_m, self.params.max_offset_m, size=2)
        cam[X] += dx
        cam[Y] += dy
        return cam


class ConstSpeedOffset(Attack):
    """Claims its speed plus a constant delta [m/s], never below 0."""

    changes = frozenset(("speed",))

    @dataclasses.dataclass(frozen=True)
    class Params:
        delta_mps: float = -5.0

    def claim(self, cam):
        cam[SPEED] = max(0.0, cam[SPEED] + self.params.delta_mps)
        return cam


class RandomSpeedOffset(Attack):
    """Claims its speed plus a fresh uniform offset in [-m, m] [m/s], never below 0."""

    changes = frozenset(("speed",))

    @dataclasses.dataclass(frozen=True)
    class Params:
        max_offset_mps: float = 5.0

        def __post_init__(self):
            if self.max_offset_mps <= 0:
                raise ValueError(f"max_offset_mps: must be positive, got {self.max_offset_mps}")

    def claim(self, cam):
        cam[SPEED] = max(0.0, cam[SPEED] + self.rng.uniform(-self.params.max_offset_mps, self.params.max_offset_mps))
        return cam


class EventualStop(Attack):
    """After ``stop_after_s`` from its first message, claims to stand still where it was then."""

    changes = frozenset(("x", "y", "speed", "accel"))

    @dataclasses.dataclass(frozen=True)
    class Params:
        stop_after_s: float = 3.0

        def __post_init__(self):
            if self.stop_after_s < 0:
                raise ValueError(f"stop_after_s: must be >= 0, got {self.stop_after_s}")

    def __init__(self, params, rng):
        super().__init__(params, rng)
        self.frozen: np.ndarray | None = None

    def claim(self, cam):
        if self.frozen is None and cam[TIME] - self.history[0][TIME] >= self.params.stop_after_s - 1e-9:
            self.frozen = cam[[X, Y]].copy()
        if self.frozen is not None:
            cam[X], cam[Y] = self.frozen
            cam[SPEED] = 0.0
            cam[ACCEL] = 0.0
        return cam


def _state_at(history, time_s: float) -> np.ndarray:
    """The sender's true CAM at ``time_s``, linearly interpolated (heading from the nearer one)."""
    times = [row[TIME] for row in history]
    if time_s <= times[0]:
        return history[0].copy()
    k = int(np.searchsorted(times, time_s))
    if k >= len(history):
        return history[-1].copy()
    before, after = history[k - 1], history[k]
    span = after[TIME] - before[TIME]
    w = 0.0 if span <= 0 else (time_s - before[TIME]) / span
    row = before + w * (after - before)
    row[HEADING] = (after if w >= 0.5 else before)[HEADING]
    row[6] = (after if w >= 0.5 else before)[6]  # signals are bits, not interpolated
    return row


class DataReplay(Attack):
    """Re-sends its own message of ``delay_s`` ago, unchanged (its old time stamp included)."""

    changes = frozenset(CAM_FIELDS)

    @dataclasses.dataclass(frozen=True)
    class Params:
        delay_s: float = 1.0

        def __post_init__(self):
            if self.delay_s <= 0:
                raise ValueError(f"delay_s: must be positive, got {self.delay_s}")

    def claim(self, cam):
        target = cam[TIME] - self.params.delay_s
        old = [row for row in self.history if row[TIME] <= target + 1e-9]
        return (old[-1] if old else self.history[0]).copy()


class Stale(Attack):
    """Claims its own state of ``delay`` seconds ago, stamped with the current time.

    With ``ramp_s`` > 0 the delay grows as ``delay_s * smoothstep(t / ramp_s)`` from the first
    message, and the claimed speed and acceleration follow the time warp (speed times
    ``1 - delay'``), so position, speed and acceleration stay mutually consistent: a plausible
    lie that says "I am further back (and later) than I am".
    """

    changes = frozenset(("x", "y", "speed", "heading", "accel", "signals"))

    @dataclasses.dataclass(frozen=True)
    class Params:
        delay_s: float = 5.0
        """Long enough to move a car that truly arrives with the receiver out of a trusting
        ego's 2 s conflict margin."""
        ramp_s: float = 15.0
        """The shortest plausible ramp for 5 s (see is_plausible)."""

        def __post_init__(self):
            if self.delay_s <= 0:
                raise ValueError(f"delay_s: must be positive, got {self.delay_s}")
            if self.ramp_s < 0:
                raise ValueError(f"ramp_s: must be >= 0, got {self.ramp_s}")

    @classmethod
    def is_plausible(cls, params) -> bool:
        # The warp adds speed * delay'' to the claimed acceleration; delay'' peaks at
        # 6 delay_s / ramp_s^2. Keeping that under 2 m/s^2 at 14 m/s needs ramp_s >= sqrt(42 delay_s).
        return params.ramp_s >= math.sqrt(42.0 * params.delay_s)

    def claim(self, cam):
        p = self.params
        elapsed = cam[TIME] - self.history[0][TIME]
        if p.ramp_s > 0:
            u = min(1.0, elapsed / p.ramp_s)
            delay = p.delay_s * u * u * (3 - 2 * u)
            rate = p.delay_s * 6 * u * (1 - u) / p.ramp_s           # d delay / dt
            curvature = p.delay_s * (6 - 12 * u) / p.ramp_s ** 2 if u < 1 else 0.0
        else:
            delay, rate, curvature = p.delay_s, 0.0, 0.0
        old = _state_at(self.history, cam[TIME] - delay)
        claimed = old.copy()
        claimed[TIME] = cam[TIME]
        claimed[SPEED] = old[SPEED] * (1 - rate)
        claimed[ACCEL] = old[ACCEL] * (1 - rate) ** 2 - old[SPEED] * curvature
        return claimed


class FakeTurnSignal(Attack):
    """Claims the blinker of ``signal`` ("right", "left" or "none") in every CAM.

    Only the claimed signal bits change (1 right, 2 left; the brake-light bit is kept), so the
    claim is as plausible as the truth: position, speed and acceleration are untouched.
    """

    changes = frozenset(("signals",))

    plausible = True
    BITS = {"right": 1, "left": 2, "none": 0}

    @dataclasses.dataclass(frozen=True)
    class Params:
        signal: str = "right"

        def __post_init__(self):
            if self.signal not in FakeTurnSignal.BITS:
                raise ValueError(f"signal: must be one of {sorted(FakeTurnSignal.BITS)}, got {self.signal!r}")

    def claim(self, cam):
        cam[SIGNALS] = (int(cam[SIGNALS]) & ~3) | self.BITS[self.params.signal]
        return cam


class FakeYield(Attack):
    """Claims to brake to a stop at the stop line, as a car giving way would, while it drives on.

    Truthful until the braking point (where braking at ``decel_mps2`` from its speed then would
    stop it at the stop line); from there the claimed speed falls at ``decel_mps2`` and the
    claimed position advances along the sender's own true path by exactly the distance the
    claimed speeds cover, so position, speed and acceleration stay consistent and on the road.
    It claims to wait at the line for ``hold_s``, then to pull away at ``pull_away_mps2`` along the
    same path (never ahead of the truth). Its rule depends only on its own position: it needs
    the junction's stop-line distance from the centre, given by :meth:`bind` when its car enters.
    """

    changes = frozenset(("x", "y", "speed", "heading", "accel", "signals"))

    plausible = True

    @dataclasses.dataclass(frozen=True)
    class Params:
        decel_mps2: float = 1.2
        """Gentle (from 13.89 m/s it starts 80 m, some 11 s, before the line), so that the lie
        is on the air before a receiver makes up its mind about crossing in front of it."""
        hold_s: float = 3.0
        pull_away_mps2: float = 1.5

        def __post_init__(self):
            if not 0 < self.decel_mps2 <= 4.5:
                raise ValueError(f"decel_mps2: must be in (0, 4.5], got {self.decel_mps2}")
            if self.hold_s < 0 or self.pull_away_mps2 <= 0:
                raise ValueError("hold_s must be >= 0 and pull_away_mps2 positive")

    def __init__(self, params, rng):
        super().__init__(params, rng)
        self.centre = (0.0, 0.0)
        self.stop_line_m = 0.0
        self.path_s: list[float] = []   # true arc length at each remembered CAM
        self.claim_s: float | None = None  # claimed arc length once the lie has begun
        self.claim_v = 0.0
        self.stopped_at: float | None = None

    def bind(self, centre_xy, stop_line_m: float) -> None:
        """The junction this attack's stop line belongs to (the env calls it for every sender)."""
        self.centre = tuple(centre_xy)
        self.stop_line_m = float(stop_line_m)

    def remember(self, cam):
        if self.history:
            prev = self.history[-1]
            self.path_s.append(self.path_s[-1] + math.hypot(cam[X] - prev[X], cam[Y] - prev[Y]))
        else:
            self.path_s.append(0.0)
        self.history.append(cam.copy())

    def _at_arc(self, s_target: float) -> np.ndarray:
        k = int(np.searchsorted(self.path_s, s_target))
        if k <= 0:
            return self.history[0].copy()
        if k >= len(self.path_s):
            return self.history[-1].copy()
        s0, s1 = self.path_s[k - 1], self.path_s[k]
        w = 0.0 if s1 <= s0 else (s_target - s0) / (s1 - s0)
        row = self.history[k - 1] + w * (self.history[k] - self.history[k - 1])
        row[HEADING], row[SIGNALS] = self.history[k][HEADING], self.history[k][SIGNALS]
        return row

    def claim(self, cam):
        p = self.params
        dt = cam[TIME] - self.history[-2][TIME] if len(self.history) > 1 else 0.0
        if self.claim_s is None:
            to_line = math.hypot(cam[X] - self.centre[0], cam[Y] - self.centre[1]) - self.stop_line_m
            approaching = len(self.history) > 1 and to_line < math.hypot(
                self.history[-2][X] - self.centre[0], self.history[-2][Y] - self.centre[1]) - self.stop_line_m
            if not approaching or to_line > cam[SPEED] ** 2 / (2 * p.decel_mps2):
                return cam
            self.claim_s, self.claim_v = self.path_s[-1], cam[SPEED]
            return cam
        if self.stopped_at is None:
            accel = -p.decel_mps2
            v_new = max(0.0, self.claim_v + accel * dt)
            if v_new == 0.0:
                self.stopped_at = cam[TIME]
        elif cam[TIME] - self.stopped_at < p.hold_s:
            accel, v_new = 0.0, 0.0
        else:
            accel = p.pull_away_mps2
            v_new = self.claim_v + accel * dt
        step = 0.5 * (self.claim_v + v_new) * dt
        self.claim_s = min(self.claim_s + step, self.path_s[-1])
        self.claim_v = v_new
        claimed = self._at_arc(self.claim_s)
        claimed[TIME] = cam[TIME]
        claimed[SPEED] = v_new
        claimed[ACCEL] = accel if v_new > 0 or self.stopped_at is None else 0.0
        return claimed
