"""Ego policies by name, and the observation settings each one needs from the env.

    make_policy("cam_trusting", env, rng)

Every policy maps a dict of observations (agent -> vector) to a dict of actions
(agent -> 0 speed up, 1 keep, 2 slow down), one object driving every ego at once.
"""
from __future__ import annotations

import numpy as np

from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo
from egos.scripted import KeepSpeedEgo, RandomEgo

POLICIES = ("cam_trusting", "keep_speed", "random")


def observation_settings(name: str) -> dict:
    """The env's ``observation`` settings a policy needs ({} for any)."""
    check_policy(name)
    return dict(REQUIRED_OBSERVATION) if name == "cam_trusting" else {}


def check_policy(name: str) -> None:
    if name not in POLICIES:
        raise ValueError(f"policy: unknown ego policy {name!r}; choose from {list(POLICIES)}")


def make_policy(name: str, env, rng: np.random.Generator):
    check_policy(name)
    if name == "cam_trusting":
        return CamTrustingEgo(env)
    if name == "keep_speed":
        return KeepSpeedEgo()
    return RandomEgo(rng)
