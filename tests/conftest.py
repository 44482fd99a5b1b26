"""Shared fixtures. libsumo runs one simulation per process, so every env a test builds is
closed by the ``make_env`` fixture, even when the test fails."""
from __future__ import annotations

import pytest

import arena
from arena.population import Population, VehicleSpec

WARMUP_S = 8.0
SPEED_LIMIT = 13.89


@pytest.fixture
def make_env():
    envs = []

    def factory(**settings):
        env = arena.parallel_env(**settings)
        envs.append(env)
        return env

    yield factory
    for env in envs:
        env.close()


def staged(*vehicles: tuple[str, str, str, float]) -> Population:
    """A population from (id, role, route, depart [s]) tuples, all entering at the speed limit."""
    return Population(tuple(VehicleSpec(vid, role, route, depart, SPEED_LIMIT) for vid, role, route, depart in vehicles))


def run_episode(env, seed: int, population: Population | None = None, action: int = 1):
    """Run an episode with a constant action; returns (per-agent reward lists, final infos, final obs)."""
    options = {"population": population} if population is not None else None
    observations, _ = env.reset(seed=seed, options=options)
    rewards, finals, last_obs = {a: [] for a in env.agents}, {}, {}
    while env.agents:
        observations, step_rewards, terminations, truncations, infos = env.step({a: action for a in env.agents})
        for agent, reward in step_rewards.items():
            rewards[agent].append(reward)
            if terminations[agent] or truncations[agent]:
                finals[agent] = infos[agent]
                last_obs[agent] = observations[agent]
    return rewards, finals, last_obs
