"""Train one shared ego policy (parameter sharing over every ego) with stable-baselines3.

    python -m egos.train [--config configs/ppo_default.json] [--sigma 0.3] [--algo ppo]
                         [--seed 0] [--budget 20000] [--scenario cross_priority] [--out runs]

Options come from a JSON config file (:class:`TrainConfig`, unknown keys are errors), each of the
flags above overriding its field. A run folder ``OUT/train-<time>/`` receives the resolved config
(``config.json``), TensorBoard logs (``tensorboard/``), checkpoints every ``checkpoint_every`` agent
steps and at the end (``checkpoints/step-<n>/``, safe format, see ``egos.checkpoint``) and
``checkpoints/latest.json`` naming the newest. A progress bar shows agent steps, rate and ETA.
``--algo ppo`` learns with ``egos.marl.SharedPPO``, ``--algo dqn`` with ``egos.marl.SharedDQN``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from tqdm import tqdm

import arena
from arena.config import ConfigError, EnvConfig, _require, config_from_dict, config_to_dict
from egos.checkpoint import save_checkpoint
from egos.extractors import EXTRACTORS, policy_kwargs
from egos.marl import SharedDQN, SharedPPO
from egos.policies import make_policy
from egos.pretrain import CloningTerm, Demonstrations, PretrainConfig, fit_to_teacher

ALGORITHMS = ("ppo", "dqn")


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    """stable-baselines3 PPO settings; n_steps is per ego (each ego's column of the buffer)."""

    n_steps: int = 512
    batch_size: int = 256
    n_epochs: int = 5
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    ent_coef: float = 0.01
    clip_range: float = 0.2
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
    """Agent steps at the start during which only the value function learns (the policy's head,
    and its encoder when not shared, are frozen): a warm-started policy is then not pushed
    around by advantages from a critic that has not yet seen its own returns."""
    update_threads: int = 1
    """Torch threads for PPO's updates (and the cloning term's steps) between rollouts; driving
    stays on one. With the 256-wide slot-set policies of the teacher-D configs, 2 make an
    update 1.55-1.6 times faster on this 2-core machine (benchmarks/README.md)."""
    reward_scale: float = 1.0
    """The learner sees rewards times this (episode returns are logged unscaled). Eq. 4's
    +-100 give value losses of ~1e3 whose gradients swamp the policy's under SB3's global
    gradient-norm clip; 0.01 brings them to ~0.1 (measured: approx_kl 0.001 -> 0.01)."""

    def __post_init__(self) -> None:
        _require(self.n_steps > 1, "ppo.n_steps", f"must be > 1, got {self.n_steps}")
        _require(self.extractor in EXTRACTORS, "ppo.extractor", f"must be one of {EXTRACTORS}, got {self.extractor!r}")
        _require(self.reward_scale > 0, "ppo.reward_scale", f"must be positive, got {self.reward_scale}")
        _require(self.critic_warmup_steps >= 0, "ppo.critic_warmup_steps", f"must be >= 0, got {self.critic_warmup_steps}")
        _require(self.batch_size > 1, "ppo.batch_size", f"must be > 1, got {self.batch_size}")
        _require(self.update_threads >= 1, "ppo.update_threads", f"must be >= 1, got {self.update_threads}")
        _require(0 < self.gamma <= 1, "ppo.gamma", f"must be in (0, 1], got {self.gamma}")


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
        _require(self.buffer_size > 0, "dqn.buffer_size", f"must be positive, got {self.buffer_size}")
        _require(self.train_freq > 0, "dqn.train_freq", f"must be positive, got {self.train_freq}")
        _require(0 <= self.exploration_final_eps <= 1, "dqn.exploration_final_eps", "must be in [0, 1]")


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    algorithm: str = "ppo"
    seed: int = 0
    """Seeds the policy's initialisation and the generator of episode seeds."""
    budget: int = 20_000
    """Agent steps (one per ego per decision) to learn from."""
    checkpoint_every: int = 5_000
    """Agent steps between checkpoints (there is always one at the end)."""
    env: EnvConfig = EnvConfig()
    ppo: PPOConfig = PPOConfig()
    dqn: DQNConfig = DQNConfig()
    pretrain: PretrainConfig = PretrainConfig()
    """Behaviour cloning of a teacher ego before PPO (``egos.pretrain``); off by default."""

    def __post_init__(self) -> None:
        _require(self.algorithm in ALGORITHMS, "algorithm", f"must be one of {ALGORITHMS}, got {self.algorithm!r}")
        _require(self.budget > 0, "budget", f"must be positive, got {self.budget}")
        _require(self.checkpoint_every > 0, "checkpoint_every", f"must be positive, got {self.checkpoint_every}")
        _require(self.pretrain.teacher is None or self.algorithm == "ppo", "pretrain.teacher",
                 "behaviour cloning warm-starts PPO's actor-critic; DQN has none")


def load_config(path: str | Path | None, overrides: dict) -> TrainConfig:
    """The config file (or the defaults) with ``overrides`` (field -> value, ``env.`` fields nested)."""
    data = json.loads(Path(path).read_text()) if path else {}
    for key, value in overrides.items():
        if value is None:
            continue
        section, _, field = key.rpartition(".")
        target = data.setdefault(section, {}) if section else data
        target[field] = value
    return config_from_dict(TrainConfig, data)


class TrainingProgress(BaseCallback):
    """A progress bar (agent steps, rate, ETA) and checkpoints every ``every`` agent steps."""

    def __init__(self, total: int, every: int, save) -> None:
        super().__init__()
        self.bar = tqdm(total=total, desc="training", unit="step")
        self.every, self.save = every, save
        self.next_save = every

    def _on_step(self) -> bool:
        self.bar.update(self.model.num_timesteps - self.bar.n)
        if self.model.num_timesteps >= self.next_save:
            self.save(self.model.num_timesteps)
            self.next_save += self.every
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


class CriticWarmup(BaseCallback):
    """Freezes the actor's own weights (action head, policy MLP, and its encoder when the value
    function has one of its own) until ``steps`` agent steps have passed; PPO's updates then
    fit only the critic. Adam skips parameters without gradients, so nothing else changes."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps
        self.frozen: list[th.nn.Parameter] = []

    def _on_training_start(self) -> None:
        policy = self.model.policy
        modules = [policy.mlp_extractor.policy_net, policy.action_net]
        if not policy.share_features_extractor:
            modules.append(policy.pi_features_extractor)
        self.frozen = [q for module in modules for q in module.parameters() if q.requires_grad]
        for q in self.frozen:
            q.requires_grad_(False)

    def _on_step(self) -> bool:
        # thawed on the first step after the warm-up, so the update on a rollout that ends
        # exactly at ``steps`` is still the critic's alone
        if self.frozen and self.model.num_timesteps > self.steps:
            for q in self.frozen:
                q.requires_grad_(True)
            self.frozen = []
        return True


def make_model(config: TrainConfig, env, tensorboard: Path):
    """The shared-policy learner for ``config.algorithm``."""
    common = {"seed": config.seed, "episode_seed": config.seed, "tensorboard_log": str(tensorboard), "verbose": 0}
    if config.algorithm == "ppo":
        p = config.ppo
        if p.extractor == "slot_set" and "present" not in config.env.observation.extra_fields:
            raise ConfigError('ppo.extractor: "slot_set" needs "present" in env.observation.extra_fields')
        return SharedPPO(env, n_steps=p.n_steps, batch_size=p.batch_size, n_epochs=p.n_epochs,
                         learning_rate=p.learning_rate, gamma=p.gamma, gae_lambda=p.gae_lambda, ent_coef=p.ent_coef,
                         clip_range=p.clip_range, reward_scale=p.reward_scale, update_threads=p.update_threads,
                         policy_kwargs=policy_kwargs(p.net_arch, p.extractor, env.layout.describe(), p.extractor_hidden,
                                                     p.share_features_extractor),
                         **common)
    d = config.dqn
    return SharedDQN(env, learning_rate=d.learning_rate, buffer_size=d.buffer_size, learning_starts=d.learning_starts,
                     batch_size=d.batch_size, train_freq=d.train_freq, gradient_steps=d.gradient_steps,
                     target_update_interval=d.target_update_interval, exploration_fraction=d.exploration_fraction,
                     exploration_final_eps=d.exploration_final_eps, gamma=d.gamma,
                     policy_kwargs={"net_arch": list(d.net_arch)}, **common)


def make_teacher(config: TrainConfig, env):
    """The warm start's teacher ego (``config.pretrain.teacher``) for ``env``."""
    p = config.pretrain
    try:
        return make_policy(p.teacher, env, np.random.default_rng(config.seed), p.teacher_params)
    except ValueError as exc:
        raise ConfigError(f"pretrain.teacher: {exc}") from None


def warm_start(model, env, config: TrainConfig, run_dir: Path, teacher) -> Demonstrations:
    """Clone ``teacher`` (``config.pretrain``'s) into the model's policy (``egos.pretrain``);
    writes the summary (``pretrain.json``: teacher outcomes, losses, agreement, seconds) and
    returns the demonstrations it fitted."""
    p = config.pretrain
    start = time.time()
    stats, demos = fit_to_teacher(model.policy, env, teacher, p, seed=config.seed, gamma=config.ppo.gamma,
                                  reward_scale=config.ppo.reward_scale)
    summary = {"teacher": p.teacher, "teacher_params": dict(p.teacher_params), "episodes": p.episodes,
               **stats, "seconds": round(time.time() - start, 1)}
    (run_dir / "pretrain.json").write_text(json.dumps(summary, indent=2))
    value = f", value loss {stats['value_loss']:.4f}" if "value_loss" in stats else ""
    print(f"behaviour cloning of {p.teacher}: {stats['transitions']} transitions, agreement "
          f"{stats['agreement']:.3f}{value} ({summary['seconds']} s)")
    return demos


def train(config: TrainConfig, out: str | Path = "runs", *, run_dir: str | Path | None = None) -> Path:
    """Train per ``config`` into ``run_dir`` (default: a new ``OUT/train-<time>-seed<n>``); returns it."""
    run_dir = Path(run_dir) if run_dir is not None else Path(out) / f"train-{time.strftime('%Y%m%d-%H%M%S')}-seed{config.seed}"
    checkpoints = run_dir / "checkpoints"
    checkpoints.mkdir(parents=True, exist_ok=True)
    resolved = config_to_dict(config)
    (run_dir / "config.json").write_text(json.dumps(resolved, indent=2))
    # Driving: one torch thread is faster than two here (measured 1203 against 962 agent
    # steps/s with SharedPPO's small default MLP on 2 cores). The warm start's fits and, with
    # ppo.update_threads, PPO's updates raise it for their large batches (egos.threads).
    th.set_num_threads(1)
    started = time.time()
    env = arena.parallel_env(config=config.env)
    try:
        model = make_model(config, env, run_dir / "tensorboard")

        def save(steps: int) -> None:
            # wall_s: seconds since this run started, warm start included (for budgets in minutes)
            path = save_checkpoint(model.policy, checkpoints / f"step-{steps:09d}", algorithm=config.algorithm,
                                   observation_layout=env.layout.describe(), config=resolved,
                                   extra={"agent_steps": steps, "name": f"{run_dir.name}/step-{steps}",
                                          "wall_s": round(time.time() - started, 1)})
            tmp = checkpoints / ".latest.json.tmp"
            tmp.write_text(json.dumps({"checkpoint": path.name, "agent_steps": steps}))
            os.replace(tmp, checkpoints / "latest.json")

        demos = teacher = None
        if config.pretrain.teacher is not None:
            teacher = make_teacher(config, env)
            demos = warm_start(model, env, config, run_dir, teacher)
            save(0)  # the cloned policy before PPO touches it

        callbacks = [TrainingProgress(config.budget, config.checkpoint_every, save)]  # its clock starts here
        p = config.pretrain
        if demos is not None and p.cloning_term_steps:
            callbacks.append(CloningTerm(demos, p.cloning_term_steps, p.cloning_term_batch, seed=config.seed,
                                         teacher=teacher if p.cloning_term_relabel else None,
                                         action_weights=p.action_weights))
        if config.algorithm == "ppo" and config.ppo.critic_warmup_steps > 0:
            callbacks.append(CriticWarmup(config.ppo.critic_warmup_steps))
        model.learn(total_timesteps=config.budget, callback=CallbackList(callbacks), tb_log_name=config.algorithm)
        save(model.num_timesteps)
    finally:
        env.close()
    print(f"run folder: {run_dir.resolve()}")
    print(f"latest checkpoint: {(checkpoints / json.loads((checkpoints / 'latest.json').read_text())['checkpoint']).resolve()}")
    return run_dir


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", help="JSON file of TrainConfig fields")
    parser.add_argument("--algo", choices=ALGORITHMS)
    parser.add_argument("--sigma", type=float)
    parser.add_argument("--seed", type=int)
    parser.add_argument("--budget", type=int, help="agent steps")
    parser.add_argument("--scenario")
    parser.add_argument("--out", default="runs")
    args = parser.parse_args(argv)
    config = load_config(args.config, {"algorithm": args.algo, "seed": args.seed, "budget": args.budget,
                                       "env.sigma": args.sigma, "env.scenario": args.scenario})
    return train(config, args.out)


if __name__ == "__main__":
    main()
