"""Ego policies by name or checkpoint folder, and the observation settings each one needs.

    make_policy("cam_trusting", env, rng)
    make_policy("runs/train-.../checkpoints/step-000020000", env, rng)   # a learned ego

Every policy maps a dict of observations (agent -> vector) to a dict of actions
(agent -> 0 speed up, 1 keep, 2 slow down), one object driving every ego at once.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from egos.checkpoint import CheckpointError, LearnedEgo, read_meta
from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo, CamTrustingParams, unknown_params
from egos.scripted import KeepSpeedEgo, RandomEgo, SumoDriverEgo

POLICIES = ("cam_trusting", "keep_speed", "random", "sumo_driver")


def _is_checkpoint(name: str) -> bool:
    return (Path(name) / "meta.json").is_file()


def env_settings(name: str) -> dict:
    """The env settings a policy needs ({} for any): a checkpoint's observation layout is its own,
    the CAM-trusting ego needs heading, signals and presence, SUMO's driver needs the wheel."""
    check_policy(name)
    if _is_checkpoint(name):
        return {"observation": dict(read_meta(name)["config"]["env"]["observation"])}
    if name == "cam_trusting":
        return {"observation": dict(REQUIRED_OBSERVATION)}
    if name == "sumo_driver":
        return {"ego_control": "sumo"}
    return {}


def check_policy(name: str) -> None:
    if name not in POLICIES and not _is_checkpoint(name):
        if Path(name).exists():
            raise CheckpointError(f"policy: {name} is not a checkpoint folder (no meta.json)")
        raise ValueError(f"policy: unknown ego policy {name!r}; choose from {list(POLICIES)} or a checkpoint folder")


def make_policy(name: str, env, rng: np.random.Generator, params: Mapping[str, float] | None = None):
    """The policy ``name`` for ``env``; ``params`` (only for "cam_trusting") are
    :class:`CamTrustingParams` fields, e.g. {"margin_s": 3.0}."""
    check_policy(name)
    if params and name != "cam_trusting":
        raise ValueError(f"policy: {name} takes no parameters, got {sorted(params)}")
    if name == "cam_trusting" and params:
        unknown = unknown_params(params)
        if unknown:
            known = ", ".join(f.name for f in dataclasses.fields(CamTrustingParams))
            raise ValueError(f"policy: cam_trusting has no parameter {unknown[0]!r} (known: {known})")
        return CamTrustingEgo(env, CamTrustingParams(**params))
    if _is_checkpoint(name):
        return LearnedEgo(name, env=env)
    if name == "cam_trusting":
        return CamTrustingEgo(env)
    if name == "keep_speed":
        return KeepSpeedEgo()
    if name == "sumo_driver":
        if env.policy_drives:
            raise ValueError("policy: sumo_driver needs an env built with ego_control='sumo'")
        return SumoDriverEgo()
    return RandomEgo(rng)
