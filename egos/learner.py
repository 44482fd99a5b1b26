"""One learner for every entry point: the config section, the factory, the start from a checkpoint.

``egos.train``, ``egos.sweep`` (through ``egos.train``), ``egos.warm_start`` (for the policy's
architecture) and both league phases (ego and attacker) build their learner here, from one
config section, :class:`LearnerConfig`, so a recipe means the same learner wherever it is used:

* ``algorithm``: "ppo" (``egos.marl.SharedPPO``, or ``league.rollouts.RayPPO`` with Ray workers)
  or "dqn" (``egos.marl.SharedDQN``; ``egos.train`` only);
* ``ppo`` / ``dqn``: the algorithm's hyper-parameters and the network (head, encoder);
* ``init``: a checkpoint folder to start from (``egos.warm_start``'s clone, any checkpoint of the
  same role, observation layout, action count and architecture; anything else is refused,
  naming both sides);
* ``cloning``: the auxiliary cloning loss (:class:`CloningConfig`), added to PPO's loss in
  every minibatch with its weight and schedule (the DAPG / AlphaStar pattern);
* ``ppo.critic_warmup_steps``: the learner's first phase, in which only the value loss is
  optimised (``SharedPPO.in_critic_warmup``).

How fast it runs is not part of it: :class:`RuntimeConfig` (threads, worker processes, a Ray
cluster) is its own section, so two configs can be compared by what they learn. An entry point
that cannot honour a field refuses it (:func:`refuse_unsupported`), naming the field and itself.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import torch as th

from arena.config import ConfigError, _require
from egos.checkpoint import CheckpointError, checkpoint_role, file_sha256, load_policy, read_meta
from egos.extractors import EXTRACTORS, policy_kwargs
from egos.marl import SharedDQN, SharedPPO
from egos.policies import require_teacher

ALGORITHMS = ("ppo", "dqn")
DEMONSTRATIONS = "demonstrations.npz"


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    """stable-baselines3 PPO settings; n_steps is per agent (each agent's column of the buffer)."""

    n_steps: int = 512
    batch_size: int = 256
    n_epochs: int = 5
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    clip_range: float = 0.2
    max_grad_norm: float = 0.5
    net_arch: tuple[int, ...] = (64, 64)
    extractor: str = "flat"
    """Observation encoder (``egos.extractors``): "flat" (the vector into the MLP) or "slot_set"
    (each vehicle slot through one shared network, max-pooled; needs the "present" field)."""
    extractor_hidden: tuple[int, ...] = (64, 64)
    """Hidden sizes of the "slot_set" encoder's per-slot and own-slot networks."""
    share_features_extractor: bool = True
    """False: the value function gets an encoder of its own, so its losses (large where the
    collision weight is large) do not reshape the features the policy acts on; costs a second
    encoder's compute."""
    critic_warmup_steps: int = 0
    """The learner's first phase: for its first this-many agent steps only the value loss is
    optimised (the actor's head, and its encoder when not shared, get no gradient), so a warm
    start is not pushed around by advantages from a critic that has not yet seen its returns."""
    reward_scale: float = 1.0
    """The learner sees rewards times this (episode returns are logged unscaled). Eq. 4's
    +-100 give value losses of ~1e3 whose gradients swamp the policy's under SB3's global
    gradient-norm clip; 0.01 brings them to ~0.1 (measured: approx_kl 0.001 -> 0.01)."""

    def __post_init__(self) -> None:
        _require(self.n_steps > 1, "n_steps", f"must be > 1, got {self.n_steps}")
        _require(self.batch_size > 1, "batch_size", f"must be > 1, got {self.batch_size}")
        _require(self.n_epochs >= 1, "n_epochs", f"must be >= 1, got {self.n_epochs}")
        _require(self.learning_rate > 0, "learning_rate", f"must be positive, got {self.learning_rate}")
        _require(0 < self.gamma <= 1, "gamma", f"must be in (0, 1], got {self.gamma}")
        _require(self.extractor in EXTRACTORS, "extractor", f"must be one of {EXTRACTORS}, got {self.extractor!r}")
        _require(self.reward_scale > 0, "reward_scale", f"must be positive, got {self.reward_scale}")
        _require(self.critic_warmup_steps >= 0, "critic_warmup_steps", f"must be >= 0, got {self.critic_warmup_steps}")


@dataclasses.dataclass(frozen=True)
class DQNConfig:
    """stable-baselines3 DQN settings; steps count agent transitions."""

    learning_rate: float = 1e-4
    buffer_size: int = 100_000
    learning_starts: int = 1_000
    batch_size: int = 64
    train_freq: int = 4
    gradient_steps: int = 1
    target_update_interval: int = 1_000
    exploration_fraction: float = 0.3
    exploration_final_eps: float = 0.05
    gamma: float = 0.99
    net_arch: tuple[int, ...] = (64, 64)

    def __post_init__(self) -> None:
        _require(self.buffer_size > 0, "buffer_size", f"must be positive, got {self.buffer_size}")
        _require(self.train_freq > 0, "train_freq", f"must be positive, got {self.train_freq}")
        _require(0 <= self.exploration_final_eps <= 1, "exploration_final_eps", "must be in [0, 1]")


@dataclasses.dataclass(frozen=True)
class CloningConfig:
    """The auxiliary cloning loss: ``weight`` times the cross-entropy of the policy against a
    teacher's actions, added to PPO's loss in every minibatch (DAPG's demonstration term,
    AlphaStar's supervised term). Off at weight 0, and always off during the critic warm-up.
    Its labelled states: the ``init`` checkpoint's demonstrations (``demonstrations``), and,
    with a ``teacher``, every state of every rollout labelled by that teacher (DAgger carried
    on through RL, at no extra simulation)."""

    weight: float = 0.0
    """The loss's weight at the learner's first agent step [dimensionless]."""
    decay_steps: int = 0
    """0: the weight stays constant; N: it falls linearly to 0 at the learner's N-th agent step."""
    batch_size: int = 512
    """Labelled states drawn (uniformly, seeded) for the loss in each PPO minibatch."""
    teacher: str | None = None
    """An ego policy name (``egos.policies``, e.g. "cam_trusting@D") that labels every rollout state;
    checked when the config is made (not "sumo_driver", whose actions are SUMO's)."""
    demonstrations: bool = True
    """Draw also from the demonstrations stored with the ``init`` checkpoint (``egos.warm_start``)."""
    action_weights: tuple[float, ...] | None = None
    """Cost-sensitive cloning: per action (speed up, keep, slow down) the weight of a state whose
    label it is (a weighted mean, so the loss keeps its scale); None: all 1."""
    focal_gamma: float = 0.0
    """Focal weighting (Lin et al., 2017): each drawn state also weighs (1 - p)^focal_gamma, p the
    policy's probability of the teacher's label there (not differentiated), in the same weighted
    mean; so the pull goes to the states where the policy has left its teacher, which in a
    fine-tune are rare (results/league.md L34). 0: plain cross-entropy."""

    def __post_init__(self) -> None:
        _require(self.weight >= 0, "weight", f"must be >= 0, got {self.weight}")
        _require(self.focal_gamma >= 0, "focal_gamma", f"must be >= 0, got {self.focal_gamma}")
        _require(self.decay_steps >= 0, "decay_steps", f"must be >= 0, got {self.decay_steps}")
        _require(self.batch_size >= 1, "batch_size", f"must be >= 1, got {self.batch_size}")
        check_action_weights(self.action_weights, "action_weights")
        if self.teacher is not None:  # at load time, not when a league's first ego phase builds it
            require_teacher(self.teacher, "teacher")


def check_labelled_states(learner: "LearnerConfig", section: str, *, init_given: bool) -> None:
    """A :class:`ConfigError` unless the cloning loss (when on) has labelled states: a teacher, or
    an init checkpoint with demonstrations. Checked by the config that knows where ``init`` comes
    from (a league's ``ego_learner.init``, a sweep's per-seed warm start); the learner's build
    checks again that the checkpoint holds demonstrations."""
    _require(learner.cloning.weight == 0 or learner.cloning.teacher is not None or init_given,
             f"{section}cloning.weight",
             "needs labelled states: a cloning.teacher, or an init checkpoint with demonstrations")


def check_action_weights(weights: tuple[float, ...] | None, field: str) -> None:
    _require(weights is None or (len(weights) == 3 and all(w > 0 for w in weights)), field,
             f"must be three positive weights (speed up, keep, slow down) or null, got {weights}")


@dataclasses.dataclass(frozen=True)
class LearnerConfig:
    """A learner: algorithm, network, start and auxiliary loss (see the module docstring)."""

    algorithm: str = "ppo"
    init: str | None = None
    """A checkpoint folder to start from (its role, observation layout, action count and
    architecture must be this learner's); None: a fresh initialisation."""
    ppo: PPOConfig = PPOConfig()
    dqn: DQNConfig = DQNConfig()
    cloning: CloningConfig = CloningConfig()

    def __post_init__(self) -> None:
        _require(self.algorithm in ALGORITHMS, "algorithm", f"must be one of {ALGORITHMS}, got {self.algorithm!r}")
        if self.algorithm == "dqn":
            _require(self.init is None, "init", "starts PPO's actor-critic from a checkpoint; DQN has none")
            _require(self.cloning.weight == 0, "cloning.weight", "is an auxiliary loss of PPO; DQN has none")

    @property
    def gamma(self) -> float:
        return self.ppo.gamma if self.algorithm == "ppo" else self.dqn.gamma


@dataclasses.dataclass(frozen=True)
class RuntimeConfig:
    """How fast a job runs, never what it learns: the same config with other thread counts gives
    the same learner (up to floating-point order of threaded kernels); another worker count the
    same recipe on other episodes (``workers``)."""

    update_threads: int = 1
    """Torch threads for PPO's updates between rollouts; driving stays on one. With the 256-wide
    slot-set policies, 2 make an update 1.55-1.6 times faster on 2 cores (benchmarks/README.md)."""
    fit_threads: int | None = None
    """Torch threads for the warm start's fits (``egos.warm_start``); None: every core."""
    workers: int = 0
    """Processes that drive episodes, each with its own SUMO: the league's Ray actors, the warm
    start's demonstration workers, or ``egos.train``'s PPO rollout workers (``egos.workers``,
    each driving ``n_steps / workers`` transitions per agent of a rollout); 0: this process.
    Unlike the thread counts, it changes which episodes a learner drives (each worker has its own
    seed stream), though not the size of its rollouts in ``egos.train``; the league's actors each
    drive a full ``n_steps`` per agent, so there a rollout grows with the count (SB3's ``n_envs``)."""
    ray_address: str | None = None
    """An existing Ray cluster for the league to join; None starts a local Ray with this machine's cores."""

    def __post_init__(self) -> None:
        _require(self.update_threads >= 1, "update_threads", f"must be >= 1, got {self.update_threads}")
        _require(self.fit_threads is None or self.fit_threads >= 1, "fit_threads",
                 f"must be >= 1 or null, got {self.fit_threads}")
        _require(self.workers >= 0, "workers", f"must be >= 0, got {self.workers}")


def refuse_unsupported(section: str, config, fields: dict[str, str], entry: str) -> None:
    """A :class:`ConfigError` for the first of ``fields`` (name -> why) that ``config`` sets to
    anything but its default: ``entry`` cannot honour it, and says so instead of ignoring it."""
    default = type(config)()
    for name, why in fields.items():
        if getattr(config, name) != getattr(default, name):
            raise ConfigError(f"{section}.{name}: {entry} cannot use it ({why})")


# -- the factory ----------------------------------------------------------------------------------------

def ppo_arguments(config: LearnerConfig, layout: dict, *, seed: int, tensorboard: str | Path | None) -> dict:
    """SB3 PPO keyword arguments (and SharedPPO's reward scale) of ``config`` for ``layout``."""
    p = config.ppo
    if p.extractor == "slot_set" and "present" not in layout["fields_per_slot"]:
        raise ConfigError('ppo.extractor: "slot_set" needs "present" in env.observation.extra_fields')
    return dict(n_steps=p.n_steps, batch_size=p.batch_size, n_epochs=p.n_epochs, learning_rate=p.learning_rate,
                gamma=p.gamma, gae_lambda=p.gae_lambda, ent_coef=p.ent_coef, vf_coef=p.vf_coef,
                clip_range=p.clip_range, max_grad_norm=p.max_grad_norm, reward_scale=p.reward_scale,
                critic_warmup_steps=p.critic_warmup_steps,
                policy_kwargs=policy_kwargs(p.net_arch, p.extractor, layout, p.extractor_hidden,
                                            p.share_features_extractor),
                seed=seed, tensorboard_log=None if tensorboard is None else str(tensorboard), verbose=0)


def make_learner(config: LearnerConfig, env, *, seed: int, layout: dict, runtime: RuntimeConfig = RuntimeConfig(),
                 tensorboard: str | Path | None = None, role: str = "ego", steps_before: int = 0, teacher=None,
                 weights_from: str | Path | None = None, learner_class=None, **learner_args):
    """The learner of ``config`` on ``env`` (a ParallelEnv of ``role``'s agents with observation
    ``layout``): built, started from ``config.init`` when given, with its cloning loss.

    ``steps_before``: agent steps this learner has already made (a league phase after the first),
    so the critic warm-up and the cloning schedule run on the learner's own clock. ``teacher``:
    the ``cloning.teacher`` policy object (the caller builds it: it needs an arena env).
    ``weights_from``: a checkpoint whose weights replace ``config.init``'s (a league's newest
    snapshot); the cloning loss's demonstrations still come from ``config.init``.
    ``learner_class`` (default SharedPPO) and ``learner_args``: another collector, e.g. Ray's."""
    if config.algorithm == "dqn":
        d = config.dqn
        return SharedDQN(env, episode_seed=seed, learning_rate=d.learning_rate, buffer_size=d.buffer_size,
                         learning_starts=d.learning_starts, batch_size=d.batch_size, train_freq=d.train_freq,
                         gradient_steps=d.gradient_steps, target_update_interval=d.target_update_interval,
                         exploration_fraction=d.exploration_fraction, exploration_final_eps=d.exploration_final_eps,
                         gamma=d.gamma, policy_kwargs={"net_arch": list(d.net_arch)}, seed=seed,
                         tensorboard_log=None if tensorboard is None else str(tensorboard), verbose=0)
    cls = learner_class or SharedPPO
    model = cls(env, episode_seed=seed, update_threads=runtime.update_threads, steps_before=steps_before,
                **ppo_arguments(config, layout, seed=seed, tensorboard=tensorboard), **learner_args)
    start = weights_from if weights_from is not None else config.init
    if start is not None:
        start_from(model.policy, start, layout=layout, role=role)
    demonstrations = None
    if config.init is not None and config.cloning.weight > 0 and config.cloning.demonstrations:
        demonstrations = load_demonstrations(config.init)
    if config.cloning.weight > 0:
        if demonstrations is None and teacher is None:
            where = "there is no init checkpoint" if config.init is None else f"{config.init} holds no demonstrations"
            raise ConfigError(f"cloning.weight: no labelled states: {where} and cloning.teacher is not set")
        model.cloning = CloningLoss(config.cloning, demonstrations, teacher=teacher, seed=seed)
    return model


def start_from(policy, path: str | Path, *, layout: dict, role: str) -> dict:
    """Load checkpoint ``path``'s weights into ``policy`` after checking that it is a checkpoint of
    ``role`` for this observation ``layout``, action count and architecture; returns its meta."""
    meta = read_meta(path)
    if checkpoint_role(meta) != role:
        raise CheckpointError(f"learner.init: {path} is a checkpoint of an {checkpoint_role(meta)} policy, "
                              f"this learner is the {role}'s")
    theirs = meta["observation"]["layout"]
    ours = json.loads(json.dumps(layout))
    if theirs != ours:
        differing = sorted(k for k in {*theirs, *ours} if theirs.get(k) != ours.get(k))
        detail = "; ".join(f"{k}: checkpoint {theirs.get(k)!r}, env {ours.get(k)!r}" for k in differing)
        raise CheckpointError(f"learner.init: {path} was made for another observation layout ({detail})")
    actions = int(policy.action_space.n)
    if int(meta["action_space"]["n"]) != actions:
        raise CheckpointError(f"learner.init: {path} has {meta['action_space']['n']} actions, the env's {role} "
                              f"has {actions}")
    loaded, _ = load_policy(path, observation_size=int(policy.observation_space.shape[0]))
    mine = {k: tuple(v.shape) for k, v in policy.state_dict().items()}
    given = {k: tuple(v.shape) for k, v in loaded.state_dict().items()}
    if mine != given:
        raise CheckpointError(f"learner.init: {path}'s network (net_arch {meta['net_arch']}, encoder "
                              f"{meta.get('features_extractor')}) is not the one learner.ppo describes; "
                              f"differing tensors: {sorted(set(mine.items()) ^ set(given.items()))[:4]}")
    policy.load_state_dict(loaded.state_dict())
    return meta


# -- demonstrations stored with a checkpoint --------------------------------------------------------------

def save_demonstrations(checkpoint: str | Path, observations: np.ndarray, actions: np.ndarray) -> dict:
    """Store labelled states beside a checkpoint's weights (plain arrays, no pickle); returns the
    entry for its ``meta.json`` (file, transitions, SHA-256)."""
    path = Path(checkpoint) / DEMONSTRATIONS
    np.savez_compressed(path, observations=np.asarray(observations, dtype=np.float32),
                        actions=np.asarray(actions, dtype=np.int64))
    return {"file": DEMONSTRATIONS, "transitions": int(len(actions)), "sha256": file_sha256(path)}


def load_demonstrations(checkpoint: str | Path) -> tuple[np.ndarray, np.ndarray] | None:
    """A checkpoint's stored (observations, actions), hash-checked; None if it has none."""
    meta = read_meta(checkpoint)
    entry = meta.get("demonstrations")
    if not entry:
        return None
    path = Path(checkpoint) / entry["file"]
    if not path.is_file() or file_sha256(path) != entry["sha256"]:
        raise CheckpointError(f"{path}: missing, or its SHA-256 does not match meta.json (truncated or tampered)")
    with np.load(path, allow_pickle=False) as data:
        return data["observations"], data["actions"]


# -- the auxiliary loss -----------------------------------------------------------------------------------

def label_weights(action_weights: tuple[float, ...] | None) -> th.Tensor | None:
    """Per-action weights as a tensor indexed by action; None stays None (all 1)."""
    return None if action_weights is None else th.tensor(action_weights, dtype=th.float32)


def weighted_cross_entropy(log_prob: th.Tensor, actions: th.Tensor, weights: th.Tensor | None,
                           focal_gamma: float = 0.0) -> th.Tensor:
    """The cloning loss: minus the mean log-probability of the teacher's ``actions``, each
    weighted by its action's weight and, with ``focal_gamma``, by (1 - p)^focal_gamma (p the
    label's probability, a constant here): a weighted mean, so the loss keeps its scale."""
    if weights is None and focal_gamma == 0:
        return -log_prob.mean()
    w = th.ones_like(log_prob) if weights is None else weights[actions]
    if focal_gamma:
        w = w * (1.0 - log_prob.detach().exp()).clamp(min=0.0) ** focal_gamma
    return -(w * log_prob).sum() / w.sum().clamp(min=1e-12)


def teacher_labels(teacher, states: np.ndarray) -> np.ndarray:
    """``teacher``'s action for each row of ``states`` (float32, one observation per row), as int64."""
    chosen = teacher.act(dict(enumerate(states)))
    return np.array([chosen[i] for i in range(len(states))], dtype=np.int64)


class CloningLoss:
    """:class:`CloningConfig` at work inside a PPO learner: the labelled states, the schedule and
    the loss. ``SharedPPO`` calls :meth:`add_rollout` once per update (before the buffer is
    shuffled) and :meth:`loss` in every minibatch."""

    def __init__(self, config: CloningConfig, demonstrations: tuple[np.ndarray, np.ndarray] | None, *,
                 teacher=None, seed: int = 0) -> None:
        self.config = config
        self.teacher = teacher
        self.weights = label_weights(config.action_weights)
        self.generator = th.Generator().manual_seed(seed)
        # The labelled states in order (the demonstrations, then each rollout's), rows [:labelled]
        # of storage that grows by half when full: a rollout's states are copied into place, where
        # joining the pool anew for every update copied all of it each time (30 ms for R29's
        # 280,000 demonstrations, 5 % of a fine-tune's update and rollout on 2026-12-24's host).
        self._states: th.Tensor | None = None
        self._labels: th.Tensor | None = None
        self.labelled = 0
        """States the loss draws from."""
        if demonstrations is not None:
            self._append(th.as_tensor(demonstrations[0]), th.as_tensor(demonstrations[1]))

    def labelled_states(self) -> tuple[th.Tensor, th.Tensor]:
        """(states, labels) the loss draws from, in the order they came (views, not copies)."""
        if self._states is None:
            return th.empty(0), th.empty(0, dtype=th.int64)
        return self._states[:self.labelled], self._labels[:self.labelled]

    def _append(self, states: th.Tensor, labels: th.Tensor) -> None:
        stop = self.labelled + len(labels)
        if self._states is None or stop > len(self._labels):
            capacity = max(stop, len(self._labels) * 3 // 2 if self._labels is not None else 0)
            grown_states = th.empty((capacity, *states.shape[1:]),
                                    dtype=states.dtype if self._states is None else self._states.dtype)
            grown_labels = th.empty(capacity, dtype=th.int64)
            if self._states is not None:
                grown_states[:self.labelled] = self._states[:self.labelled]
                grown_labels[:self.labelled] = self._labels[:self.labelled]
            self._states, self._labels = grown_states, grown_labels
        self._states[self.labelled:stop] = states
        self._labels[self.labelled:stop] = labels
        self.labelled = stop

    def weight_at(self, step: int) -> float:
        """The loss's weight at the learner's agent step ``step`` (constant, or linear to 0)."""
        c = self.config
        if c.decay_steps == 0:
            return c.weight
        return c.weight * max(0.0, 1.0 - step / c.decay_steps)

    def add_rollout(self, observations: np.ndarray, labels: np.ndarray | None = None) -> None:
        """With a teacher: label every state of a rollout (all of them real transitions) and keep them.
        ``labels``: the teacher's actions for those states, already made elsewhere (the rollout
        workers, ``egos.workers``), shaped like ``observations`` without its last axis."""
        if self.teacher is None:
            return
        states = observations.reshape(-1, observations.shape[-1]).astype(np.float32)
        if labels is None:
            labels = teacher_labels(self.teacher, states)
        self._append(th.as_tensor(states), th.as_tensor(np.asarray(labels, dtype=np.int64).reshape(len(states))))

    def loss(self, policy) -> th.Tensor:
        """The weighted cross-entropy of ``policy`` on a fresh random batch of labelled states."""
        observations, actions = self.labelled_states()
        batch = th.randint(0, len(actions), (self.config.batch_size,), generator=self.generator)
        log_prob = policy.get_distribution(observations[batch]).log_prob(actions[batch])
        return weighted_cross_entropy(log_prob, actions[batch], self.weights, self.config.focal_gamma)
