"""Behaviour-cloning warm start: the PPO policy first imitates a teacher ego, then PPO improves it.

Why: with the paper's actions (speed up, keep, slow down by ``delta_v_mps`` per decision),
stopping behind a queue from the speed limit takes about nine "slow down" decisions in a row.
A freshly initialised policy that brakes once and speeds up again gains nothing from that one
brake, so PPO sees almost no advantage for braking and learns it slowly (measured: a flat MLP
rear-ends standing queues in ~13 % of its drives after 300,000 agent steps). A teacher that
already drives shows the learner those sequences.

How (``TrainConfig.pretrain``):

1. :func:`collect_demonstrations` drives ``episodes`` episodes of the *learner's own env* with
   the teacher (any ``egos.policies`` name that drives this env, e.g. "cam_trusting", or a
   checkpoint), on seeds drawn from the run's seed (a stream of its own), and keeps every ego transition's observation,
   the teacher's action, and the discounted return of the rest of that ego's drive (eq. 4's
   rewards times ``reward_scale``, as the learner sees them; a drive cut by the time limit counts
   as ended there).
2. :func:`clone` fits the actor-critic on them: cross-entropy of the policy's action
   distribution against the teacher's action, plus ``value_coef`` times the squared error of
   the value head against the returns, for ``epochs`` passes in minibatches.

3. ``dagger_rounds`` times (DAgger, Ross et al. 2011): the clone drives ``dagger_episodes``
   episodes greedily, the teacher labels every state the clone reached, and the fit of step 2 is
   repeated on all demonstrations so far. A clone that agrees with its teacher on 95 % of the
   teacher's states still drifts into states the teacher never visits (it brakes a step late,
   then it is closer than the teacher ever was); DAgger shows it what to do there.

PPO then starts from these weights: its rollouts are the cloned policy's own (sampled) drives,
its critic starts from the teacher's returns instead of zero (with ``value_coef`` 0 the fit
leaves the critic alone, and a critic warm-up teaches it the clone's own returns). Everything is seeded: the same
config (and the same ``fit_threads``) gives the same demonstrations and the same cloned weights.

The fits run on ``fit_threads`` torch threads (default: every core), set only while fitting:
PPO's small per-step forward passes are faster on one thread (``egos.train``), a fit's
minibatches of 256 through the slot encoder are 1.5-1.6 times faster on two, 2.6-3.0 times
fitting the actor alone (``value_coef`` 0; benchmarks/README.md).

The driving, the other part of the warm start's time, can run in ``workers`` processes
(:class:`EpisodeWorkers`, each with its own SUMO): the episode seeds are drawn here in order
and the workers' chunks are joined in that order, so the demonstrations are the same for any
count. ``action_weights`` makes the cloning loss cost-sensitive (``weighted_cross_entropy``).

During PPO, :class:`CloningTerm` can keep going where DAgger stopped (``cloning_term_relabel``):
the teacher labels every state of each PPO rollout, the learner's own sampled drives, and the
cloning term draws from those labels too.
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
from collections.abc import Mapping
from types import SimpleNamespace
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

from arena.config import ConfigError, _require
from egos.checkpoint import greedy_actions
from egos.rule_based import params_from
from egos.threads import torch_threads


@dataclasses.dataclass(frozen=True)
class PretrainConfig:
    """Behaviour cloning before PPO (off when ``teacher`` is None)."""

    teacher: str | None = None
    """An ego policy name (``egos.policies``; it must drive the learner's env, so not "sumo_driver")
    or a checkpoint folder; None: no warm start."""
    teacher_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """For the "cam_trusting" teacher: :class:`egos.rule_based.CamTrustingParams` fields to change,
    e.g. {"margin_s": 3.0, "headway_s": 2.0} (a more careful teacher than the yardstick)."""
    episodes: int = 500
    """Teacher episodes to learn from (each ~36 decisions per ego)."""
    epochs: int = 5
    """Passes over the demonstrations."""
    batch_size: int = 256
    learning_rate: float = 1e-3
    learning_rate_end: float | None = None
    """None: every epoch at ``learning_rate``; a rate: it falls geometrically from
    ``learning_rate`` in the first epoch to this in the last: a finer fit at the end, which
    raises the agreement with the teacher (README, *Learned egos*)."""
    value_coef: float = 0.5
    """Weight of the value head's squared error against the demonstrations' returns. 0: the fit
    leaves the value function as initialised and skips its forward pass, about half of a fit's
    work with an encoder of its own (``ppo.share_features_extractor`` false); a critic
    warm-up (``ppo.critic_warmup_steps``) then teaches it from the clone's own drives."""
    dagger_rounds: int = 0
    """DAgger rounds after the first fit: the clone drives (greedily) ``dagger_episodes`` more
    episodes, the teacher labels every state it reaches, and the policy is fitted again on all
    demonstrations so far. It teaches the clone to recover from its own mistakes, which plain
    cloning never shows it."""
    dagger_episodes: int = 200
    dagger_epochs: int = 5
    """Passes over all demonstrations so far in each DAgger refit (it starts from the last fit)."""
    cloning_term_steps: int = 0
    """Keep cloning during PPO (the demonstration term of DAPG, Rajeswaran et al. 2018): before
    each PPO update, this many optimizer steps on the policy's cross-entropy against the teacher's
    actions, on minibatches of ``cloning_term_batch`` drawn from the warm start's demonstrations.
    Plain PPO from a clone wore its driving down in every run measured; this holds it near the
    teacher while PPO works on the rest (README, *Learned egos*). 0: off. Not during a critic
    warm-up (the actor is frozen then)."""
    cloning_term_batch: int = 512
    cloning_term_relabel: bool = False
    """With the cloning term: the teacher also labels every state of each PPO rollout (the
    learner's own sampled drives, all of them real transitions) and the term draws its
    minibatches from those labels as well as from the warm start's demonstrations: DAgger
    carried on through PPO, at no extra simulation. Labels are gathered during a critic warm-up
    too; the term's optimizer steps still wait for it to end."""
    fit_threads: int | None = None
    """Torch threads while fitting (the warm start's fits, not PPO); None: every core."""
    workers: int = 1
    """Processes that drive the demonstration and DAgger episodes, each with its own SUMO
    (libsumo runs one simulation per process); 1: this process. The seeds, their order and the
    demonstrations are the same for any count (a deterministic teacher; tested), so it changes
    only how long the driving takes. Workers sit idle during the fits."""
    action_weights: tuple[float, ...] | None = None
    """Cost-sensitive cloning: per action (speed up, keep, slow down; the env's order) the weight
    of a demonstration whose teacher label it is, in the fits' and the cloning term's
    cross-entropy (a weighted mean). None: all 1. The clone's mistakes sit where the teacher's
    decision flips; going a step early there is a near miss, waiting a step costs half a second,
    so e.g. (1, 1, 2) moves its doubt towards slowing down."""

    def __post_init__(self) -> None:
        _require(self.episodes >= 1, "pretrain.episodes", f"must be >= 1, got {self.episodes}")
        _require(self.epochs >= 1, "pretrain.epochs", f"must be >= 1, got {self.epochs}")
        _require(self.batch_size >= 1, "pretrain.batch_size", f"must be >= 1, got {self.batch_size}")
        _require(self.learning_rate > 0, "pretrain.learning_rate", f"must be positive, got {self.learning_rate}")
        _require(self.learning_rate_end is None or 0 < self.learning_rate_end <= self.learning_rate,
                 "pretrain.learning_rate_end", f"must be in (0, learning_rate], got {self.learning_rate_end}")
        _require(self.value_coef >= 0, "pretrain.value_coef", f"must be >= 0, got {self.value_coef}")
        _require(self.dagger_rounds >= 0, "pretrain.dagger_rounds", f"must be >= 0, got {self.dagger_rounds}")
        _require(self.dagger_episodes >= 1, "pretrain.dagger_episodes", f"must be >= 1, got {self.dagger_episodes}")
        _require(self.dagger_epochs >= 1, "pretrain.dagger_epochs", f"must be >= 1, got {self.dagger_epochs}")
        _require(self.cloning_term_steps >= 0, "pretrain.cloning_term_steps",
                 f"must be >= 0, got {self.cloning_term_steps}")
        _require(self.cloning_term_batch >= 1, "pretrain.cloning_term_batch",
                 f"must be >= 1, got {self.cloning_term_batch}")
        _require(self.cloning_term_steps == 0 or self.teacher is not None, "pretrain.cloning_term_steps",
                 "needs a teacher (pretrain.teacher) to clone")
        _require(not self.cloning_term_relabel or self.cloning_term_steps > 0, "pretrain.cloning_term_relabel",
                 "labels states for the cloning term, which is off (pretrain.cloning_term_steps 0)")
        _require(self.fit_threads is None or self.fit_threads >= 1, "pretrain.fit_threads",
                 f"must be >= 1 or null, got {self.fit_threads}")
        _require(self.workers >= 1, "pretrain.workers", f"must be >= 1, got {self.workers}")
        _require(self.action_weights is None or (len(self.action_weights) == 3 and all(
            w > 0 for w in self.action_weights)), "pretrain.action_weights",
                 f"must be three positive weights (speed up, keep, slow down) or null, got {self.action_weights}")
        if self.teacher_params:
            _require(self.teacher == "cam_trusting", "pretrain.teacher_params",
                     f"only the cam_trusting teacher takes parameters, not {self.teacher!r}")
            try:
                params_from(self.teacher_params)
            except ValueError as exc:
                raise ConfigError(f"pretrain.teacher_params: {exc}") from None


@dataclasses.dataclass
class Demonstrations:
    observations: np.ndarray  # (n, observation size)
    actions: np.ndarray       # (n,) the teacher's
    returns: np.ndarray       # (n,) discounted, scaled returns of the rest of the drive
    outcomes: dict            # outcome -> count over the driven drives

    def __add__(self, other: "Demonstrations") -> "Demonstrations":
        return Demonstrations(np.concatenate([self.observations, other.observations]),
                              np.concatenate([self.actions, other.actions]),
                              np.concatenate([self.returns, other.returns]),
                              {k: self.outcomes.get(k, 0) + other.outcomes.get(k, 0)
                               for k in {*self.outcomes, *other.outcomes}})


def episode_seeds(rng: np.random.Generator, episodes: int) -> list[int]:
    """The reset seeds of ``episodes`` episodes, drawn from ``rng`` in order."""
    return [int(rng.integers(0, 2**31 - 1)) for _ in range(episodes)]


def collect_demonstrations(env, teacher, episodes: int, *, rng: np.random.Generator, gamma: float,
                           reward_scale: float = 1.0, progress=None, driver=None) -> Demonstrations:
    """Drive ``episodes`` episodes of ``env``, each reset with a seed drawn from ``rng``, and keep
    the ``teacher``'s action for every ego state. ``driver`` (default: the teacher; both are
    objects with ``act``) picks the actions that are driven, so returns and outcomes are the
    driver's (DAgger). ``progress`` (a tqdm bar) advances once per episode."""
    return drive_episodes(env, teacher, episode_seeds(rng, episodes), gamma=gamma, reward_scale=reward_scale,
                          progress=progress, driver=driver)


def drive_episodes(env, teacher, seeds: list[int], *, gamma: float, reward_scale: float = 1.0, progress=None,
                   driver=None) -> Demonstrations:
    """:func:`collect_demonstrations` on the given episode ``seeds``."""
    observations, actions, returns = [], [], []
    outcomes: dict[str, int] = {}
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        drives: dict[str, list] = {a: [] for a in obs}
        while env.agents:
            live = {a: obs[a] for a in env.agents}
            labels = teacher.act(live)
            chosen = labels if driver is None else driver.act(live)
            next_obs, rewards, terminations, truncations, infos = env.step(chosen)
            for agent, label in labels.items():
                drives[agent].append((obs[agent], label, float(rewards[agent]) * reward_scale))
                if terminations[agent] or truncations[agent]:
                    outcome = infos[agent].get("outcome", "unknown")
                    outcomes[outcome] = outcomes.get(outcome, 0) + 1
            obs = next_obs
        for drive in drives.values():
            tail = 0.0
            for o, a, r in reversed(drive):
                tail = r + gamma * tail
                observations.append(o)
                actions.append(a)
                returns.append(tail)
        if progress is not None:
            progress.update(1)
    return Demonstrations(np.asarray(observations, dtype=np.float32), np.asarray(actions, dtype=np.int64),
                          np.asarray(returns, dtype=np.float32), outcomes)


class EpisodeWorkers:
    """``PretrainConfig.workers`` processes that drive episodes for the warm start.

    Each builds, once, the learner's env (from its ``EnvConfig``), the teacher and a copy of the
    policy. A call hands out chunks of the episode seeds in order, with the policy's current
    weights when the clone drives (DAgger), and joins the chunks' demonstrations in seed order,
    so the result is :func:`drive_episodes`'s on the same seeds. Processes are spawned (a fork
    would copy this process's SUMO connection); use it as a context manager."""

    # episodes per task: the bar moves often; the weights go with each task, small beside 10 episodes
    CHUNK_EPISODES = 10

    def __init__(self, count: int, env_config, teacher: str, teacher_params: Mapping[str, Any], *, seed: int,
                 policy, gamma: float, reward_scale: float) -> None:
        import multiprocessing

        self.gamma, self.reward_scale = gamma, reward_scale
        # The policy travels as its class and constructor arguments (SB3's own save recipe, which
        # leaves out share_features_extractor: without it a policy with two encoders would come
        # back with one), its weights as numpy arrays with each task: torch tensors sent to a
        # process would share memory with this one's live parameters.
        arguments = policy._get_constructor_parameters()
        if hasattr(policy, "share_features_extractor"):
            arguments["share_features_extractor"] = policy.share_features_extractor
        recipe = (type(policy), arguments)
        self.pool = multiprocessing.get_context("spawn").Pool(
            count, initializer=_start_worker, initargs=(env_config, teacher, dict(teacher_params), seed, recipe))

    def __enter__(self) -> "EpisodeWorkers":
        return self

    def __exit__(self, *exc) -> None:
        self.pool.terminate()
        self.pool.join()

    def drive(self, seeds: list[int], *, progress=None, driver=None) -> Demonstrations:
        """The teacher's (``driver`` None) or a policy's (``driver``, of the class the workers were
        built with) greedy episodes on ``seeds``, each state labelled by the teacher."""
        chunks = [seeds[i:i + self.CHUNK_EPISODES] for i in range(0, len(seeds), self.CHUNK_EPISODES)]
        weights = None if driver is None else {k: v.detach().cpu().numpy().copy()
                                                for k, v in driver.state_dict().items()}
        tasks = [(chunk, weights, self.gamma, self.reward_scale) for chunk in chunks]
        joined = None
        for part, chunk in zip(self.pool.imap(_drive_chunk, tasks), chunks):  # in seed order
            joined = part if joined is None else joined + part
            if progress is not None:
                progress.update(len(chunk))
        return joined


_WORKER: dict[str, Any] = {}  # one worker process's env, teacher and policy (set once by _start_worker)


def _start_worker(env_config, teacher: str, teacher_params: dict, seed: int, recipe) -> None:
    import arena
    from egos.policies import make_policy

    th.set_num_threads(1)  # driving: tiny forward passes (egos.threads)
    env = arena.parallel_env(config=env_config)
    policy_class, constructor_parameters = recipe
    policy = policy_class(**constructor_parameters)
    policy.set_training_mode(False)
    _WORKER.update(env=env, teacher=make_policy(teacher, env, np.random.default_rng(seed), teacher_params or None),
                   policy=policy)


def _drive_chunk(task) -> Demonstrations:
    seeds, weights, gamma, reward_scale = task
    driver = None
    if weights is not None:
        _WORKER["policy"].load_state_dict({k: th.from_numpy(v) for k, v in weights.items()})
        driver = greedy_driver(_WORKER["policy"])
    return drive_episodes(_WORKER["env"], _WORKER["teacher"], seeds, gamma=gamma, reward_scale=reward_scale,
                          driver=driver)


def fit_to_teacher(policy, env, teacher, config: PretrainConfig, *, seed: int, gamma: float,
                   reward_scale: float = 1.0) -> tuple[dict, Demonstrations]:
    """Clone ``teacher`` into the SB3 actor-critic ``policy`` on ``env`` per ``config``: teacher
    demonstrations, a fit, then ``dagger_rounds`` rounds of clone-driven, teacher-labelled episodes
    and a refit on everything. Episode seeds come from ``seed``'s own stream. Returns the summary:
    transitions, the teacher's outcomes, per DAgger round the clone's outcomes and its agreement
    with the teacher on the states it reached before the refit, and the last fit's losses and
    agreement. With ``config.workers`` above 1 the workers build their own teacher from
    ``config.teacher`` and ``config.teacher_params``, so ``teacher`` must be that one."""
    rng = np.random.default_rng([seed, 1])  # the episodes' seeds, drawn in order whoever drives them
    with contextlib.ExitStack() as stack:
        if config.workers > 1:
            workers = stack.enter_context(EpisodeWorkers(
                config.workers, env.config, config.teacher, config.teacher_params, seed=seed, policy=policy,
                gamma=gamma, reward_scale=reward_scale))

            def collect(episodes, progress, dagger=False):
                return workers.drive(episode_seeds(rng, episodes), progress=progress, driver=policy if dagger else None)
        else:
            def collect(episodes, progress, dagger=False):
                return drive_episodes(env, teacher, episode_seeds(rng, episodes), gamma=gamma,
                                      reward_scale=reward_scale, progress=progress,
                                      driver=greedy_driver(policy) if dagger else None)

        with tqdm(total=config.episodes, desc=f"demonstrations ({config.teacher})", unit="episode") as bar:
            demos = collect(config.episodes, bar)
        teacher_outcomes = demos.outcomes
        stats = clone(policy, demos, config, seed=seed)
        rounds = []
        for round_index in range(config.dagger_rounds):
            with tqdm(total=config.dagger_episodes, desc=f"DAgger round {round_index + 1}", unit="episode") as bar:
                more = collect(config.dagger_episodes, bar, dagger=True)
            rounds.append({"clone_outcomes": more.outcomes, "agreement_before": agreement(policy, more)})
            demos = demos + more
            stats = clone(policy, demos, config, seed=seed + round_index + 1, epochs=config.dagger_epochs)
    return {"transitions": len(demos.actions), "teacher_outcomes": teacher_outcomes, "dagger": rounds, **stats}, demos


def clone(policy, demos: Demonstrations, config: PretrainConfig, *, seed: int,
          epochs: int | None = None) -> dict[str, float]:
    """Fit an SB3 actor-critic ``policy`` to ``demos`` (on ``config.fit_threads`` threads); returns
    the last epoch's mean losses and the share of demonstrations on which the policy's most
    probable action is the teacher's."""
    with torch_threads(config.fit_threads):
        return _fit(policy, demos, config, seed=seed, epochs=epochs)


def _fit(policy, demos: Demonstrations, config: PretrainConfig, *, seed: int, epochs: int | None) -> dict[str, float]:
    generator = th.Generator().manual_seed(seed)
    optimizer = th.optim.Adam(policy.parameters(), lr=config.learning_rate)
    obs = th.as_tensor(demos.observations)
    actions = th.as_tensor(demos.actions)
    returns = th.as_tensor(demos.returns)
    policy.set_training_mode(True)
    stats = {}
    n_epochs = config.epochs if epochs is None else epochs
    fit_values = config.value_coef > 0
    weights = label_weights(config.action_weights)
    end = config.learning_rate if config.learning_rate_end is None else config.learning_rate_end
    # a bar per fit: the warm start's first fit alone runs for minutes
    for epoch in tqdm(range(n_epochs), desc=f"fitting to {len(obs)} demonstrations", unit="epoch", leave=False):
        for group in optimizer.param_groups:
            group["lr"] = config.learning_rate * (end / config.learning_rate) ** (epoch / max(1, n_epochs - 1))
        order = th.randperm(len(obs), generator=generator)
        totals = {"policy_loss": 0.0, "value_loss": 0.0} if fit_values else {"policy_loss": 0.0}
        for start in range(0, len(obs), config.batch_size):
            batch = order[start:start + config.batch_size]
            if fit_values:
                values, log_prob, _ = policy.evaluate_actions(obs[batch], actions[batch])
                value_loss = th.nn.functional.mse_loss(values.flatten(), returns[batch])
                totals["value_loss"] += value_loss.item() * len(batch)
                value_term = config.value_coef * value_loss
            else:  # the actor alone: the value function's forward pass would be half the work
                log_prob = policy.get_distribution(obs[batch]).log_prob(actions[batch])
                value_term = 0.0
            policy_loss = weighted_cross_entropy(log_prob, actions[batch], weights)
            loss = policy_loss + value_term
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            totals["policy_loss"] += policy_loss.item() * len(batch)
        stats = {k: v / len(obs) for k, v in totals.items()}
    policy.set_training_mode(False)
    stats["agreement"] = agreement(policy, demos)
    return stats


class CloningTerm(BaseCallback):
    """``PretrainConfig.cloning_term_steps``: before each PPO update (SB3 calls
    ``on_rollout_end`` just before ``train``), ``steps`` optimizer steps of the policy's
    cross-entropy against the teacher on random minibatches of ``demos``. It uses PPO's own
    optimizer (so PPO's learning rate) and skips updates while the actor is frozen. With a
    ``teacher`` (``cloning_term_relabel``) it first has the teacher label every observation of
    the rollout just collected and adds them to the states it draws from."""

    def __init__(self, demos: Demonstrations, steps: int, batch_size: int, *, seed: int, teacher=None,
                 action_weights: tuple[float, ...] | None = None) -> None:
        super().__init__()
        self.weights = label_weights(action_weights)
        self.observations = [th.as_tensor(demos.observations)]
        self.actions = [th.as_tensor(demos.actions)]
        self.steps, self.batch_size = steps, batch_size
        self.generator = th.Generator().manual_seed(seed)
        self.teacher = teacher

    @property
    def labelled(self) -> int:
        """States the term draws from: the demonstrations plus every relabelled rollout state."""
        return sum(len(a) for a in self.actions)

    def _relabel_rollout(self) -> None:
        # SharedPPO fills every buffer entry with a real transition, so all of them are states
        # the learner reached; the teacher decides per observation, whichever ego it came from.
        buffer = self.model.rollout_buffer
        states = buffer.observations.reshape(-1, buffer.observations.shape[-1]).astype(np.float32)
        labels = self.teacher.act(dict(enumerate(states)))
        self.observations.append(th.as_tensor(states))
        self.actions.append(th.as_tensor(np.array([labels[i] for i in range(len(states))], dtype=np.int64)))

    def _on_rollout_end(self) -> None:
        policy = self.model.policy
        if self.teacher is not None:
            self._relabel_rollout()
            self.logger.record("train/cloning_states", self.labelled)
        if not any(q.requires_grad for q in policy.action_net.parameters()):
            return  # a critic warm-up holds the actor still
        if len(self.actions) > 1:  # one tensor to draw from, built once per update
            self.observations, self.actions = [th.cat(self.observations)], [th.cat(self.actions)]
        observations, actions = self.observations[0], self.actions[0]
        policy.set_training_mode(True)
        losses = []
        for _ in range(self.steps):
            batch = th.randint(0, len(actions), (self.batch_size,), generator=self.generator)
            log_prob = policy.get_distribution(observations[batch]).log_prob(actions[batch])
            loss = weighted_cross_entropy(log_prob, actions[batch], self.weights)
            policy.optimizer.zero_grad()
            loss.backward()
            policy.optimizer.step()
            losses.append(loss.item())
        policy.set_training_mode(False)
        self.logger.record("train/cloning_loss", float(np.mean(losses)))

    def _on_step(self) -> bool:
        return True


def greedy_driver(policy) -> SimpleNamespace:
    """An object whose ``act`` drives an SB3 ``policy`` greedily (a DAgger round's clone)."""
    return SimpleNamespace(act=functools.partial(greedy_actions, policy))


def label_weights(action_weights: tuple[float, ...] | None) -> th.Tensor | None:
    """``PretrainConfig.action_weights`` as a tensor indexed by action; None stays None (all 1)."""
    return None if action_weights is None else th.tensor(action_weights, dtype=th.float32)


def weighted_cross_entropy(log_prob: th.Tensor, actions: th.Tensor, weights: th.Tensor | None) -> th.Tensor:
    """The cloning loss: minus the mean log-probability of the teacher's ``actions``, each
    weighted by its action's weight (a weighted mean, so the loss keeps its scale)."""
    if weights is None:
        return -log_prob.mean()
    w = weights[actions]
    return -(w * log_prob).sum() / w.sum()


def agreement(policy, demos: Demonstrations) -> float:
    """The share of ``demos`` on which the policy's most probable action is the teacher's."""
    with th.no_grad():
        greedy = policy.get_distribution(th.as_tensor(demos.observations)).distribution.probs.argmax(dim=1)
    return float((greedy == th.as_tensor(demos.actions)).float().mean())
