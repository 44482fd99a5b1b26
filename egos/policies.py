"""Ego policies by name or checkpoint folder, and the observation settings each one needs.

    make_policy("cam_trusting", env, rng)
    make_policy("runs/train-.../checkpoints/step-000020000", env, rng)   # a learned ego
    make_policy("cam_trusting:margin_s=3:right_of_way=true", env, rng)  # with CamTrustingParams
    make_policy("cam_trusting@D", env, rng)                             # teacher D (a preset)
    make_policy("cam_trusting@D:margin_s=3", env, rng)                  # teacher D with one field changed

A CAM-trusting ego's parameters can ride in its name (``NAME:field=value:...``, booleans as
true/false), and a named preset of them (``cam_trusting@D``, ``egos.rule_based.TEACHER_PRESETS``)
too, so every command that takes a policy name takes a variant or a teacher, and its records
carry the whole name.

Every policy maps a dict of observations (agent -> vector) to a dict of actions
(agent -> 0 speed up, 1 keep, 2 slow down), one object driving every ego at once.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arena.config import ConfigError
from egos.checkpoint import CheckpointError, LearnedEgo, checkpoint_name, observation_env, read_meta
from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo, params_from, preset_params
from egos.scripted import KeepSpeedEgo, RandomEgo, SumoDriverEgo

POLICIES = ("cam_trusting", "keep_speed", "random", "sumo_driver")


def _is_checkpoint(name: str) -> bool:
    return (Path(name) / "meta.json").is_file()


def parse_policy(spec: str) -> tuple[str, dict[str, Any]]:
    """("cam_trusting", {"margin_s": 3.0, "right_of_way": True}) from
    "cam_trusting:margin_s=3:right_of_way=true"; "cam_trusting@D" gives teacher D's parameters,
    "cam_trusting@D:margin_s=3" those with one changed; any other name comes back with none."""
    if not (spec.startswith("cam_trusting:") or spec.startswith("cam_trusting@")):
        return spec, {}
    head, *pairs = spec.split(":")
    name, _, preset = head.partition("@")
    try:
        base = preset_params(preset) if preset else {}
    except ValueError as exc:
        raise ValueError(f"policy {spec!r}: {exc}") from None
    params: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key:
            raise ValueError(f"policy {spec!r}: expected field=value after each ':', got {pair!r}")
        if key in params:
            raise ValueError(f"policy {spec!r}: {key} is given twice")
        if text.lower() in ("true", "false"):
            params[key] = text.lower() == "true"
            continue
        try:
            params[key] = float(text)
        except ValueError:
            raise ValueError(f"policy {spec!r}: {key} must be a number or true/false, got {text!r}") from None
    return name, {**base, **params}


def record_name(spec: str) -> str:
    """The policy name a policy's drive records carry: a checkpoint's run folder and step, any
    other policy its name as given."""
    name, _ = check_policy(spec)
    return checkpoint_name(read_meta(name), name) if _is_checkpoint(name) else spec


def env_settings(name: str) -> dict:
    """The env settings a policy needs ({} for any): a checkpoint's observation layout is its own
    (with the misbehaviour checks behind a suspicion field, ``egos.checkpoint.observation_env``),
    the CAM-trusting ego needs heading, signals and presence, SUMO's driver needs the wheel."""
    name, _ = check_policy(name)
    if _is_checkpoint(name):
        return observation_env(read_meta(name))
    if name == "cam_trusting":
        return {"observation": dict(REQUIRED_OBSERVATION)}
    if name == "sumo_driver":
        return {"ego_control": "sumo"}
    return {}


def check_policy(spec: str) -> tuple[str, dict[str, Any]]:
    """The policy's name and the parameters its name carries (``parse_policy``), after checking
    both: an unknown name or parameter is a ValueError, a folder without meta.json a CheckpointError."""
    name, params = parse_policy(spec)
    if params:
        try:
            params_from(params)
        except ValueError as exc:
            raise ValueError(f"policy {spec!r}: {exc}") from None
    if name not in POLICIES and not _is_checkpoint(name):
        if Path(name).exists():
            raise CheckpointError(f"policy: {name} is not a checkpoint folder (no meta.json)")
        raise ValueError(f"policy: unknown ego policy {name!r}; choose from {list(POLICIES)} or a checkpoint folder")
    return name, params


def require_teacher(spec: str, field: str) -> tuple[str, dict[str, Any]]:
    """:func:`check_policy` for a config field naming a teacher whose actions become labels: its
    ValueError as a ConfigError naming ``field``, and sumo_driver refused (SUMO drives it, so it
    chooses no actions)."""
    try:
        name, params = check_policy(spec)
    except ValueError as exc:
        raise ConfigError(f"{field}: {exc}") from None
    if name == "sumo_driver":
        raise ConfigError(f"{field}: sumo_driver drives itself: its actions cannot be labels")
    return name, params


def make_policy(name: str, env, rng: np.random.Generator, params: Mapping[str, Any] | None = None):
    """The policy ``name`` for ``env``; ``params`` (only for "cam_trusting") are
    :class:`CamTrustingParams` fields, e.g. {"margin_s": 3.0}."""
    spec, (name, in_name) = name, check_policy(name)
    params = {**in_name, **(params or {})}
    if params and name != "cam_trusting":
        raise ValueError(f"policy: {name} takes no parameters, got {sorted(params)}")
    if name == "cam_trusting" and params:
        try:
            ego = CamTrustingEgo(env, params_from(params))
        except ValueError as exc:
            raise ValueError(f"policy: {exc}") from None
        ego.name = spec  # records name the variant
        return ego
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
