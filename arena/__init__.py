"""The world: an unsignalized intersection in SUMO as a PettingZoo ``ParallelEnv``.

    import arena
    env = arena.parallel_env(scenario="cross_priority", n_egos=2, channel={"loss_prob": 0.1})
    observations, infos = env.reset(seed=0)

Modules: ``sumo`` (SUMO's lifecycle), ``scenario`` (the nets in ``sumo_nets/``), ``junction``
(lanes, movement paths and conflict points of a net), ``config`` (typed settings), ``cam`` (the
V2X channel and its falsification hook), ``population`` (who drives, sigma), ``registry`` (the
seams adversaries plug into, found by entry point), ``misbehaviour`` (plausibility checks of
claims), ``observation`` (eq. 2-3), ``geometry`` and ``scoring`` (ground-truth closeness and the
drive-test score of eq. 6), ``env`` (the ParallelEnv), ``render`` (frames and GIFs) and
``records`` (per-episode results). This package imports nothing from egos, adversaries or league.
"""
from __future__ import annotations

from typing import Any

from arena.config import ConfigError, EnvConfig, config_from_dict, config_to_dict
from arena.scenario import DEFAULT_SCENARIO, available_scenarios, load_scenario

__all__ = ["parallel_env", "make_config", "EnvConfig", "ConfigError", "config_from_dict", "config_to_dict",
           "available_scenarios", "load_scenario", "DEFAULT_SCENARIO"]


def make_config(scenario: str = DEFAULT_SCENARIO, **config: Any) -> EnvConfig:
    """An :class:`EnvConfig` from keyword settings (nested settings as dicts); unknown keys are errors."""
    return config_from_dict(EnvConfig, {"scenario": scenario, **config})


def parallel_env(scenario: str = DEFAULT_SCENARIO, render_mode: str | None = None,
                 config: EnvConfig | None = None, **settings: Any):
    """The intersection env, constructed the PettingZoo way.

    Args:
        scenario: a scenario name (``arena.available_scenarios()``) or a scenario folder.
        render_mode: None or "rgb_array".
        config: a ready :class:`EnvConfig` (then ``settings`` must be empty).
        **settings: fields of :class:`EnvConfig`, e.g. ``n_egos=2, sigma=0.0, channel={"loss_prob": 0.1}``.
    """
    from arena.env import IntersectionEnv

    if config is not None:
        if settings:
            raise ConfigError("parallel_env: pass either config= or keyword settings, not both")
        return IntersectionEnv(config, render_mode=render_mode)
    return IntersectionEnv(make_config(scenario, **settings), render_mode=render_mode)
