"""Fast forward passes of an SB3 actor-critic while driving: the same numbers as SB3's calls.

Driving calls the policy once per decision on a batch of one to three egos, where the tensors
are tiny and the cost is Python and torch's per-call overhead, not arithmetic. SB3's
``policy(obs)`` and ``policy.predict(obs, deterministic=True)`` build a
``torch.distributions.Categorical`` each call (with argument validation), check and copy the
observation, and, for ``forward``, run the critic's features again when they are shared. The
two functions here compute the same results with the distribution's arithmetic written out:

* :func:`sample_actions` is ``policy(obs)``: the logits normalised as ``Categorical`` does
  (``logits - logsumexp``), probabilities by softmax of those, one ``torch.multinomial`` draw
  per row from torch's global generator (``Categorical.sample``'s own call, so a seeded run
  draws the same actions), the log-probability gathered from the normalised logits, and the
  critic's value;
* :func:`greedy_actions` is ``policy.predict(obs, deterministic=True)``: the argmax of those
  probabilities.

Both fall back to SB3's own calls for any policy that is not a discrete-action
``ActorCriticPolicy`` (a DQN's Q-network, say). ``tests/test_inference.py`` checks them
against SB3's calls bit for bit.
"""
from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.policies import ActorCriticPolicy, BaseModel


def _fast(policy) -> bool:
    return isinstance(policy, ActorCriticPolicy) and isinstance(policy.action_dist, CategoricalDistribution)


def _features(policy, observations: th.Tensor, extractor) -> th.Tensor:
    # BaseModel's: preprocess, then the given extractor (ActorCriticPolicy's own override
    # would run both extractors when they are not shared)
    return BaseModel.extract_features(policy, observations, extractor)


def _normalised_logits(policy, features: th.Tensor) -> th.Tensor:
    latent_pi = policy.mlp_extractor.forward_actor(features)
    logits = policy.action_net(latent_pi)
    return logits - logits.logsumexp(dim=-1, keepdim=True)  # torch.distributions.Categorical's normalisation


def sample_actions(policy, observations: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """``policy(observations)`` for a batch: (actions, values, log-probabilities), no gradients."""
    with th.no_grad():
        if not _fast(policy):
            return policy(observations)
        if policy.share_features_extractor:
            pi_features = vf_features = _features(policy, observations, policy.features_extractor)
        else:
            pi_features = _features(policy, observations, policy.pi_features_extractor)
            vf_features = _features(policy, observations, policy.vf_features_extractor)
        logits = _normalised_logits(policy, pi_features)
        values = policy.value_net(policy.mlp_extractor.forward_critic(vf_features))
        actions = th.multinomial(th.softmax(logits, dim=-1), 1, True)
        log_probs = logits.gather(-1, actions).squeeze(-1)
        return actions.squeeze(-1), values, log_probs


def greedy_actions(policy, observations: np.ndarray) -> np.ndarray:
    """``policy.predict(observations, deterministic=True)[0]`` for a batch (n, obs size)."""
    if not _fast(policy):
        actions, _ = policy.predict(observations, deterministic=True)
        return np.asarray(actions)
    with th.no_grad():
        obs = th.as_tensor(observations, device=policy.device)
        features = _features(policy, obs, policy.pi_features_extractor)
        return th.softmax(_normalised_logits(policy, features), dim=-1).argmax(dim=-1).cpu().numpy()
