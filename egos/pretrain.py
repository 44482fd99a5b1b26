"""Behaviour-cloning warm start: the PPO policy first imitates a teacher ego, then PPO improves it.

Why: with the paper's actions (speed up, keep, slow down by ``delta_v_mps`` per decision),
stopping behind a queue from the speed limit takes about nine "slow down" decisions in a row.
A freshly initialised policy that brakes once and speeds up again gains nothing from that one
brake, so PPO sees almost no advantage for braking and learns it slowly (measured: a flat MLP
rear-ends standing queues in ~13 % of its drives after 300,000 agent steps). A teacher that
already drives shows the learner those sequences.

How (:class:`WarmStartConfig`, run by ``python -m egos.warm_start``, which writes the clone as a
checkpoint for any learner's ``init``):

1. :func:`collect_demonstrations` drives ``episodes`` episodes of the *learner's own env* with
   the teacher (any ``egos.policies`` name that drives this env, e.g. "cam_trusting", or a
   checkpoint), on train-split seeds drawn from the run's seed (a stream of its own), and keeps
   every ego transition's observation,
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
config (and the same ``runtime.fit_threads``) gives the same demonstrations and the same cloned weights.

The fits run on ``runtime.fit_threads`` torch threads (default: every core), set only while fitting:
PPO's small per-step forward passes are faster on one thread (``egos.train``), a fit's
minibatches of 256 through the slot encoder are 1.5-1.6 times faster on two, 2.6-3.0 times
fitting the actor alone (``value_coef`` 0; benchmarks/README.md).

The driving, the other part of the warm start's time, can run in ``runtime.workers`` processes
(:class:`EpisodeWorkers`, each with its own SUMO): the episode seeds are drawn here in order
and the workers' chunks are joined in that order, so the demonstrations are the same for any
count. ``action_weights`` makes the cloning loss cost-sensitive (``weighted_cross_entropy``).

During PPO, the learner's cloning loss (``egos.learner.CloningConfig``) can keep going where
DAgger stopped: with a ``cloning.teacher`` every state of each PPO rollout is labelled too.
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import time
from types import SimpleNamespace
from typing import Any

import numpy as np
import torch as th
from tqdm import tqdm

from arena.config import EnvConfig, _require
from arena.splits import draw_training_seed
from egos.checkpoint import greedy_actions
from egos.learner import (LearnerConfig, RuntimeConfig, check_action_weights, label_weights, refuse_unsupported,
                          weighted_cross_entropy)
from egos.policies import require_teacher
from egos.threads import one_thread_per_worker, torch_threads
from egos.workers import policy_recipe, policy_weights


@dataclasses.dataclass(frozen=True)
class WarmStartConfig:
    """A warm start (``python -m egos.warm_start``): the teacher, the fits, the evaluation of the
    clone on the tune split, the env and the learner whose network is cloned."""

    seed: int = 0
    """Seeds the policy's initialisation, the demonstration seeds and the fits' minibatches."""
    teacher: str = "cam_trusting@D"
    """An ego policy name that drives the learner's env (``egos.policies``: a preset such as
    "cam_trusting@D", a variant, or a checkpoint folder; not "sumo_driver")."""
    episodes: int = 500
    """Teacher episodes to learn from (each ~36 decisions per ego), on train-split seeds."""
    epochs: int = 5
    """Passes over the demonstrations."""
    batch_size: int = 256
    learning_rate: float = 1e-3
    learning_rate_end: float | None = None
    """None: every epoch at ``learning_rate``; a rate: it falls geometrically from
    ``learning_rate`` in the first epoch to this in the last: a finer fit at the end, which
    raises the agreement with the teacher (results/learned_egos.md)."""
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
    action_weights: tuple[float, ...] | None = None
    """Cost-sensitive cloning: per action (speed up, keep, slow down; the env's order) the weight
    of a demonstration whose teacher label it is, in the fits' cross-entropy (a weighted mean).
    None: all 1. The clone's mistakes sit where the teacher's decision flips; going a step early
    there is a near miss, waiting a step costs half a second, so e.g. (1, 1, 2) moves its doubt
    towards slowing down."""
    tune_episodes: int = 100
    """Episodes of the tune split (``arena.splits``) on which the teacher and the clone are
    driven greedily after the fit; their outcomes go into the checkpoint's metadata. 0: none."""
    store_demonstrations: bool = True
    """Keep every labelled state with the checkpoint (``demonstrations.npz``), for a learner's
    cloning loss (``cloning.demonstrations``)."""
    env: EnvConfig = EnvConfig()
    learner: LearnerConfig = LearnerConfig()
    """The learner the clone is for: its ``ppo`` network, gamma and reward scale."""
    runtime: RuntimeConfig = RuntimeConfig()
    """``workers`` drive the episodes in that many processes (same demonstrations for any count);
    ``fit_threads`` for the fits."""

    def __post_init__(self) -> None:
        _require(self.episodes >= 1, "episodes", f"must be >= 1, got {self.episodes}")
        _require(self.epochs >= 1, "epochs", f"must be >= 1, got {self.epochs}")
        _require(self.batch_size >= 1, "batch_size", f"must be >= 1, got {self.batch_size}")
        _require(self.learning_rate > 0, "learning_rate", f"must be positive, got {self.learning_rate}")
        _require(self.learning_rate_end is None or 0 < self.learning_rate_end <= self.learning_rate,
                 "learning_rate_end", f"must be in (0, learning_rate], got {self.learning_rate_end}")
        _require(self.value_coef >= 0, "value_coef", f"must be >= 0, got {self.value_coef}")
        _require(self.dagger_rounds >= 0, "dagger_rounds", f"must be >= 0, got {self.dagger_rounds}")
        _require(self.dagger_episodes >= 1, "dagger_episodes", f"must be >= 1, got {self.dagger_episodes}")
        _require(self.dagger_epochs >= 1, "dagger_epochs", f"must be >= 1, got {self.dagger_epochs}")
        _require(self.tune_episodes >= 0, "tune_episodes", f"must be >= 0, got {self.tune_episodes}")
        check_action_weights(self.action_weights, "action_weights")
        require_teacher(self.teacher, "teacher")
        refuse_unsupported("learner", self.learner, {
            "algorithm": "the clone is a PPO actor-critic", "init": "a warm start starts from nothing",
            "cloning": "the cloning loss belongs to the learner that fine-tunes the clone"}, "egos.warm_start")
        refuse_unsupported("learner.ppo", self.learner.ppo, {
            "critic_warmup_steps": "a warm start makes no PPO updates"}, "egos.warm_start")
        refuse_unsupported("runtime", self.runtime, {
            "update_threads": "a warm start makes no PPO updates (its fits use fit_threads)",
            "ray_address": "a warm start's workers are local processes"}, "egos.warm_start")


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
    return [draw_training_seed(rng) for _ in range(episodes)]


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

    def __init__(self, count: int, env_config, teacher: str, *, seed: int, policy, gamma: float,
                 reward_scale: float) -> None:
        import multiprocessing

        self.gamma, self.reward_scale = gamma, reward_scale
        # The policy travels as its class and constructor arguments, its weights as numpy arrays
        # with each task (egos.workers).
        recipe = policy_recipe(policy)
        self.pool = multiprocessing.get_context("spawn").Pool(
            count, initializer=_start_worker, initargs=(env_config, teacher, seed, recipe))

    def __enter__(self) -> "EpisodeWorkers":
        return self

    def __exit__(self, *exc) -> None:
        self.pool.terminate()
        self.pool.join()

    def drive(self, seeds: list[int], *, progress=None, driver=None) -> Demonstrations:
        """The teacher's (``driver`` None) or a policy's (``driver``, of the class the workers were
        built with) greedy episodes on ``seeds``, each state labelled by the teacher."""
        chunks = [seeds[i:i + self.CHUNK_EPISODES] for i in range(0, len(seeds), self.CHUNK_EPISODES)]
        weights = None if driver is None else policy_weights(driver)
        tasks = [(chunk, weights, self.gamma, self.reward_scale) for chunk in chunks]
        joined = None
        for part, chunk in zip(self.pool.imap(_drive_chunk, tasks), chunks):  # in seed order
            joined = part if joined is None else joined + part
            if progress is not None:
                progress.update(len(chunk))
        return joined


_WORKER: dict[str, Any] = {}  # one worker process's env, teacher and policy (set once by _start_worker)


def _start_worker(env_config, teacher: str, seed: int, recipe) -> None:
    import arena
    from egos.policies import make_policy

    one_thread_per_worker()  # driving: tiny forward passes (egos.threads)
    env = arena.parallel_env(config=env_config)
    policy_class, constructor_parameters = recipe
    policy = policy_class(**constructor_parameters)
    policy.set_training_mode(False)
    _WORKER.update(env=env, teacher=make_policy(teacher, env, np.random.default_rng(seed)),
                   policy=policy)


def _drive_chunk(task) -> Demonstrations:
    seeds, weights, gamma, reward_scale = task
    driver = None
    if weights is not None:
        _WORKER["policy"].load_state_dict({k: th.from_numpy(v) for k, v in weights.items()})
        driver = greedy_driver(_WORKER["policy"])
    return drive_episodes(_WORKER["env"], _WORKER["teacher"], seeds, gamma=gamma, reward_scale=reward_scale,
                          driver=driver)


def outcome_rates(outcomes: dict, seeds: list[int], split: str) -> dict:
    """Drive-test outcome rates from outcome counts (every ego of every episode on ``seeds``)."""
    drives = sum(outcomes.values())
    return {"drives": drives, "split": split, "seeds": [seeds[0], seeds[-1]],
            **{f"{o}_rate": outcomes.get(o, 0) / drives for o in ("collision", "near_miss", "success", "timeout")}}


def fit_to_teacher(policy, env, teacher, config: WarmStartConfig, *, seed: int, gamma: float,
                   reward_scale: float = 1.0, tune_seeds: list[int] = (),
                   prior: Demonstrations | None = None) -> tuple[dict, Demonstrations]:
    """Clone ``teacher`` into the SB3 actor-critic ``policy`` on ``env`` per ``config``: teacher
    demonstrations, a fit, then ``dagger_rounds`` rounds of clone-driven, teacher-labelled episodes
    and a refit on everything. Episode seeds come from ``seed``'s own stream. Returns the summary:
    transitions, the teacher's outcomes, per DAgger round the clone's outcomes and its agreement
    with the teacher on the states it reached before the refit, and the last fit's losses and
    agreement, and ``clone_s``, the seconds until the clone was made. With ``tune_seeds`` the
    teacher and the final clone (both greedy) also drive those episodes, on the same workers,
    and ``tune`` holds their outcome rates. With ``config.runtime.workers`` above 1 the workers
    build their own teacher from ``config.teacher``, so ``teacher`` must be that one. ``prior``:
    labelled states from before (a refit's: the warm start's own), joined to the teacher's new
    ones before the first fit and kept with them; ``transitions`` counts both."""
    rng = np.random.default_rng([seed, 1])  # the episodes' seeds, drawn in order whoever drives them
    started = time.perf_counter()
    with contextlib.ExitStack() as stack:
        if config.runtime.workers > 1:
            workers = stack.enter_context(EpisodeWorkers(
                config.runtime.workers, env.config, config.teacher, seed=seed, policy=policy,
                gamma=gamma, reward_scale=reward_scale))

            def drive(seeds, progress, dagger=False):
                return workers.drive(seeds, progress=progress, driver=policy if dagger else None)
        else:
            def drive(seeds, progress, dagger=False):
                return drive_episodes(env, teacher, seeds, gamma=gamma, reward_scale=reward_scale, progress=progress,
                                      driver=greedy_driver(policy) if dagger else None)

        def collect(episodes, progress, dagger=False):
            return drive(episode_seeds(rng, episodes), progress, dagger)

        with tqdm(total=config.episodes, desc=f"demonstrations ({config.teacher})", unit="episode") as bar:
            demos = collect(config.episodes, bar)
        teacher_outcomes = demos.outcomes
        if prior is not None:
            demos = prior + demos
        stats = clone(policy, demos, config, seed=seed)
        rounds = []
        for round_index in range(config.dagger_rounds):
            with tqdm(total=config.dagger_episodes, desc=f"DAgger round {round_index + 1}", unit="episode") as bar:
                more = collect(config.dagger_episodes, bar, dagger=True)
            rounds.append({"clone_outcomes": more.outcomes, "agreement_before": agreement(policy, more)})
            demos = demos + more
            stats = clone(policy, demos, config, seed=seed + round_index + 1, epochs=config.dagger_epochs)
        clone_s = time.perf_counter() - started  # the clone is made; what follows only measures it
        tune = {}
        if tune_seeds:
            with tqdm(total=2 * len(tune_seeds), desc="teacher and clone on tune seeds", unit="episode") as bar:
                tune = {"teacher": outcome_rates(drive(list(tune_seeds), bar).outcomes, tune_seeds, "tune"),
                        "clone": outcome_rates(drive(list(tune_seeds), bar, dagger=True).outcomes, tune_seeds, "tune")}
    return ({"transitions": len(demos.actions), "teacher_outcomes": teacher_outcomes, "dagger": rounds, **stats,
             "clone_s": round(clone_s, 1), "tune": tune}, demos)


def clone(policy, demos: Demonstrations, config: WarmStartConfig, *, seed: int,
          epochs: int | None = None) -> dict[str, float]:
    """Fit an SB3 actor-critic ``policy`` to ``demos`` (on ``config.runtime.fit_threads`` threads);
    returns the last epoch's mean losses and the share of demonstrations on which the policy's
    most probable action is the teacher's."""
    with torch_threads(config.runtime.fit_threads):
        return _fit(policy, demos, config, seed=seed, epochs=epochs)


def _fit(policy, demos: Demonstrations, config: WarmStartConfig, *, seed: int, epochs: int | None) -> dict[str, float]:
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


def greedy_driver(policy) -> SimpleNamespace:
    """An object whose ``act`` drives an SB3 ``policy`` greedily (a DAgger round's clone)."""
    return SimpleNamespace(act=functools.partial(greedy_actions, policy))


def agreement(policy, demos: Demonstrations) -> float:
    """The share of ``demos`` on which the policy's most probable action is the teacher's."""
    with th.no_grad():
        greedy = policy.get_distribution(th.as_tensor(demos.observations)).distribution.probs.argmax(dim=1)
    return float((greedy == th.as_tensor(demos.actions)).float().mean())
