"""Learner throughput: R10's fit (one torch thread, actor and critic) against the warm start's
faster fits, and PPO's update on one thread against ``ppo.update_threads``, in the same run.

    python benchmarks/fit_throughput.py [--config configs/ppo_bc_teacher_d.json] [--episodes 150]
                                        [--epochs 2] [--json]

The warm start (``egos.pretrain``) spends most of its time fitting the actor-critic to the
teacher's demonstrations, not driving. This drives ``--episodes`` teacher episodes of the
config's env once, then fits the config's policy (its extractor, widths and ``pretrain``
batch size) to them for ``--epochs`` epochs three ways, alternating for three rounds (the best
round of each counts): on one thread with the value term (the baseline, how R10 fitted), on
every core (``pretrain.fit_threads``) with it, and on every core fitting the actor alone
(``pretrain.value_coef`` 0). It prints demonstration samples fitted per second and each
one's ratio to the baseline. Then it collects one PPO rollout with the config's settings and
times PPO's update on it (``n_epochs`` passes in minibatches of ``batch_size``) on one thread
(the baseline) and on every core, best of three each, in agent steps of rollout per second of
update. ``--json`` prints one JSON object.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

import arena
from egos.learner import RuntimeConfig, make_learner
from egos.policies import make_policy
from egos.pretrain import WarmStartConfig, clone, collect_demonstrations
from egos.threads import torch_threads
from egos.train import load_config
from egos.warm_start import load_warm_start_config


def samples_per_second(policy, demos, pretrain, epochs: int) -> float:
    start = time.perf_counter()
    clone(policy, demos, pretrain, seed=0, epochs=epochs)
    return len(demos.actions) * epochs / (time.perf_counter() - start)


def update_steps_per_second(model, threads: int) -> float:
    """Agent steps of the collected rollout per second of one PPO update on ``threads`` threads."""
    buffer = model.rollout_buffer
    steps = buffer.buffer_size * buffer.n_envs
    with torch_threads(threads):
        start = time.perf_counter()
        model.train()
        return steps / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    configs = Path(__file__).parent.parent / "configs"
    parser.add_argument("--config", default=str(configs / "warm_start.json"), help="the warm start whose fits are timed")
    parser.add_argument("--fine-tune", default=str(configs / "fine_tune.json"), help="the learner whose update is timed")
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    config = load_warm_start_config(args.config)
    fine_tune = load_config(args.fine_tune, {"learner.init": None, "learner.cloning": {}})  # the update alone
    ppo = fine_tune.learner.ppo
    env = arena.parallel_env(config=config.env)
    try:
        model = make_learner(fine_tune.learner, env, seed=0, layout=env.layout.describe())
        teacher = make_policy(config.teacher, env, np.random.default_rng(0))
        demos = collect_demonstrations(env, teacher, args.episodes, rng=np.random.default_rng(0),
                                       gamma=config.learner.gamma, reward_scale=config.learner.ppo.reward_scale)
        # one rollout in the buffer, as learn() would collect it, to time the update on
        model.update_threads = None  # the update is timed with explicit thread counts below
        model._setup_learn(total_timesteps=ppo.n_steps * len(env.possible_agents), callback=None)
        model.collect_rollouts(model.env, model._init_callback(None), model.rollout_buffer, ppo.n_steps)
    finally:
        env.close()
    cores = os.cpu_count() or 1
    value_coef = config.value_coef or WarmStartConfig.value_coef  # the baseline fits the critic too
    ways = {"1 thread, actor and critic (baseline)": (1, value_coef),
            f"{cores} threads, actor and critic": (cores, value_coef),
            f"{cores} threads, actor alone": (cores, 0.0)}
    best = dict.fromkeys(ways, 0.0)
    for _ in range(3):
        for way, (threads, coef) in ways.items():
            pretrain = dataclasses.replace(config, runtime=RuntimeConfig(fit_threads=threads), value_coef=coef,
                                           learning_rate_end=None)
            best[way] = max(best[way], samples_per_second(model.policy, demos, pretrain, args.epochs))
    baseline = best[next(iter(ways))]
    update = {1: 0.0, cores: 0.0}
    for _ in range(3):
        for threads in update:
            update[threads] = max(update[threads], update_steps_per_second(model, threads))
    result = {"config": args.config, "samples": len(demos.actions), "batch_size": config.batch_size,
              "samples_per_s": {way: round(v) for way, v in best.items()},
              "ratio": {way: round(v / baseline, 2) for way, v in best.items()},
              "update_steps_per_s": {f"{t} threads": round(v) for t, v in update.items()},
              "update_ratio": round(update[cores] / update[1], 2)}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['samples']} demonstration samples, batch {result['batch_size']}, best of 3 rounds:")
        for way in ways:
            print(f"  {way:<40} {result['samples_per_s'][way]:>7} samples/s   ratio {result['ratio'][way]:.2f}")
        print(f"PPO update ({ppo.n_epochs} epochs, batch {ppo.batch_size}), agent steps of rollout per "
              f"second of update: 1 thread (baseline) {result['update_steps_per_s']['1 threads']}, {cores} threads "
              f"{result['update_steps_per_s'][f'{cores} threads']}, ratio {result['update_ratio']:.2f}")
    return result


if __name__ == "__main__":
    main()
