"""Top-down frames of the intersection, and episodes as animated GIFs.

A frame shows the roads (lane shapes read from SUMO once per scenario), the intersection zone,
every vehicle's true footprint (egos blue, honest vehicles grey, adversaries red), and, where a
vehicle's latest claimed CAM position differs from its true position by more than
``CLAIM_SHOWN_ABOVE_M``, a hollow marker at the claim joined to the truth by a line. Crashes are
marked with a red cross where they happened. Drawing uses Pillow, so no display is needed.
"""
from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from arena.cam import X, Y
from arena.geometry import N_VERTICES, back_point, footprint

ROLE_COLOURS = {"ego": (30, 100, 255), "honest": (150, 150, 150), "adversary": (220, 40, 40)}
CLAIM_SHOWN_ABOVE_M = 0.5
BACKGROUND = (245, 245, 240)
ROAD = (60, 60, 60)


class TopDownRenderer:
    """Draws frames of one scenario.

    Args:
        scenario: the scenario (for the junction centre).
        zone_radius_m: radius of the intersection zone to outline [m].
        size_px: width and height of the frame [px].
        view_radius_m: half the width of the area shown [m]; None shows the whole approaches.
    """

    def __init__(self, scenario, zone_radius_m: float, size_px: int = 800, view_radius_m: float | None = None) -> None:
        self.scenario = scenario
        self.zone_radius_m = zone_radius_m
        self.size = size_px
        self.view = scenario.approach_length_m + 5.0 if view_radius_m is None else view_radius_m
        self.scale = size_px / (2 * self.view)
        self._lanes = None

    def _px(self, x: float, y: float) -> tuple[float, float]:
        cx, cy = self.scenario.centre_xy
        return ((x - cx) * self.scale + self.size / 2, self.size / 2 - (y - cy) * self.scale)

    def _read_lanes(self, sumo) -> list[tuple[list[tuple[float, float]], float]]:
        return [(list(sumo.lane.getShape(lane)), sumo.lane.getWidth(lane)) for lane in sumo.lane.getIDList()]

    def _read_junction(self, sumo) -> list[tuple[float, float]]:
        return list(sumo.junction.getShape(self.scenario.junction_id))

    def draw(self, env) -> np.ndarray:
        """An (H, W, 3) uint8 frame of ``env``'s current state."""
        if self._lanes is None:
            self._lanes = self._read_lanes(env.sim.sumo)
            self._junction = self._read_junction(env.sim.sumo)
        image = Image.new("RGB", (self.size, self.size), BACKGROUND)
        draw = ImageDraw.Draw(image)
        if len(self._junction) >= 3:
            draw.polygon([self._px(*p) for p in self._junction], fill=ROAD)
        for shape, width in self._lanes:
            draw.line([self._px(*p) for p in shape], fill=ROAD, width=max(1, int(round(width * self.scale))))
        cx, cy = self._px(*self.scenario.centre_xy)
        r = self.zone_radius_m * self.scale
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], outline=(0, 160, 80), width=2)

        ids, state = env.vehicle_states()
        polygon = np.empty((N_VERTICES, 2))
        for row, vid in enumerate(ids):
            x, y, _, angle = state[row, 0:4]
            slot = env._slots[row]
            bx, by = back_point(slot, x, y, angle, env._lengths[row], env._paths.points, env._paths.count,
                                env._paths.head)
            footprint(x, y, bx, by, env._widths[row], 0.0, 0.0, polygon)
            draw.polygon([self._px(*p) for p in polygon], fill=ROLE_COLOURS.get(env.role_of(vid), (0, 0, 0)))

        true_at = dict(zip(ids, state[:, 0:2].tolist()))
        senders, _, claimed = env.channel.last_sent
        for sender, claim in zip(senders, claimed):
            truth = true_at.get(sender)
            if truth is None or math.hypot(claim[X] - truth[0], claim[Y] - truth[1]) <= CLAIM_SHOWN_ABOVE_M:
                continue
            px, py = self._px(claim[X], claim[Y])
            draw.line([self._px(*truth), (px, py)], fill=(220, 40, 40), width=1)
            draw.ellipse([px - 5, py - 5, px + 5, py + 5], outline=(220, 40, 40), width=2)

        for crash in env.collisions():
            if math.isnan(crash["x"]):
                continue
            px, py = self._px(crash["x"], crash["y"])
            draw.line([(px - 8, py - 8), (px + 8, py + 8)], fill=(230, 0, 0), width=3)
            draw.line([(px - 8, py + 8), (px + 8, py - 8)], fill=(230, 0, 0), width=3)
        draw.text((8, 8), f"{env.scenario.name}  t = {env._now():5.1f} s", fill=(0, 0, 0))
        return np.asarray(image)


def save_gif(frames: list[np.ndarray], path, frame_duration_ms: int) -> None:
    """Write frames as an animated GIF that loops."""
    if not frames:
        raise ValueError("save_gif: no frames to write")
    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=frame_duration_ms, loop=0)
