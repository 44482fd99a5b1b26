"""The ego observation of eq. 2-3, built only from what the ego receives.

Per slot the fields are (v, x, y) [eq. 2], optionally followed by the extras of
``ObservationConfig.extra_fields``. The vector is, per frame (eq. 3):

    [ the ego itself | the other egos, nearest first | non-agent vehicles, nearest first ]

with fixed slot counts and zero-filled empty slots. The ego's own slot is its own state
(it knows its own speed and position); every other slot comes from the latest CAM in the
ego's neighbour table, i.e. a *claimed* state, which an adversary may have falsified.
Distances for the sorting are from the ego to the claimed positions. Scaling: v by the
speed limit, x and y by ``position_scale_m``.

Two frames for x, y and heading (``ObservationConfig.frame``):

* "junction" (eq. 2 as written): every position relative to the junction centre, east and
  north; headings absolute.
* "ego": every other vehicle relative to the ego, in the ego's heading frame (x to its right,
  y ahead), its heading relative to the ego's; the ego's own slot is its position relative to
  the junction centre turned into the same frame (on the approach y is minus the distance
  still to go) with its absolute heading, which tells the arm. A car ahead in the lane is
  then (0, small y) from every arm alike, not a small difference of two absolute positions
  (rear-end crashes on the approach were two thirds of a junction-frame PPO ego's collisions).
With ``frame_stack`` k > 1 the last k frames are concatenated, oldest first; at reset the
first frame fills every slot of the stack.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from arena.cam import HEADING, SIGNALS, SPEED, TIME, X, Y
from arena.config import ObservationConfig

SIGNAL_RIGHT, SIGNAL_LEFT = 1, 2


class ObservationLayout:
    """Sizes and field names of the observation; one builder for every ego."""

    def __init__(self, config: ObservationConfig, *, n_egos: int, speed_scale_mps: float,
                 position_scale_m: float, centre_xy: tuple[float, float]) -> None:
        self.config = config
        self.max_other_egos = n_egos - 1 if config.max_other_egos is None else config.max_other_egos
        self.slots = 1 + self.max_other_egos + config.max_vehicles
        names = ["v", "x", "y"]
        for extra in config.extra_fields:
            names += {"heading": ["heading_sin", "heading_cos"], "signals": ["signal_right", "signal_left"],
                      "present": ["present"], "suspicion": ["suspicion"]}[extra]
        self.field_names = tuple(names)
        self._codes = np.array([_CODE[name] for name in names], dtype=np.int64)
        self.fields_per_slot = len(names)
        self.frame_size = self.slots * self.fields_per_slot
        self.size = self.frame_size * config.frame_stack
        self.speed_scale = speed_scale_mps
        self.position_scale = position_scale_m
        self.centre = np.asarray(centre_xy, dtype=float)
        self.ego_frame = config.frame == "ego"

    def describe(self) -> dict:
        """The layout as data (written into checkpoints later, so sizes can be checked)."""
        return {
            "fields_per_slot": list(self.field_names),
            "slots": {"self": 1, "other_egos": self.max_other_egos, "vehicles": self.config.max_vehicles},
            "frame_stack": self.config.frame_stack,
            "frame": self.config.frame,
            "size": self.size,
            "speed_scale_mps": self.speed_scale,
            "position_scale_m": self.position_scale,
            "centre_xy": [float(v) for v in self.centre],
        }

    def frame(self, own_cam: np.ndarray, table: np.ndarray, fresh_after_s: float, own_slot: int,
              is_agent_slot: np.ndarray, suspicion: np.ndarray) -> np.ndarray:
        """One frame for an ego from its own state and its neighbour table.

        Args:
            own_cam: the ego's own state as a CAM row.
            table: the ego's neighbour table (slots, CAM_FIELDS): the latest claimed CAM per sender.
            fresh_after_s: entries with an older time are expired [s].
            own_slot: the ego's own slot in the table (skipped).
            is_agent_slot: (slots,) True for fellow egos.
            suspicion: (slots,) the share of each sender's CAMs that failed a plausibility check.
        """
        return _frame(own_cam, table, fresh_after_s, own_slot, is_agent_slot, suspicion, self.max_other_egos,
                      self.config.max_vehicles, self._codes, self.speed_scale, self.position_scale,
                      self.centre[0], self.centre[1], self.ego_frame)


def observed_cam_fields(config: ObservationConfig) -> frozenset[str]:
    """The CAM fields (``arena.cam.CAM_FIELDS``) an observation reads from received CAMs: time
    (which entries are fresh), position and speed always, heading and signals with those extra
    fields. A lie in any other field cannot reach the policy."""
    fields = {"time", "x", "y", "speed"}
    fields |= {name for name in ("heading", "signals") if name in config.extra_fields}
    return frozenset(fields)


# Field codes of the frame kernel, in the order ObservationLayout lists field names.
_CODE = {"v": 0, "x": 1, "y": 2, "heading_sin": 3, "heading_cos": 4, "signal_right": 5, "signal_left": 6,
         "present": 7, "suspicion": 8}


@njit(cache=True)
def _encode(row, suspicion, codes, speed_scale, position_scale, ox, oy, rotation_deg, heading_offset_deg, out):
    """One slot: position relative to (ox, oy) [m] turned into a frame whose y axis points along
    SUMO angle ``rotation_deg`` (0 = north, clockwise), heading minus ``heading_offset_deg``."""
    theta = math.radians(rotation_deg)
    dx, dy = row[X] - ox, row[Y] - oy
    for k in range(len(codes)):
        code = codes[k]
        if code == 0:
            out[k] = row[SPEED] / speed_scale
        elif code == 1:
            out[k] = (dx * math.cos(theta) - dy * math.sin(theta)) / position_scale
        elif code == 2:
            out[k] = (dx * math.sin(theta) + dy * math.cos(theta)) / position_scale
        elif code == 3:
            out[k] = math.sin(math.radians(row[HEADING] - heading_offset_deg))
        elif code == 4:
            out[k] = math.cos(math.radians(row[HEADING] - heading_offset_deg))
        elif code == 5:
            out[k] = 1.0 if (int(row[SIGNALS]) & SIGNAL_RIGHT) else 0.0
        elif code == 6:
            out[k] = 1.0 if (int(row[SIGNALS]) & SIGNAL_LEFT) else 0.0
        elif code == 7:
            out[k] = 1.0
        else:
            out[k] = suspicion


@njit(cache=True)
def _frame(own, table, fresh_after_s, own_slot, is_agent_slot, suspicion, max_other_egos, max_vehicles, codes,
           speed_scale, position_scale, cx, cy, ego_frame):
    fields = len(codes)
    frame = np.zeros((1 + max_other_egos + max_vehicles, fields), dtype=np.float32)
    buffer = np.empty(fields)
    # own slot relative to the centre; the ego frame turns it by the ego's heading
    if ego_frame:
        _encode(own, 0.0, codes, speed_scale, position_scale, cx, cy, own[HEADING], 0.0, buffer)
        ox, oy, rotation, heading_offset = own[X], own[Y], own[HEADING], own[HEADING]
    else:
        _encode(own, 0.0, codes, speed_scale, position_scale, cx, cy, 0.0, 0.0, buffer)
        ox, oy, rotation, heading_offset = cx, cy, 0.0, 0.0
    frame[0, :] = buffer
    n = len(table)
    distance = np.full(n, np.inf)
    for s in range(n):
        if s != own_slot and table[s, TIME] >= fresh_after_s:
            distance[s] = math.hypot(table[s, X] - own[X], table[s, Y] - own[Y])
    order = np.argsort(distance, kind="mergesort")  # nearest first, ties in slot order
    egos_filled, vehicles_filled = 0, 0
    for s in order:
        if distance[s] == np.inf:
            break
        if is_agent_slot[s]:
            if egos_filled == max_other_egos:
                continue
            row = 1 + egos_filled
            egos_filled += 1
        else:
            if vehicles_filled == max_vehicles:
                continue
            row = 1 + max_other_egos + vehicles_filled
            vehicles_filled += 1
        _encode(table[s], suspicion[s], codes, speed_scale, position_scale, ox, oy, rotation, heading_offset, buffer)
        frame[row, :] = buffer
    return frame.reshape(-1)
