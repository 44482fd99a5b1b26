"""The ego observation of eq. 2-3, built only from what the ego receives.

Per slot the fields are (v, x, y) [eq. 2], optionally followed by the extras of
``ObservationConfig.extra_fields``. The vector is, per frame (eq. 3):

    [ the ego itself | the other egos, nearest first | non-agent vehicles, nearest first ]

with fixed slot counts and zero-filled empty slots. The ego's own slot is its own state
(it knows its own speed and position); every other slot comes from the latest CAM in the
ego's neighbour table, i.e. a *claimed* state, which an adversary may have falsified.
Distances for the sorting are from the ego to the claimed positions. Scaling: v by the
speed limit, x and y (relative to the junction centre) by ``position_scale_m``.
With ``frame_stack`` k > 1 the last k frames are concatenated, oldest first; at reset the
first frame fills every slot of the stack.
"""
from __future__ import annotations

import numpy as np

from arena.cam import HEADING, SIGNALS, SPEED, X, Y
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
                      "present": ["present"]}[extra]
        self.field_names = tuple(names)
        self.fields_per_slot = len(names)
        self.frame_size = self.slots * self.fields_per_slot
        self.size = self.frame_size * config.frame_stack
        self.speed_scale = speed_scale_mps
        self.position_scale = position_scale_m
        self.centre = np.asarray(centre_xy, dtype=float)

    def describe(self) -> dict:
        """The layout as data (written into checkpoints later, so sizes can be checked)."""
        return {
            "fields_per_slot": list(self.field_names),
            "slots": {"self": 1, "other_egos": self.max_other_egos, "vehicles": self.config.max_vehicles},
            "frame_stack": self.config.frame_stack,
            "size": self.size,
        }

    def _encode(self, rows: np.ndarray) -> np.ndarray:
        """Slot features (n, fields) from CAM-like rows (n, >=7: time, x, y, speed, heading, accel, signals)."""
        out = np.empty((len(rows), self.fields_per_slot), dtype=np.float32)
        out[:, 0] = rows[:, SPEED] / self.speed_scale
        out[:, 1] = (rows[:, X] - self.centre[0]) / self.position_scale
        out[:, 2] = (rows[:, Y] - self.centre[1]) / self.position_scale
        col = 3
        for extra in self.config.extra_fields:
            if extra == "heading":
                rad = np.radians(rows[:, HEADING])
                out[:, col], out[:, col + 1] = np.sin(rad), np.cos(rad)
                col += 2
            elif extra == "signals":
                bits = rows[:, SIGNALS].astype(np.int64)
                out[:, col] = (bits & SIGNAL_RIGHT) > 0
                out[:, col + 1] = (bits & SIGNAL_LEFT) > 0
                col += 2
            else:  # present
                out[:, col] = 1.0
                col += 1
        return out

    def frame(self, own_cam: np.ndarray, rows: np.ndarray, is_agent: np.ndarray) -> np.ndarray:
        """One frame for an ego from its own state and its neighbour table.

        Args:
            own_cam: the ego's own state as a CAM row.
            rows: the latest claimed CAM row of each sender in the neighbour table.
            is_agent: (len(rows),) True for fellow egos.
        """
        frame = np.zeros((self.slots, self.fields_per_slot), dtype=np.float32)
        encoded = self._encode(np.vstack([own_cam[None, :], rows]))
        frame[0] = encoded[0]
        if len(rows):
            dist = np.hypot(rows[:, X] - own_cam[X], rows[:, Y] - own_cam[Y])
            offset = 1
            for mask, count in ((is_agent, self.max_other_egos), (~is_agent, self.config.max_vehicles)):
                idx = np.flatnonzero(mask)
                if count and len(idx):
                    nearest = idx[np.argsort(dist[idx], kind="stable")[:count]]
                    frame[offset:offset + len(nearest)] = encoded[1 + nearest]
                offset += count
        return frame.reshape(-1)
