"""One shared policy for every ego of a PettingZoo ParallelEnv, learned with stable-baselines3 (PPO, DQN).

stable-baselines3 learns from a VecEnv with a fixed number of environments that all step
together and reset on their own. A multi-ego episode does not fit that: an ego that crashes or
crosses early is done while the others drive on, and there is no new episode for it until all
are done. The common workarounds (SuperSuit's "black death": zero observations and rewards for
finished agents) feed the learner transitions that never happened.

:class:`SharedPPO` instead gives each ego its own column of the rollout buffer and collects
columns asynchronously: every live ego acts through the one shared policy (parameter sharing,
the paper's cooperative MARL) in a single batched forward pass, and each transition is appended
to its ego's column only, with that ego's own observation, reward and done. A finished ego's
column simply waits for the next episode; the rollout ends when every column holds ``n_steps``
real transitions (transitions beyond that are used to drive, not to learn). Columns then enter
the buffer as SB3's "environments", so GAE and logging are SB3's own; the PPO update is SB3's
written out with a critic warm-up phase and an auxiliary cloning loss (:meth:`SharedPPO.train`).
Training episodes draw their seeds from the train split (``arena.splits``).
Truncated drives are bootstrapped with the value of their last observation, as SB3 does.
"""
from __future__ import annotations

import contextlib
from typing import Callable

import gymnasium
import numpy as np
import torch as th
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from arena.splits import draw_training_seed
from egos.inference import Sampler
from egos.threads import numpy_blas, torch_threads


class SpacesOnlyVecEnv(VecEnv):
    """A VecEnv that only carries spaces and a slot count: SB3 builds its policy and buffer from
    it, while :class:`SharedPPO` steps the real ParallelEnv itself."""

    def __init__(self, n_slots: int, observation_space: gymnasium.Space, action_space: gymnasium.Space) -> None:
        super().__init__(n_slots, observation_space, action_space)

    def reset(self):
        return np.zeros((self.num_envs, *self.observation_space.shape), dtype=self.observation_space.dtype)

    def step_async(self, actions):
        raise RuntimeError("SpacesOnlyVecEnv is not stepped: SharedPPO drives the ParallelEnv")

    def step_wait(self):
        raise RuntimeError("SpacesOnlyVecEnv is not stepped: SharedPPO drives the ParallelEnv")

    def close(self):
        pass

    def get_attr(self, attr_name, indices=None):
        return [None] * self.num_envs

    def set_attr(self, attr_name, value, indices=None):
        pass

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


def shared_spaces(parallel_env) -> tuple[gymnasium.Space, gymnasium.Space]:
    """The one observation and action space every agent of ``parallel_env`` shares."""
    agents = list(parallel_env.possible_agents)
    observation_space, action_space = parallel_env.observation_space(agents[0]), parallel_env.action_space(agents[0])
    if any(parallel_env.observation_space(a) != observation_space or parallel_env.action_space(a) != action_space
           for a in agents):
        raise ValueError("shared policy: every agent must have the same observation and action space")
    return observation_space, action_space


class EpisodeDriver:
    """Drives the ParallelEnv's episodes for a shared-policy learner: seeds each reset from its own
    generator and keeps each ego's return and length for SB3's episode log (``ep_info_buffer``)."""

    def _init_episodes(self, parallel_env, episode_seed: int) -> None:
        self.parallel_env = parallel_env
        self._episode_rng = np.random.default_rng(episode_seed)
        self._observations: dict | None = None
        self._returns: dict[str, float] = {}
        self._lengths: dict[str, int] = {}

    def _new_episode(self) -> None:
        self._observations, _ = self.parallel_env.reset(seed=draw_training_seed(self._episode_rng))
        self._returns = {a: 0.0 for a in self._observations}
        self._lengths = {a: 0 for a in self._observations}

    def _count(self, agent: str, reward: float, done: bool, info: dict) -> None:
        """Add one transition to the agent's episode; log the episode when it is done."""
        self._returns[agent] += reward
        self._lengths[agent] += 1
        if done:
            self.ep_info_buffer.extend([{"r": self._returns[agent], "l": self._lengths[agent],
                                         "outcome": info.get("outcome")}])


class ColumnCollector(EpisodeDriver):
    """Drives a ParallelEnv's episodes with a shared actor-critic policy and gathers, per agent,
    a column of real transitions (see the module docstring). Episode state carries over from one
    call of :meth:`collect` to the next, so a fragment may end mid-episode and the next one goes
    on from there. It runs wherever its env is: inside :class:`SharedPPO`, or in a rollout worker
    process that was sent the policy's weights (``league.rollouts``)."""

    def __init__(self, parallel_env, episode_seed: int) -> None:
        self._init_episodes(parallel_env, episode_seed)
        self.slots = {agent: k for k, agent in enumerate(parallel_env.possible_agents)}
        self._starts: dict[str, bool] = {}
        self.ep_info_buffer: list[dict] = []
        # numpy's BLAS, found once: finding it scans the process's libraries (about 2 ms), limiting
        # the kept selection around each collect costs about 8 µs (2026-12-24's host)
        self._numpy_blas = numpy_blas()

    def _new_episode(self) -> None:
        super()._new_episode()
        self._starts = {a: True for a in self._observations}

    def collect(self, policy, n_steps: int, gamma: float, device, *, on_transition: Callable | None = None,
                on_step: Callable[[int], bool] | None = None, reward_scale: float = 1.0):
        """Fill every column with ``n_steps`` transitions, rewards times ``reward_scale``.

        Returns (columns, tails) or None if ``on_step`` (called with the transitions recorded at
        each env step) asked to stop: a column is a list of (observation, action, reward, episode
        start, value, log prob), a tail the (next observation, done) after its last transition.
        The values come from one batched critic pass per column after the drive (they do not
        steer it).
        """
        columns: list[list[tuple]] = [[] for _ in self.slots]
        tails: list[tuple | None] = [None] * len(self.slots)
        penv = self.parallel_env
        sample = Sampler(policy)  # the weights stay fixed during a rollout
        while min(len(c) for c in columns) < n_steps:
            if self._observations is None or not penv.agents:
                self._new_episode()
            live = list(penv.agents)
            batch = np.stack([self._observations[a] for a in live])
            actions, log_probs = sample.act(batch)
            new_obs, rewards, terminations, truncations, infos = penv.step(
                {a: int(actions[i]) for i, a in enumerate(live)})
            recorded = 0
            for i, agent in enumerate(live):
                k = self.slots[agent]
                done = bool(terminations[agent] or truncations[agent])
                reward = float(rewards[agent])
                self._count(agent, reward, done, infos[agent])
                learn_reward = reward * reward_scale
                if truncations[agent] and not terminations[agent]:  # a time limit: bootstrap (SB3 #633)
                    with th.no_grad():
                        tail_value = policy.predict_values(obs_as_tensor(new_obs[agent][None], device))
                    learn_reward += gamma * float(tail_value[0, 0])
                if len(columns[k]) < n_steps:
                    columns[k].append((batch[i], actions[i], learn_reward, self._starts[agent], log_probs[i]))
                    recorded += 1
                    if on_transition is not None:
                        on_transition(agent, batch[i], int(actions[i]), reward, done)
                    if len(columns[k]) == n_steps:
                        tails[k] = (new_obs[agent], done)
                self._starts[agent] = False
            self._observations = new_obs
            if on_step is not None and not on_step(recorded):
                return None
        # The critic's values, one batched pass per column, on one BLAS thread: OpenBLAS splits a
        # product of a few hundred rows between its threads and then rounds some values otherwise,
        # so a rollout worker (one thread, egos.threads.one_thread_per_worker) and the learner's own
        # process would store other values for the same drive. numpy's BLAS alone (see numpy_blas).
        with self._numpy_blas.limit(limits=1):
            for k, column in enumerate(columns):
                values = sample.values(np.stack([t[0] for t in column]))
                columns[k] = [(o, a, r, s, v, lp) for (o, a, r, s, lp), v in zip(column, values)]
        return columns, tails


def fill_rollout_buffer(rollout_buffer: RolloutBuffer, policy, columns: list[list[tuple]], tails: list[tuple],
                        device) -> None:
    """Columns (as :meth:`ColumnCollector.collect` returns them) into SB3's buffer, then GAE.

    Each field goes in with one assignment over all positions and columns, where SB3's ``add``
    takes one position at a time (2,048 calls of six conversions for a rollout of 1,024 steps of
    two agents, 3 % of the cloning learner's time on 2026-12-24's host): the same arrays, value
    for value (values and log-probabilities arrive as floats and are stored as float32 either way).
    """
    n = len(columns[0])
    start, stop = rollout_buffer.pos, rollout_buffer.pos + n
    if any(len(column) != n for column in columns) or stop > rollout_buffer.buffer_size:
        raise ValueError(f"fill_rollout_buffer: columns of {sorted({len(c) for c in columns})} transitions do not fit "
                         f"the buffer's {rollout_buffer.buffer_size - start} free positions")

    def field(index: int, dtype) -> np.ndarray:  # (positions, columns, ...)
        return np.array([[column[pos][index] for column in columns] for pos in range(n)], dtype=dtype)

    rollout_buffer.observations[start:stop] = np.stack([np.stack([t[0] for t in column]) for column in columns], axis=1)
    rollout_buffer.actions[start:stop] = field(1, rollout_buffer.actions.dtype).reshape(n, len(columns), -1)
    rollout_buffer.rewards[start:stop] = field(2, np.float32)
    rollout_buffer.episode_starts[start:stop] = field(3, np.float32)
    rollout_buffer.values[start:stop] = field(4, np.float32)
    rollout_buffer.log_probs[start:stop] = field(5, np.float32)
    rollout_buffer.pos = stop
    rollout_buffer.full = stop == rollout_buffer.buffer_size
    with th.no_grad():
        last_values = policy.predict_values(obs_as_tensor(np.stack([t[0] for t in tails]), device))
    rollout_buffer.compute_returns_and_advantage(last_values=last_values, dones=np.array([t[1] for t in tails]))


def silence_without_tensorboard(model) -> None:
    """A model without ``tensorboard_log`` logs nowhere: SB3's default logger would otherwise make
    an empty ``SB3-<time>`` folder in the system temp folder on every learn() call."""
    if model.tensorboard_log is None:
        model.set_logger(Logger(folder=None, output_formats=[]))


class SharedPPO(PPO):
    """PPO over every agent of ``parallel_env`` with one shared policy (see the module docstring).

    Args:
        parallel_env: the PettingZoo ParallelEnv; its agents share one observation and action space.
        episode_seed: seeds the generator that draws each episode's reset seed.
        on_transition: called with (agent, observation, action, reward, done) for every transition
            that enters the buffer (for tests and diagnostics).
        n_slots: buffer columns (default: one per agent; a subclass that collects elsewhere may have more).
        reward_scale: the buffer holds rewards times this (the episode log keeps them unscaled).
        update_threads: torch threads for the work between rollouts (the callbacks' rollout-end
            work and PPO's update: large batches); None leaves the count alone. Driving stays
            on the process's count.
        critic_warmup_steps: the learner's first phase: while its agent steps (``steps_before``
            plus this run's) are at most this, an update optimises the value loss alone.
        steps_before: agent steps the learner made before this run (a league's later phases).
        workers: 0 drives in this process; N drives each rollout in N processes
            (``egos.workers.RolloutWorkers``, started at the first rollout), each filling its own
            columns with ``n_steps / N`` transitions per agent, so a rollout is as large as in
            one process. ``n_steps`` must be a multiple of N.
        **ppo_kwargs: stable-baselines3 PPO arguments (``n_steps`` is per agent).

    ``cloning`` (set by ``egos.learner.make_learner``): an auxiliary cloning loss
    (``egos.learner.CloningLoss``) added to every minibatch's loss, at its scheduled weight,
    outside the critic warm-up. The update (:meth:`train`) is SB3's PPO update written out
    here with those two additions, so the whole loss is readable in one place.
    """

    def __init__(self, parallel_env, *, episode_seed: int = 0, on_transition: Callable | None = None,
                 policy: str = "MlpPolicy", n_slots: int | None = None, reward_scale: float = 1.0,
                 update_threads: int | None = None, critic_warmup_steps: int = 0, steps_before: int = 0,
                 workers: int = 0, **ppo_kwargs) -> None:
        agents = list(parallel_env.possible_agents)
        observation_space, action_space = shared_spaces(parallel_env)
        if workers:
            n_steps = int(ppo_kwargs.get("n_steps", 2048))
            if n_steps % workers:
                raise ValueError(f"n_steps ({n_steps}) must be a multiple of the rollout workers ({workers}): "
                                 "each drives an equal share of every agent's transitions")
            if on_transition is not None:
                raise ValueError("on_transition sees transitions in this process; rollout workers drive elsewhere")
            ppo_kwargs["n_steps"], n_slots = n_steps // workers, workers * len(agents)
        super().__init__(policy, SpacesOnlyVecEnv(n_slots or len(agents), observation_space, action_space),
                         **ppo_kwargs)
        silence_without_tensorboard(self)
        self.parallel_env = parallel_env
        self.collector = ColumnCollector(parallel_env, episode_seed)
        self.collector.ep_info_buffer = self.ep_info_buffer
        self.on_transition = on_transition
        self.reward_scale = reward_scale
        self.update_threads = update_threads
        self.critic_warmup_steps = critic_warmup_steps
        self.steps_before = steps_before
        self.cloning = None
        self.workers = workers
        self._rollout_workers = None

    def close_workers(self) -> None:
        """Stop the rollout worker processes, if any were started (they start again when needed)."""
        if self._rollout_workers is not None:
            self._rollout_workers.close()
            self._rollout_workers = None

    def _between_rollouts(self):
        return torch_threads(self.update_threads) if self.update_threads else contextlib.nullcontext()

    @property
    def learner_steps(self) -> int:
        """Agent steps of this learner's life: before this run and in it."""
        return self.steps_before + self.num_timesteps

    def in_critic_warmup(self) -> bool:
        """True while the update is the critic's alone (an update on a rollout that ends exactly
        at ``critic_warmup_steps`` still is)."""
        return self.learner_steps <= self.critic_warmup_steps

    def train(self) -> None:
        with self._between_rollouts():
            self._update()

    def _update(self) -> None:
        """One PPO update on the rollout buffer (SB3's, see the class docstring)."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)
        clip_range_vf = None if self.clip_range_vf is None else self.clip_range_vf(self._current_progress_remaining)
        critic_only = self.in_critic_warmup()
        cloning_weight = 0.0
        if self.cloning is not None:  # before get() shuffles the buffer; the workers' labels if they made them
            labels = self._rollout_workers.labels if self._rollout_workers is not None else None
            self.cloning.add_rollout(self.rollout_buffer.observations, labels=labels)
            cloning_weight = 0.0 if critic_only else self.cloning.weight_at(self.learner_steps)
        logs: dict[str, list[float]] = {k: [] for k in ("entropy_loss", "policy_gradient_loss", "value_loss",
                                                        "approx_kl", "clip_fraction", "cloning_loss")}
        continue_training = True
        for epoch in range(self.n_epochs):
            for data in self.rollout_buffer.get(self.batch_size):
                actions = data.actions.long().flatten()
                values, log_prob, entropy = self.policy.evaluate_actions(data.observations, actions)
                values = values.flatten()
                advantages = data.advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                ratio = th.exp(log_prob - data.old_log_prob)
                policy_loss = -th.min(advantages * ratio,
                                      advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)).mean()
                values_pred = values if clip_range_vf is None else data.old_values + th.clamp(
                    values - data.old_values, -clip_range_vf, clip_range_vf)
                value_loss = th.nn.functional.mse_loss(data.returns, values_pred)
                entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
                if critic_only:  # the warm-up phase: the actor's own weights get no gradient
                    loss = self.vf_coef * value_loss
                else:
                    loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                if cloning_weight > 0:
                    cloning_loss = self.cloning.loss(self.policy)
                    loss = loss + cloning_weight * cloning_loss
                    logs["cloning_loss"].append(cloning_loss.item())
                with th.no_grad():
                    log_ratio = log_prob - data.old_log_prob
                    approx_kl = float(th.mean((th.exp(log_ratio) - 1) - log_ratio))
                logs["policy_gradient_loss"].append(policy_loss.item())
                logs["value_loss"].append(value_loss.item())
                logs["entropy_loss"].append(entropy_loss.item())
                logs["approx_kl"].append(approx_kl)
                logs["clip_fraction"].append(float(th.mean((th.abs(ratio - 1) > clip_range).float())))
                if self.target_kl is not None and approx_kl > 1.5 * self.target_kl:
                    continue_training = False
                    break
                self.policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
            self._n_updates += 1
            if not continue_training:
                break
        for key, values in logs.items():
            if values:
                self.logger.record(f"train/{key}", float(np.mean(values)))
        self.logger.record("train/explained_variance", float(explained_variance(
            self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())))
        self.logger.record("train/critic_warmup", int(critic_only))
        if self.cloning is not None:
            self.logger.record("train/cloning_weight", cloning_weight)
            self.logger.record("train/cloning_states", self.cloning.labelled)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)

    def collect_rollouts(self, env, callback: BaseCallback, rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()

        def on_step(recorded: int) -> bool:
            self.num_timesteps += recorded
            callback.update_locals(locals())
            return callback.on_step()

        if self.workers:
            return self._collect_on_workers(callback, rollout_buffer, n_rollout_steps)
        self.collector.ep_info_buffer = self.ep_info_buffer  # SB3 creates the buffer in learn()
        collected = self.collector.collect(self.policy, n_rollout_steps, self.gamma, self.device,
                                           on_transition=self.on_transition, on_step=on_step,
                                           reward_scale=self.reward_scale)
        if collected is None:
            return False
        fill_rollout_buffer(rollout_buffer, self.policy, *collected, self.device)
        callback.update_locals(locals())
        with self._between_rollouts():
            callback.on_rollout_end()
        return True

    def _collect_on_workers(self, callback: BaseCallback, rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        """One rollout from the worker processes: each drives its columns with the current weights."""
        from egos.workers import RolloutWorkers

        if self._rollout_workers is None:
            teacher = self.cloning.config.teacher if self.cloning is not None else None
            self._rollout_workers = RolloutWorkers(self.workers, self.parallel_env.config, self.policy, seed=self.seed,
                                                   teacher=teacher)
        fragments = self._rollout_workers.collect(self.policy, n_rollout_steps, self.gamma, self.reward_scale)
        return self.take_fragments(fragments, callback, rollout_buffer)

    def take_fragments(self, fragments, callback: BaseCallback, rollout_buffer: RolloutBuffer) -> bool:
        """A rollout driven elsewhere (this learner's worker processes, the league's Ray actors):
        ``fragments``, each (columns, tails, finished episodes' infos), joined in order into the
        buffer. The callback sees the rollout's steps at once, after the drive."""
        columns, tails = [], []
        for fragment_columns, fragment_tails, infos in fragments:
            columns += fragment_columns
            tails += fragment_tails
            self.ep_info_buffer.extend(infos)
        self.num_timesteps += sum(len(c) for c in columns)
        callback.update_locals(locals())
        if not callback.on_step():
            return False
        fill_rollout_buffer(rollout_buffer, self.policy, columns, tails, self.device)
        with self._between_rollouts():
            callback.on_rollout_end()
        return True


class SharedDQN(EpisodeDriver, DQN):
    """DQN over every ego of ``parallel_env`` with one shared Q-network.

    Off-policy learning needs no columns: every live ego acts (epsilon-greedy, each ego its own
    coin, in one batched forward pass) and each of its real transitions enters the replay buffer
    on its own (a one-slot buffer), with its own observation, next observation, reward and done;
    a drive cut by the time limit is stored as a timeout, so SB3 bootstraps it. Exploration and
    target updates advance per agent transition.
    """

    def __init__(self, parallel_env, *, episode_seed: int = 0, policy: str = "MlpPolicy", **dqn_kwargs) -> None:
        observation_space, action_space = shared_spaces(parallel_env)
        super().__init__(policy, SpacesOnlyVecEnv(1, observation_space, action_space), **dqn_kwargs)
        silence_without_tensorboard(self)
        self._init_episodes(parallel_env, episode_seed)
        self._explore_rng = np.random.default_rng(episode_seed + 1)

    def collect_rollouts(self, env, callback, train_freq, replay_buffer, action_noise=None, learning_starts=0,
                         log_interval=None):
        from stable_baselines3.common.type_aliases import RolloutReturn

        self.policy.set_training_mode(False)
        callback.on_rollout_start()
        penv = self.parallel_env
        collected, episodes = 0, 0
        while collected < train_freq.frequency:
            if self._observations is None or not penv.agents:
                self._new_episode()
            live = list(penv.agents)
            batch = np.stack([self._observations[a] for a in live])
            greedy, _ = self.policy.predict(batch, deterministic=True)
            explore = self._explore_rng.random(len(live)) < (1.0 if self.num_timesteps < learning_starts
                                                              else self.exploration_rate)
            actions = np.where(explore, self._explore_rng.integers(0, self.action_space.n, len(live)), greedy)
            new_obs, rewards, terminations, truncations, infos = penv.step(
                {a: int(actions[i]) for i, a in enumerate(live)})
            for i, agent in enumerate(live):
                done = bool(terminations[agent] or truncations[agent])
                timeout = bool(truncations[agent] and not terminations[agent])
                replay_buffer.add(batch[i][None], new_obs[agent][None], np.array([[actions[i]]]),
                                  np.array([rewards[agent]], dtype=np.float32), np.array([done]),
                                  [{"TimeLimit.truncated": timeout}])
                self._count(agent, float(rewards[agent]), done, infos[agent])
                episodes += done
                self.num_timesteps += 1
                collected += 1
                self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
                self._on_step()
            self._observations = new_obs
            callback.update_locals(locals())
            if not callback.on_step():
                return RolloutReturn(collected, episodes, continue_training=False)
        callback.on_rollout_end()
        return RolloutReturn(collected, episodes, continue_training=True)
