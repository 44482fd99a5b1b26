"""Fast forward passes of an SB3 actor-critic while driving.

Driving calls the policy once per decision on a batch of one to three egos, where the tensors
are tiny and the cost is Python and per-call overhead, not arithmetic: on this project's
2-core machine a torch op costs about 10 µs whatever its size, and SB3's ``policy(obs)`` makes
about thirty of them (it also builds a ``torch.distributions.Categorical`` with argument
validation each call). Two paths:

* :func:`greedy_actions` is ``policy.predict(obs, deterministic=True)``, in torch with the
  distribution's arithmetic written out: the argmax of the normalised logits, the same
  actions as SB3's call bit for bit. Evaluations and DAgger drive with it, so every drive
  test's numbers are SB3's own.
* :class:`Sampler` is ``policy(obs)`` for the rollouts PPO learns from: the same network
  evaluated in numpy on views of the policy's own parameters (``Tensor.numpy()`` shares
  memory, so it sees every in-place optimizer step and ``load_state_dict``), 0.28 of the time
  of SB3's ``policy(obs)`` for a batch of two here, and plain PPO 1.5 times as fast as with
  the earlier torch sampler (``benchmarks/training_throughput.py``, ``benchmarks/README.md``). Its
  log-probabilities and values equal SB3's to float rounding (numpy's and torch's matrix
  products may round the last bit differently), and its actions are ``Categorical.sample``'s
  own draw, ``torch.multinomial`` from torch's global generator (which SB3's ``seed`` sets) on
  those probabilities: a seeded run repeats exactly, and it draws SB3's actions except where
  a draw falls within that rounding of a boundary between two actions.
  ``tests/test_inference.py`` checks both. A rollout step asks only for the actor's part
  (:meth:`Sampler.act`); the critic's values, which never steer the drive, come from one
  batched pass over the whole rollout at its end (:meth:`Sampler.values`), instead of a
  small pass per step.

A policy the numpy path does not know (an extractor other than SB3's flatten or
``egos.extractors.SlotSetExtractor``, activations other than ReLU and tanh, continuous
actions, parameters on a GPU) falls back to SB3's ``policy(obs)``.
"""
from __future__ import annotations

import numpy as np
import torch as th
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.policies import ActorCriticPolicy, BaseModel
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

from egos.extractors import SlotSetExtractor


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


def greedy_actions(policy, observations: np.ndarray) -> np.ndarray:
    """``policy.predict(observations, deterministic=True)[0]`` for a batch (n, obs size)."""
    if not _fast(policy):
        actions, _ = policy.predict(observations, deterministic=True)
        return np.asarray(actions)
    with th.no_grad():
        obs = th.as_tensor(observations, device=policy.device)
        features = _features(policy, obs, policy.pi_features_extractor)
        return th.softmax(_normalised_logits(policy, features), dim=-1).argmax(dim=-1).cpu().numpy()


# -- the numpy forward pass --------------------------------------------------------------------------------

class _Unsupported(Exception):
    pass


def _array(tensor: th.Tensor) -> np.ndarray:
    return tensor.detach().numpy()  # a view: the parameter's own memory


def _layers(modules) -> list[tuple]:
    """A Sequential (or a list of modules) as ("linear", W^T, b) / ("relu",) / ("tanh",) steps."""
    steps: list[tuple] = []
    for module in modules:
        if isinstance(module, nn.Sequential):
            steps += _layers(module)
        elif isinstance(module, nn.Linear):
            steps.append(("linear", _array(module.weight).T, None if module.bias is None else _array(module.bias)))
        elif isinstance(module, nn.ReLU):
            steps.append(("relu",))
        elif isinstance(module, nn.Tanh):
            steps.append(("tanh",))
        else:
            raise _Unsupported(type(module).__name__)
    return steps


def _run(steps: list[tuple], x: np.ndarray) -> np.ndarray:
    for step in steps:
        if step[0] == "linear":
            x = x @ step[1] if step[2] is None else x @ step[1] + step[2]
        elif step[0] == "relu":
            x = np.maximum(x, 0.0)
        else:
            x = np.tanh(x)
    return x


def _encoder(extractor):
    """The features of a batch of observations, as the torch extractor computes them."""
    if isinstance(extractor, FlattenExtractor):
        return lambda obs: obs.reshape(len(obs), -1)
    if type(extractor) is not SlotSetExtractor:
        raise _Unsupported(type(extractor).__name__)
    phi, own_mlp = _layers(extractor.phi), _layers(extractor.own)
    frames, slots, fields, present = extractor.frames, extractor.slots, extractor.fields, extractor.present
    codes = extractor.codes.numpy()  # (frames, slots - 1, codes)

    def encode(obs: np.ndarray) -> np.ndarray:  # SlotSetExtractor.forward, step for step
        batch = len(obs)
        grid = obs.reshape(batch, frames, slots, fields)
        own, others = grid[:, :, 0, :], grid[:, :, 1:, :]
        shape = (batch, frames, slots - 1)
        elements = _run(phi, np.concatenate([others, np.broadcast_to(codes, (*shape, codes.shape[2])),
                                             np.broadcast_to(own[:, -1:, None, :], (*shape, fields))], axis=3))
        mask = others[..., present:present + 1] > 0.5
        pooled = np.where(mask, elements, np.float32(-1e9)).max(axis=(1, 2))
        pooled = np.where(mask.any(axis=(1, 2)), pooled, np.float32(0.0))
        return np.concatenate([_run(own_mlp, own.reshape(batch, -1)), pooled], axis=1)
    return encode


class Sampler:
    """``policy(observations)`` for rollouts: (actions, values, log-probabilities) as numpy arrays,
    each of shape (n,). Build one per rollout (it holds views of the parameters, not
    copies, so a later in-place update is seen; a policy whose tensors are replaced needs a new
    one). See the module docstring for what it returns and when it falls back to torch."""

    def __init__(self, policy) -> None:
        self.policy = policy
        self.numpy = False
        if not _fast(policy) or policy.device.type != "cpu":  # numpy views need the parameters in host memory
            return
        try:
            if policy.share_features_extractor:
                self.pi_features = self.vf_features = _encoder(policy.features_extractor)
            else:
                self.pi_features = _encoder(policy.pi_features_extractor)
                self.vf_features = _encoder(policy.vf_features_extractor)
            self.actor = _layers([policy.mlp_extractor.policy_net, policy.action_net])
            self.critic = _layers([policy.mlp_extractor.value_net, policy.value_net])
        except _Unsupported:
            return
        self.numpy = True

    def __call__(self, observations: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(actions, values, log-probabilities): :meth:`act` and :meth:`values` of one batch."""
        actions, log_probs = self.act(observations)
        return actions, self.values(observations), log_probs

    def act(self, observations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(actions, log-probabilities) of a batch: the actor alone, as a rollout step needs it."""
        obs = np.asarray(observations, dtype=np.float32)
        if not self.numpy:
            with th.no_grad():
                distribution = self.policy.get_distribution(th.as_tensor(obs, device=self.policy.device))
                actions = distribution.get_actions()
                log_probs = distribution.log_prob(actions)
            return actions.cpu().numpy(), log_probs.cpu().numpy()
        logits = _run(self.actor, self.pi_features(obs))
        shifted = logits - logits.max(axis=1, keepdims=True)
        log_p = shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))  # Categorical's normalisation
        # Categorical.sample's own draw: torch.multinomial on the probabilities, from torch's generator
        actions = th.multinomial(th.from_numpy(np.exp(log_p)), 1, True).numpy()[:, 0]
        return actions, log_p[np.arange(len(obs)), actions]

    def values(self, observations: np.ndarray) -> np.ndarray:
        """The critic's values of a batch, shape (n,). Values never steer the drive, so a rollout
        asks for them once, for all of its observations together, after the drive (one batched
        pass instead of one small one per step). OpenBLAS rounds some values of a large batch
        differently on more threads: :meth:`egos.marl.ColumnCollector.collect` calls this on one."""
        obs = np.asarray(observations, dtype=np.float32)
        if not self.numpy:
            with th.no_grad():
                return self.policy.predict_values(th.as_tensor(obs, device=self.policy.device)).cpu().numpy().reshape(-1)
        return _run(self.critic, self.vf_features(obs)).reshape(-1)
