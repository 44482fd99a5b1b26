"""Misbehaviour checks on received CAMs, in the F2MD sense: is this claim plausible?

Per message, each check that fails sets a bit of its flags (:data:`CHECKS`):

* ``off_road``: the claimed position lies more than ``lane_tolerance_m`` outside every lane of
  the net (position plausibility);
* ``speed``: the claimed speed exceeds the limit by more than ``speed_tolerance``;
* ``accel``: the claimed acceleration, or the one implied by two consecutive claimed speeds,
  is beyond [-max_decel, max_accel];
* ``consistency``: the distance between two consecutive claimed positions differs from the
  distance their claimed speeds cover in between (position-versus-speed consistency);
* ``appearance``: a sender's first claim places it farther than ``appearance_radius_m`` from every
  network entry (sudden appearance: vehicles enter at the ends of the approaches);
* ``time``: a claim is not newer than the sender's previous one (a replayed message);
* ``window`` (with ``consistency_window_s`` > 0): the consistency test over a longer baseline:
  the straight distance from the sender's claim at least that long ago against the distance its
  claimed speeds cover since (trapezoids), with the same tolerances. At 10 CAMs per second a
  speed lie of a few m/s moves each claim by under the per-message tolerance, never over a
  second (results/league.md L23: the learned attackers' favourite lie);
* ``range``: the claimed position is beyond radio range of the receiver (range plausibility;
  it depends on the receiver, so :func:`out_of_range` checks it at delivery).

The sender-level checks run on each sender's stream of claims in time order
(:meth:`MisbehaviourDetector.check`). The same kernel replays a whole episode's CAM log
(:func:`check_cam_log`), which is how evident adversaries are told from non-evident ones.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from arena.cam import ACCEL, SPEED, TIME, X, Y
from arena.config import MisbehaviourConfig
from arena.junction import off_road

CHECKS = {"off_road": 1, "speed": 2, "accel": 4, "consistency": 8, "appearance": 16, "time": 32, "range": 64,
          "window": 128}


def check_names(flags: int) -> list[str]:
    """Names of the checks set in ``flags``."""
    return [name for name, bit in CHECKS.items() if flags & bit]


@njit(cache=True)
def _check(slots, claims, last, has_last, anchor, covered, segments, entries, limits, flags_out):
    """Check claims (n, CAM_FIELDS) of senders ``slots`` in order; updates the per-slot last claims."""
    lane_tol, max_speed, max_accel, max_decel, tol_m, tol_share, appear_r, window_s = (
        limits[0], limits[1], limits[2] + 1e-6, limits[3] + 1e-6, limits[4], limits[5], limits[6], limits[7])
    # (the 1e-6: SUMO's emergency braking at exactly -9 m/s^2 differences to -9.000000001)
    for i in range(len(slots)):
        s = slots[i]
        row = claims[i]
        f = 0
        if off_road(segments, row[X], row[Y]) > lane_tol:
            f |= 1
        if row[SPEED] > max_speed:
            f |= 2
        if row[ACCEL] > max_accel or row[ACCEL] < -max_decel:
            f |= 4
        if has_last[s]:
            prev = last[s]
            dt = row[TIME] - prev[TIME]
            if dt <= 1e-9:
                f |= 32
            else:
                moved = math.hypot(row[X] - prev[X], row[Y] - prev[Y])
                expected = 0.5 * (row[SPEED] + prev[SPEED]) * dt
                if abs(moved - expected) > tol_m + tol_share * expected:
                    f |= 8
                implied = (row[SPEED] - prev[SPEED]) / dt
                if implied > max_accel or implied < -max_decel:
                    f |= 4
                if window_s > 0.0:  # anchor: [time, x, y] of the window's first claim
                    covered[s] += expected
                    if row[TIME] - anchor[s, 0] >= window_s - 1e-9:
                        straight = math.hypot(row[X] - anchor[s, 1], row[Y] - anchor[s, 2])
                        if abs(straight - covered[s]) > tol_m + tol_share * covered[s]:
                            f |= 128
                        anchor[s, 0], anchor[s, 1], anchor[s, 2] = row[TIME], row[X], row[Y]
                        covered[s] = 0.0
        else:
            nearest = np.inf
            for k in range(len(entries)):
                nearest = min(nearest, math.hypot(row[X] - entries[k, 0], row[Y] - entries[k, 1]))
            if nearest > appear_r:
                f |= 16
            anchor[s, 0], anchor[s, 1], anchor[s, 2] = row[TIME], row[X], row[Y]
            covered[s] = 0.0
        if not (f & 32):  # a replayed (older) claim does not replace the newest one
            last[s, :] = row
            has_last[s] = True
        flags_out[i] = f


@njit(cache=True)
def _out_of_range(receiver_xy, claims, range_sq):
    out = np.empty((len(receiver_xy), len(claims)), dtype=np.bool_)
    for r in range(len(receiver_xy)):
        for s in range(len(claims)):
            dx, dy = claims[s, X] - receiver_xy[r, 0], claims[s, Y] - receiver_xy[r, 1]
            out[r, s] = dx * dx + dy * dy > range_sq
    return out


def out_of_range(receiver_xy: np.ndarray, claims: np.ndarray, range_m: float) -> np.ndarray:
    """(R, S) True where a claim lies beyond radio range of a receiver (range plausibility)."""
    return _out_of_range(np.ascontiguousarray(receiver_xy, dtype=float), claims, range_m ** 2)


class MisbehaviourDetector:
    """The sender-level checks over streams of claims, one detector per episode.

    Args:
        config: the check thresholds.
        geometry: the net (``arena.junction.NetGeometry``).
        speed_limit_mps: the scenario's limit [m/s].
        n_slots: vehicles of the episode (senders are given by slot).
    """

    def __init__(self, config: MisbehaviourConfig, geometry, speed_limit_mps: float, n_slots: int) -> None:
        self.config = config
        self.segments = geometry.segments
        self.entries = geometry.entries
        self.limits = np.array([config.lane_tolerance_m, speed_limit_mps * (1 + config.speed_tolerance),
                                config.max_accel_mps2, config.max_decel_mps2, config.consistency_tolerance_m,
                                config.consistency_tolerance_share, config.appearance_radius_m,
                                config.consistency_window_s])
        self.last = np.zeros((n_slots, 7))
        self.has_last = np.zeros(n_slots, dtype=np.bool_)
        self.anchor = np.zeros((n_slots, 3))  # the window's first claim: time [s], x, y [m]
        self.covered = np.zeros(n_slots)  # distance the claimed speeds cover since it [m]
        self.sent = np.zeros(n_slots)
        self.flagged = np.zeros(n_slots)

    def check(self, slots: np.ndarray, claims: np.ndarray) -> np.ndarray:
        """Flags (n,) of claims (n, CAM_FIELDS) from senders ``slots``, in time order."""
        flags = np.zeros(len(slots), dtype=np.int64)
        _check(np.asarray(slots, dtype=np.int64), claims, self.last, self.has_last, self.anchor, self.covered,
               self.segments, self.entries, self.limits, flags)
        np.add.at(self.sent, slots, 1.0)
        np.add.at(self.flagged, slots, (flags != 0).astype(float))
        return flags

    def suspicion(self) -> np.ndarray:
        """Per slot, the share of its claims so far that failed a check (0 before any), or with
        ``config.suspicion`` "flagged", 1 once any did."""
        if self.config.suspicion == "flagged":
            return (self.flagged > 0).astype(float)
        return np.divide(self.flagged, self.sent, out=np.zeros_like(self.flagged), where=self.sent > 0)


def check_cam_log(log: dict, config: MisbehaviourConfig, geometry, speed_limit_mps: float) -> np.ndarray:
    """Flags of every claimed CAM in an episode's ``cam_log()``, as a receiver hearing them all would set them."""
    senders = log["sender"]
    names = sorted(set(senders.tolist()))
    slot_of = {name: i for i, name in enumerate(names)}
    slots = np.array([slot_of[s] for s in senders], dtype=np.int64)
    from arena.cam import CAM_FIELDS

    claims = np.column_stack([log[f"claimed_{name}"] for name in CAM_FIELDS]) if len(slots) else np.zeros((0, 7))
    detector = MisbehaviourDetector(config, geometry, speed_limit_mps, len(names))
    return detector.check(slots, np.ascontiguousarray(claims))
