"""egos.inference: the greedy path gives SB3's own actions bit for bit; the numpy sampler gives
SB3's log-probabilities and values to float rounding, draws from the same distribution, and
repeats exactly under the same torch seed."""
from __future__ import annotations

import numpy as np
import pytest
import torch as th

from arena.config import config_from_dict
from egos.inference import Sampler, greedy_actions
from egos.learner import LearnerConfig, make_learner

OBSERVATION = {"frame": "ego", "extra_fields": ["heading", "signals", "present"]}
NETWORKS = [
    {},  # SB3's MLP (tanh), one shared extractor
    {"extractor": "slot_set", "extractor_hidden": [16, 16], "net_arch": [32], "share_features_extractor": False},
    {"extractor": "slot_set", "extractor_hidden": [16], "net_arch": [32], "share_features_extractor": True},
]


def policy_and_batch(make_env, ppo):
    env = make_env(n_egos=2, observation=OBSERVATION)
    learner = config_from_dict(LearnerConfig, {"ppo": ppo})
    policy = make_learner(learner, env, seed=3, layout=env.layout.describe()).policy
    observations, _ = env.reset(seed=4)
    for _ in range(8):  # real observations (present flags, zero-filled slots) and perturbed ones
        observations, *_ = env.step({a: 1 for a in env.agents})
    real = [observations[a] for a in sorted(observations)]
    batch = np.stack(real + [np.asarray(obs) + np.random.default_rng(k).normal(0, 0.5, obs.shape).astype(np.float32)
                             for k, obs in enumerate(real)]).astype(np.float32)
    return policy, batch


@pytest.mark.parametrize("ppo", NETWORKS)
def test_greedy_actions_are_sb3s_bit_for_bit(make_env, ppo):
    policy, batch = policy_and_batch(make_env, ppo)
    expected, _ = policy.predict(batch, deterministic=True)
    assert np.array_equal(greedy_actions(policy, batch), expected)


@pytest.mark.parametrize("ppo", NETWORKS)
def test_sampler_matches_sb3s_distribution_and_values(make_env, ppo):
    policy, batch = policy_and_batch(make_env, ppo)
    sample = Sampler(policy)
    assert sample.numpy
    tensor = th.as_tensor(batch)
    with th.no_grad():
        distribution = policy.get_distribution(tensor).distribution
        values = policy.predict_values(tensor).numpy().reshape(-1)
    # every action's log-probability, through the sampler's own draws
    seen = np.zeros((len(batch), 3), dtype=bool)
    counts = np.zeros((len(batch), 3))
    th.manual_seed(0)
    for _ in range(4000):
        actions, got_values, log_probs = sample(batch)
        assert actions.shape == got_values.shape == log_probs.shape == (len(batch),)
        np.testing.assert_allclose(got_values, values, rtol=1e-5, atol=1e-6)
        expected = distribution.log_prob(th.as_tensor(actions)).numpy()
        np.testing.assert_allclose(log_probs, expected, rtol=1e-5, atol=1e-6)
        seen[np.arange(len(batch)), actions] = True
        counts[np.arange(len(batch)), actions] += 1
    probabilities = distribution.probs.numpy()
    # 4000 draws: a frequency's standard error is at most 0.008
    assert np.abs(counts / 4000 - probabilities).max() < 0.03
    assert seen[probabilities > 0.05].all()


@pytest.mark.parametrize("ppo", NETWORKS)
def test_sampler_draws_sb3s_actions_from_the_same_torch_seed(make_env, ppo):
    """The same generator, the same draw (torch.multinomial) on probabilities equal to float
    rounding: the same actions, so a seeded run repeats and keeps SB3's random stream."""
    policy, batch = policy_and_batch(make_env, ppo)
    sample = Sampler(policy)
    th.manual_seed(7)
    ours = np.concatenate([sample(batch)[0] for _ in range(200)])
    th.manual_seed(7)
    with th.no_grad():
        sb3 = np.concatenate([policy(th.as_tensor(batch))[0].numpy() for _ in range(200)])
    assert np.array_equal(ours, sb3)
    assert len(set(ours.tolist())) > 1  # the draws do vary within a run


def test_sampler_sees_in_place_updates(make_env):
    """The numpy views share the parameters' memory: an optimizer step is seen without rebuilding."""
    policy, batch = policy_and_batch(make_env, {})
    sample = Sampler(policy)
    before = sample(batch)[1]
    with th.no_grad():
        policy.value_net.bias.add_(1.0)
    np.testing.assert_allclose(sample(batch)[1], before + 1.0, rtol=1e-5, atol=1e-5)


def test_sampler_falls_back_to_sb3_for_layers_it_does_not_know(make_env):
    from egos.marl import SharedPPO

    env = make_env(n_egos=2)
    policy = SharedPPO(env, seed=0, policy_kwargs={"activation_fn": th.nn.ELU}).policy
    observations, _ = env.reset(seed=1)
    batch = np.stack([observations[a] for a in sorted(observations)])
    sample = Sampler(policy)
    assert not sample.numpy
    th.manual_seed(3)
    actions, values, log_probs = sample(batch)
    th.manual_seed(3)
    with th.no_grad():
        expected = policy(th.as_tensor(batch))
    assert np.array_equal(actions, expected[0].numpy()) and np.array_equal(values, expected[1].numpy().reshape(-1))
    assert np.array_equal(log_probs, expected[2].numpy())


def test_collected_values_are_the_critics_for_each_stored_observation(make_env):
    """The collector asks the critic once per column after the drive: each stored value is the
    critic's value of that transition's own observation (SB3's predict_values, to rounding)."""
    from egos.marl import ColumnCollector

    env = make_env(n_egos=2, observation=OBSERVATION)
    learner = config_from_dict(LearnerConfig, {"ppo": NETWORKS[1]})
    policy = make_learner(learner, env, seed=3, layout=env.layout.describe()).policy
    columns, _ = ColumnCollector(env, episode_seed=5).collect(policy, 40, 0.99, "cpu")
    for column in columns:
        observations = np.stack([t[0] for t in column])
        with th.no_grad():
            expected = policy.predict_values(th.as_tensor(observations)).numpy().reshape(-1)
        np.testing.assert_allclose([t[4] for t in column], expected, rtol=1e-5, atol=1e-6)
        assert len(set(np.round(expected, 6).tolist())) > 1  # the observations differ, and so do their values


def test_collected_values_do_not_depend_on_the_processs_blas_threads(make_env):
    """A rollout worker drives with one BLAS thread, the learner's own process with every core:
    the same drive must store the same critic values in both (the collector's batched pass runs
    on one thread; without that, a column of a few dozen steps already rounds differently)."""
    from threadpoolctl import threadpool_limits

    from egos.marl import ColumnCollector

    learner = config_from_dict(LearnerConfig, {"ppo": {"extractor": "slot_set", "net_arch": [128, 128],
                                                       "share_features_extractor": False}})
    env = make_env(n_egos=2, observation=OBSERVATION)
    policy = make_learner(learner, env, seed=3, layout=env.layout.describe()).policy
    stored = []
    for threads in (2, 1):
        th.manual_seed(0)
        with threadpool_limits(threads, user_api="blas"):
            columns, _ = ColumnCollector(env, episode_seed=5).collect(policy, 200, 0.99, "cpu")
        stored.append([[t[4] for t in column] for column in columns])
    assert stored[0] == stored[1]
