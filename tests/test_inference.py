"""The fast forward passes of egos.inference give SB3's own numbers, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest
import torch as th

import arena
from arena.config import config_from_dict
from egos.inference import greedy_actions, sample_actions
from egos.learner import LearnerConfig, make_learner

OBSERVATION = {"frame": "ego", "extra_fields": ["heading", "signals", "present"]}


@pytest.mark.parametrize("ppo", [
    {},  # SB3's MLP, one shared extractor
    {"extractor": "slot_set", "extractor_hidden": [16, 16], "net_arch": [32], "share_features_extractor": False},
    {"extractor": "slot_set", "extractor_hidden": [16], "net_arch": [32], "share_features_extractor": True},
])
def test_fast_forward_passes_match_sb3(make_env, ppo):
    env = make_env(n_egos=2, observation=OBSERVATION)
    learner = config_from_dict(LearnerConfig, {"ppo": ppo})
    policy = make_learner(learner, env, seed=3, layout=env.layout.describe()).policy
    observations, _ = env.reset(seed=4)
    for _ in range(8):  # real observations (present flags, zero-filled slots) and perturbed ones
        env.step({a: 1 for a in env.agents})
    batch = np.stack([observations[a] for a in sorted(observations)] + [
        np.asarray(obs) + np.random.default_rng(k).normal(0, 0.5, obs.shape).astype(np.float32)
        for k, obs in enumerate(observations.values())]).astype(np.float32)
    tensor = th.as_tensor(batch)
    for seed in range(5):
        th.manual_seed(seed)
        with th.no_grad():
            expected = policy(tensor)
        th.manual_seed(seed)
        got = sample_actions(policy, tensor)
        for e, g in zip(expected, got):
            assert e.shape == g.shape and e.dtype == g.dtype
            assert th.equal(e, g)
    expected_greedy, _ = policy.predict(batch, deterministic=True)
    assert np.array_equal(greedy_actions(policy, batch), expected_greedy)
