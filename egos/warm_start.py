"""Make a warm start once, as a checkpoint that every learner can start from (``learner.init``).

    python -m egos.warm_start --config configs/warm_start.json [--seed 0] [--out runs | --run-dir DIR] [--init CLONE]

Clones the config's teacher (``WarmStartConfig``: teacher episodes, DAgger rounds, the fits;
``egos.pretrain``) into the actor-critic that ``learner.ppo`` describes, drives the teacher and
the clone greedily on ``tune_episodes`` episodes of the tune split, and writes
``OUT/warm-start-<time>-seed<n>/``:

* ``checkpoint/``: the clone in the safe checkpoint format (``egos.checkpoint``), its
  ``meta.json`` carrying ``warm_start`` (teacher, episodes, transitions, agreement, the
  teacher's training outcomes, each DAgger round, and teacher and clone outcomes on the tune
  seeds) and, with ``store_demonstrations``, ``demonstrations.npz`` (every labelled state, plain
  arrays, hash-checked) for a learner's cloning loss;
* ``config.json`` (the resolved config) and ``summary.json`` (the same figures).

A sweep's policies or a league's seeds then share one clone instead of cloning again each.

A *refit* (``make_warm_start(..., init=CHECKPOINT)``) starts from a warm start's checkpoint
instead of fresh weights and joins that checkpoint's stored demonstrations to the teacher's new
ones before the first fit, so the policy learns the new teacher's labels on the new traffic
(another teacher, adversaries in the env) without forgetting the states it was cloned on. The
sweep's ``refit_teacher`` makes one per pi from its seed's clone (``egos.sweep``).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

import arena
from arena.config import ConfigError, _require, load_config_file
from arena.splits import split_seeds
from egos.checkpoint import save_checkpoint
from egos.learner import load_demonstrations, make_learner, save_demonstrations
from egos.policies import make_policy
from egos.pretrain import Demonstrations, WarmStartConfig, fit_to_teacher
from egos.threads import torch_threads
from egos.train import start_run


def load_warm_start_config(path: str | Path | None, overrides: dict | None = None) -> WarmStartConfig:
    """The config file (or the defaults) with ``overrides`` (``arena.config.load_config_file``)."""
    return load_config_file(WarmStartConfig, path, overrides)


def make_warm_start(config: WarmStartConfig, out: str | Path = "runs", *, run_dir: str | Path | None = None,
                    init: str | Path | None = None) -> Path:
    """Run the warm start of ``config``; returns the clone's checkpoint folder. ``init``: a warm
    start's checkpoint to refit (see the module docstring) instead of fresh weights."""
    prior = None
    if init is not None:
        _require(config.value_coef == 0, "value_coef",
                 "must be 0 for a refit: the init's stored demonstrations carry no returns to fit values to")
        stored = load_demonstrations(init)
        if stored is None:
            raise ConfigError(f"{init}: a refit needs a checkpoint with stored demonstrations (a warm start's)")
        prior = Demonstrations(stored[0], stored[1], np.zeros(len(stored[1]), dtype=np.float32), {})
    run_dir, resolved = start_run("warm-start", config, out, run_dir)
    started = time.time()
    env = arena.parallel_env(config=config.env)
    # driving on one thread (a forward pass for two egos is tiny); the fits take runtime.fit_threads
    with torch_threads(1):
        try:
            layout = env.layout.describe()
            learner = config.learner if init is None else dataclasses.replace(config.learner, init=str(init))
            model = make_learner(learner, env, seed=config.seed, layout=layout)
            policy = model.policy
            teacher = make_policy(config.teacher, env, np.random.default_rng(config.seed))
            tune_seeds = split_seeds("tune", config.tune_episodes) if config.tune_episodes else []
            stats, demos = fit_to_teacher(policy, env, teacher, config, seed=config.seed, gamma=config.learner.gamma,
                                          reward_scale=config.learner.ppo.reward_scale, tune_seeds=tune_seeds,
                                          prior=prior)
        finally:
            env.close()
    tune = stats["tune"]
    summary = {"teacher": config.teacher, "episodes": config.episodes, **stats, "wall_s": round(time.time() - started, 1)}
    if init is not None:
        summary["refit_of"] = {"checkpoint": str(init), "transitions": len(prior.actions)}

    def attach(folder: Path) -> dict:
        if not config.store_demonstrations:
            return {}
        return {"demonstrations": save_demonstrations(folder, demos.observations, demos.actions)}

    checkpoint = save_checkpoint(policy, run_dir / "checkpoint", algorithm="ppo", observation_layout=layout,
                                 config=resolved, attach=attach,
                                 extra={"role": "ego", "name": f"{run_dir.name}/clone", "agent_steps": 0,
                                        "wall_s": summary["wall_s"], "warm_start": summary})
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    clone = tune.get("clone")
    print(f"warm start from {config.teacher}: {stats['transitions']} transitions, agreement {stats['agreement']:.3f}"
          f" ({summary['wall_s']} s)")
    if clone:
        print(f"on {clone['drives']} tune drives: teacher success {tune['teacher']['success_rate']:.3f}, "
              f"clone success {clone['success_rate']:.3f}, clone collisions {clone['collision_rate']:.3f}")
    print(f"clone checkpoint: {checkpoint.resolve()}  (learner.init)")
    return checkpoint


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", help="JSON file of WarmStartConfig fields")
    parser.add_argument("--seed", type=int)
    parser.add_argument("--out", default="runs", help="parent of a new warm-start-<time>-seed<n> folder")
    parser.add_argument("--run-dir", help="this folder instead (configs/fine_tune.json starts from "
                                          "runs/warm-start-teacher-d/checkpoint)")
    parser.add_argument("--init", help="a warm start's checkpoint to refit (module docstring) instead of fresh weights")
    args = parser.parse_args(argv)
    return make_warm_start(load_warm_start_config(args.config, {"seed": args.seed}), args.out, run_dir=args.run_dir,
                           init=args.init)


if __name__ == "__main__":
    main()
