"""PettingZoo's own path to stable-baselines3 (SuperSuit) drives the env, and a seeded run repeats.

The learning claim itself (SB3's PPO at its defaults beats a random policy) is measured by
``benchmarks/supersuit_sb3.py``: 100,000 agent steps per seed are too long for the suite.
"""
from __future__ import annotations

import numpy as np
import torch as th

from tests.scripts import load_script

SCRIPT = "benchmarks/supersuit_sb3.py"


def load_benchmark():
    return load_script(SCRIPT)


def test_supersuit_path_trains_sb3_ppo_and_a_seeded_run_repeats():
    bench = load_benchmark()
    # SB3's defaults collect 2,048 steps per vector slot (two egos) before the first update
    first = bench.train(seed=3, steps=1, paper_reward=False)
    again = bench.train(seed=3, steps=1, paper_reward=False)
    assert first.num_timesteps == again.num_timesteps == 2 * 2048
    weights, weights_again = first.policy.state_dict(), again.policy.state_dict()
    assert all(th.equal(weights[k], weights_again[k]) for k in weights)
    # the same episodes: the last rollout's observations and rewards, and some drives ended in it
    assert np.array_equal(first.rollout_buffer.observations, again.rollout_buffer.observations)
    assert np.array_equal(first.rollout_buffer.rewards, again.rollout_buffer.rewards)
    assert first.rollout_buffer.episode_starts.sum() > 2
