"""Scripted ego policies: the yardsticks a learned ego is compared with.

* ``keep_speed``: always action 1. The ego enters at the speed limit and never slows down,
  whatever the traffic: the blind driver whose crash rate shows how busy a scenario is.
* ``random``: uniformly random actions from a seeded generator.
* ``sumo_driver``: SUMO's own safe driver drives the ego (the env is built with
  ``ego_control="sumo"``, which ignores actions): the yardstick of a careful human-like driver.
"""
from __future__ import annotations

import numpy as np

KEEP = 1


class KeepSpeedEgo:
    name = "keep_speed"

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        return {agent: KEEP for agent in observations}


class RandomEgo:
    name = "random"

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        return {agent: int(self.rng.integers(3)) for agent in observations}


class SumoDriverEgo(KeepSpeedEgo):
    """Its actions are ignored: the env (``ego_control="sumo"``) lets SUMO's safe driver drive."""

    name = "sumo_driver"

