"""Train one shared ego policy (parameter sharing over every ego) with stable-baselines3.

    python -m egos.train [--config configs/train_scratch.json] [--sigma 0.3] [--algo ppo|dqn]
                         [--init CHECKPOINT] [--seed 0] [--budget 20000] [--scenario cross_priority]
                         [--out runs | --run-dir DIR]

Options come from a JSON config file (:class:`TrainConfig`, unknown keys are errors), each of the
flags above overriding its field. A run folder ``OUT/train-<time>/`` receives the resolved config
(``config.json``), TensorBoard logs (``tensorboard/``), checkpoints every ``checkpoint_every`` agent
steps and at the end (``checkpoints/step-<n>/``, safe format, see ``egos.checkpoint``) and
``checkpoints/latest.json`` naming the newest. A progress bar shows agent steps, rate and ETA.
The learner is built from the config's ``learner`` section by ``egos.learner.make_learner``,
the same factory the league's phases use: ``--algo ppo`` learns with ``egos.marl.SharedPPO``,
``--algo dqn`` with ``egos.marl.SharedDQN``; ``--init`` starts from a checkpoint (e.g. the clone
that ``python -m egos.warm_start`` makes), which is saved as ``step-000000000`` before learning.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

import arena
from arena.config import ConfigError, EnvConfig, _require, config_drift, config_to_dict, load_config_file
from egos.checkpoint import save_checkpoint
from egos.learner import ALGORITHMS, LearnerConfig, RuntimeConfig, make_learner, refuse_unsupported
from egos.policies import make_policy
from egos.threads import torch_threads


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    seed: int = 0
    """Seeds the policy's initialisation and the generator of episode seeds (train split)."""
    budget: int = 20_000
    """Agent steps (one per ego per decision) to learn from."""
    checkpoint_every: int = 5_000
    """Agent steps between checkpoints (there is always one at the end)."""
    wall_budget_s: float | None = None
    """Stop learning once this many seconds [s] have passed since the run started, even if the
    ``budget`` is not spent (for "the best ego in 30 minutes"); the last checkpoint is then saved
    at the step it stopped on. Unlike ``budget`` it depends on the machine's speed."""
    env: EnvConfig = EnvConfig()
    learner: LearnerConfig = LearnerConfig()
    """The learner (``egos.learner``): the same section means the same learner in the league."""
    runtime: RuntimeConfig = RuntimeConfig()
    """Speed only: ``update_threads``, and ``workers``: PPO's rollouts driven in that many processes
    (``egos.workers``; 0: in this process)."""

    def __post_init__(self) -> None:
        _require(self.budget > 0, "budget", f"must be positive, got {self.budget}")
        _require(self.checkpoint_every > 0, "checkpoint_every", f"must be positive, got {self.checkpoint_every}")
        _require(self.wall_budget_s is None or self.wall_budget_s > 0, "wall_budget_s",
                 f"must be positive seconds or null, got {self.wall_budget_s}")
        refuse_unsupported("runtime", self.runtime, {
            "ray_address": "its rollout workers are local processes (egos.workers)", "fit_threads": "it makes no warm-start fits (egos.warm_start)"},
            "egos.train")


def load_config(path: str | Path | None, overrides: dict) -> TrainConfig:
    """The config file (or the defaults) with ``overrides`` (``arena.config.load_config_file``)."""
    return load_config_file(TrainConfig, path, overrides)


class TrainingProgress(BaseCallback):
    """A progress bar (agent steps, rate, ETA), checkpoints every ``every`` agent steps, and a stop
    at ``deadline`` (``time.time()`` seconds, or None for none)."""

    def __init__(self, total: int, every: int, save, deadline: float | None = None) -> None:
        super().__init__()
        self.bar = tqdm(total=total, desc="training", unit="step")
        self.every, self.save, self.deadline = every, save, deadline
        self.next_save = every

    def _on_step(self) -> bool:
        self.bar.update(self.model.num_timesteps - self.bar.n)
        if self.model.num_timesteps >= self.next_save:
            self.save(self.model.num_timesteps)
            self.next_save += self.every
        return self.deadline is None or time.time() < self.deadline

    def _on_training_end(self) -> None:
        self.bar.close()


def make_teacher(spec: str, env):
    """The cloning loss's teacher (``learner.cloning.teacher``) for ``env``."""
    try:
        return make_policy(spec, env, np.random.default_rng(0))
    except ValueError as exc:
        raise ConfigError(f"learner.cloning.teacher: {exc}") from None


def start_run(kind: str, config, out: str | Path, run_dir: str | Path | None) -> tuple[Path, dict]:
    """The run folder (``run_dir``, or a new ``OUT/<kind>-<time>-seed<n>``) with the resolved
    config written into it as ``config.json``; returns the folder and that config. A folder that
    already holds another config's run (its ``config.json`` differs outside ``runtime``) is refused,
    a ConfigError naming the fields, before anything is written; the same config runs again there
    (a killed run is made again from its start)."""
    run_dir = Path(run_dir) if run_dir is not None else \
        Path(out) / f"{kind}-{time.strftime('%Y%m%d-%H%M%S')}-seed{config.seed}"
    if (run_dir / "config.json").is_file():  # a folder holds one config's run: its checkpoints are that config's
        drift = config_drift(json.loads((run_dir / "config.json").read_text()), config, resources=("runtime.",))
        _require(not drift, ", ".join(field for field, *_ in drift),
                 f"differs from the config that made {run_dir} ({run_dir / 'config.json'}); its checkpoints "
                 "would mix two configs' runs, so give another run folder")
    run_dir.mkdir(parents=True, exist_ok=True)
    resolved = config_to_dict(config)
    (run_dir / "config.json").write_text(json.dumps(resolved, indent=2))
    return run_dir, resolved


def train(config: TrainConfig, out: str | Path = "runs", *, run_dir: str | Path | None = None) -> Path:
    """Train per ``config`` into ``run_dir`` (default: a new ``OUT/train-<time>-seed<n>``); returns it."""
    run_dir, resolved = start_run("train", config, out, run_dir)
    (run_dir / "checkpoints").mkdir(exist_ok=True)
    started = time.time()
    env = arena.parallel_env(config=config.env)
    # Driving: one torch thread is faster than two here (measured 1203 against 962 agent
    # steps/s with SharedPPO's small default MLP on 2 cores); runtime.update_threads raises it
    # for PPO's updates. Scoped: the caller's count comes back afterwards (egos.threads).
    with torch_threads(1):
        try:
            _learn(config, env, run_dir, resolved, started)
        finally:
            env.close()
    checkpoints = run_dir / "checkpoints"
    print(f"run folder: {run_dir.resolve()}")
    print(f"latest checkpoint: {(checkpoints / json.loads((checkpoints / 'latest.json').read_text())['checkpoint']).resolve()}")
    return run_dir


def _learn(config: TrainConfig, env, run_dir: Path, resolved: dict, started: float) -> None:
    checkpoints = run_dir / "checkpoints"
    learner = config.learner
    layout = env.layout.describe()
    teacher = None if learner.cloning.teacher is None else make_teacher(learner.cloning.teacher, env)
    if config.runtime.workers and learner.algorithm != "ppo":
        raise ConfigError(f"runtime.workers: drives PPO's rollouts; {learner.algorithm} learns in this process")
    worker_args = {"workers": config.runtime.workers} if config.runtime.workers else {}
    model = make_learner(learner, env, seed=config.seed, layout=layout, runtime=config.runtime,
                         tensorboard=run_dir / "tensorboard", teacher=teacher, **worker_args)

    def save(steps: int) -> None:
        # wall_s: seconds since this run started (for budgets in minutes)
        path = save_checkpoint(model.policy, checkpoints / f"step-{steps:09d}", algorithm=learner.algorithm,
                               observation_layout=layout, config=resolved,
                               extra={"agent_steps": steps, "name": f"{run_dir.name}/step-{steps}",
                                      "wall_s": round(time.time() - started, 1)})
        tmp = checkpoints / ".latest.json.tmp"
        tmp.write_text(json.dumps({"checkpoint": path.name, "agent_steps": steps}))
        os.replace(tmp, checkpoints / "latest.json")

    if learner.init is not None:
        save(0)  # the start (e.g. a warm start's clone) before the learner touches it
    deadline = None if config.wall_budget_s is None else started + config.wall_budget_s
    try:
        model.learn(total_timesteps=config.budget, tb_log_name=learner.algorithm,
                    callback=TrainingProgress(config.budget, config.checkpoint_every, save, deadline))
    finally:
        if worker_args:
            model.close_workers()
    save(model.num_timesteps)


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", help="JSON file of TrainConfig fields")
    parser.add_argument("--algo", choices=ALGORITHMS)
    parser.add_argument("--sigma", type=float)
    parser.add_argument("--init", help="checkpoint folder to start from (learner.init)")
    parser.add_argument("--seed", type=int)
    parser.add_argument("--budget", type=int, help="agent steps")
    parser.add_argument("--scenario")
    parser.add_argument("--out", default="runs", help="parent of a new train-<time>-seed<n> folder")
    parser.add_argument("--run-dir", help="this folder instead")
    args = parser.parse_args(argv)
    config = load_config(args.config, {"learner.algorithm": args.algo, "learner.init": args.init, "seed": args.seed,
                                       "budget": args.budget, "env.sigma": args.sigma, "env.scenario": args.scenario})
    return train(config, args.out, run_dir=args.run_dir)


if __name__ == "__main__":
    main()
