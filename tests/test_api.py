"""The PettingZoo contract and the env's spaces."""
from __future__ import annotations

import gymnasium
import numpy as np
from pettingzoo.test import parallel_api_test

import arena


def test_parallel_api_test(make_env):
    parallel_api_test(make_env(), num_cycles=300)


def test_parallel_api_test_with_stacking_and_extras(make_env):
    env = make_env(n_egos=3, observation={"frame_stack": 3, "extra_fields": ["heading", "signals", "present"]})
    parallel_api_test(env, num_cycles=100)


def test_agents_roles_and_spaces(make_env):
    env = make_env(n_egos=3)
    assert env.possible_agents == ["ego_0", "ego_1", "ego_2"]
    assert env.roles == {"ego_0": "ego", "ego_1": "ego", "ego_2": "ego"}
    assert env.action_space("ego_0") == gymnasium.spaces.Discrete(3)
    # (1 own + 2 other egos + 12 vehicles) slots of (v, x, y)
    assert env.observation_space("ego_0").shape == (15 * 3,)
    observations, infos = env.reset(seed=0)
    assert set(observations) == set(env.agents) == set(env.possible_agents)
    assert all(obs.dtype == np.float32 for obs in observations.values())
    assert infos["ego_1"]["role"] == "ego"


def test_done_agents_leave_and_episode_ends(make_env):
    env = make_env()
    env.reset(seed=3)
    seen_done = set()
    while env.agents:
        _, _, terminations, truncations, _ = env.step({a: 1 for a in env.agents})
        for agent in terminations:
            if terminations[agent] or truncations[agent]:
                assert agent not in env.agents
                assert agent not in seen_done
                seen_done.add(agent)
    assert seen_done == set(env.possible_agents)


def test_module_level_constructor_accepts_a_ready_config():
    config = arena.make_config(n_egos=1)
    env = arena.parallel_env(config=config)
    try:
        assert env.possible_agents == ["ego_0"]
    finally:
        env.close()
