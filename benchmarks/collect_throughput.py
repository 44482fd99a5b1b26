"""Warm-start driving: the teacher's and the clone's episodes in this process against
``runtime.workers`` processes of a warm start, in the same run, on the same seeds.

    python benchmarks/collect_throughput.py [--config configs/ppo_bc_teacher_d_30min.json]
                                            [--episodes 100] [--workers 2] [--json]

The warm start (``egos.pretrain``) drives 1,000 teacher episodes and, per DAgger round, 200
clone-driven ones; on this 2-core machine that was about 40 % of run R14's warm start, the fits
the rest. This drives ``--episodes`` teacher episodes of the config's env, then as many with the
config's (untrained) policy driving greedily as DAgger does, once in this process (the
baseline, ``runtime.workers`` 0) and once in ``--workers`` spawned processes
(``egos.pretrain.EpisodeWorkers``, their start-up included), checks that both give the same
demonstrations bit for bit, and prints episodes per second and the ratio to the baseline.
``--json`` prints one JSON object.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch as th

import arena
from egos.learner import make_learner
from egos.policies import make_policy
from egos.pretrain import EpisodeWorkers, drive_episodes, episode_seeds, greedy_driver
from egos.warm_start import load_warm_start_config


def same(a, b) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("observations", "actions", "returns")) \
        and a.outcomes == b.outcomes


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default=str(Path(__file__).parent.parent / "configs" / "warm_start.json"))
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    config = load_warm_start_config(args.config)
    gamma, scale = config.learner.gamma, config.learner.ppo.reward_scale
    seeds = episode_seeds(np.random.default_rng(0), args.episodes)
    th.set_num_threads(1)  # as the warm start drives (and each worker): the same floats, the same greedy actions
    env = arena.parallel_env(config=config.env)
    try:
        policy = make_learner(config.learner, env, seed=config.seed, layout=env.layout.describe()).policy
        teacher, clone = make_policy(config.teacher, env, np.random.default_rng(config.seed)), greedy_driver(policy)
        start = time.perf_counter()
        here = [drive_episodes(env, teacher, seeds, gamma=gamma, reward_scale=scale),
                drive_episodes(env, teacher, seeds, gamma=gamma, reward_scale=scale, driver=clone)]
        here_s = time.perf_counter() - start
        start = time.perf_counter()
        with EpisodeWorkers(args.workers, env.config, config.teacher, seed=config.seed, policy=policy,
                            gamma=gamma, reward_scale=scale) as workers:
            there = [workers.drive(seeds), workers.drive(seeds, driver=policy)]
        there_s = time.perf_counter() - start
    finally:
        env.close()
    identical = [same(a, b) for a, b in zip(here, there)]
    result = {"config": args.config, "episodes": 2 * args.episodes, "workers": args.workers,
              "episodes_per_s": {"this process (baseline)": round(2 * args.episodes / here_s, 2),
                                 f"{args.workers} workers": round(2 * args.episodes / there_s, 2)},
              "ratio": round(here_s / there_s, 2),
              "identical": {"teacher-driven": identical[0], "clone-driven": identical[1]}}
    if args.json:
        print(json.dumps(result))
    else:
        rates = result["episodes_per_s"]
        print(f"{result['episodes']} episodes ({args.episodes} teacher-driven, {args.episodes} clone-driven), "
              f"{config.env.n_egos} egos each:")
        for way, rate in rates.items():
            print(f"  {way:<26} {rate:>6} episodes/s")
        print(f"ratio {result['ratio']:.2f}; the same demonstrations: {result['identical']}")
    if not all(identical):
        raise SystemExit("the workers' demonstrations differ from this process's")
    return result


if __name__ == "__main__":
    main()
