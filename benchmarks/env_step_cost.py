"""Wall time per SUMO step of the env, for comparing two versions of the code on one machine.

    python benchmarks/env_step_cost.py [--episodes 6] [--rounds 6] [--learners-env] [--json]
    PYTHONPATH=/path/to/other/checkout python benchmarks/env_step_cost.py   # another version

Drives ``--episodes`` episodes of the default scenario (seeds 100-105, tune split) with seeded
random actions, ``--rounds`` times, after a two-episode warm-up, and prints each round's wall
time per SUMO step [µs] and the best round (the least disturbed: this 2-core machine's host
swings single runs by up to 1.7 times). Run two versions alternately, several times each, and
compare their best rounds; ``env_throughput.py`` gives the ratio against raw libsumo instead.
``--learners-env`` drives ``configs/fine_tune.json``'s env instead of the default one: the ego
frame with heading, signals and presence, and the shaped reward whose near-miss terms score
every exact pair each step, as the warm start, the fine-tune and the league's egos drive.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import arena

ROOT = Path(__file__).parent.parent


def drive(env, seeds) -> int:
    actions = np.random.default_rng(0)
    steps = 0
    for seed in seeds:
        env.reset(seed=seed)
        while env.agents:
            env.step({a: int(actions.integers(3)) for a in env.agents})
        steps += env._step_index
    return steps


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--learners-env", action="store_true", help="configs/fine_tune.json's env (see above)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.learners_env:
        from egos.train import load_config

        env = arena.parallel_env(config=load_config(ROOT / "configs" / "fine_tune.json", {}).env)
    else:
        env = arena.parallel_env(n_egos=2)
    try:
        drive(env, range(2))  # warm-up: imports and compiled kernels
        rounds = []
        for _ in range(args.rounds):
            start = time.perf_counter()
            steps = drive(env, range(100, 100 + args.episodes))
            rounds.append((time.perf_counter() - start) / steps * 1e6)
    finally:
        env.close()
    result = {"arena": arena.__file__, "learners_env": args.learners_env, "us_per_sumo_step": rounds, "best_us_per_sumo_step": min(rounds)}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"arena from {result['arena']}")
        print("µs per SUMO step, each round: " + " ".join(f"{r:.0f}" for r in rounds))
        print(f"best round: {min(rounds):.1f} µs per SUMO step")
    return result


if __name__ == "__main__":
    main()
