"""Training throughput of the shared-policy PPO ego, against the bare env in the same run.

    python benchmarks/training_throughput.py [--steps 20000] [--json]

Measures agent steps per second (one per ego per decision, 2 egos, default scenario) of
(1) the env alone driven by random actions, the baseline, and (2) ``egos.marl.SharedPPO``
learning (rollouts with batched policy inference plus PPO updates, default PPO settings), and
prints both and their ratio. ``--json`` prints one JSON object.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

import arena
from egos.marl import SharedPPO


def env_only(env, steps: int) -> float:
    rng = np.random.default_rng(0)
    done, start = 0, time.perf_counter()
    env.reset(seed=0)
    while done < steps:
        if not env.agents:
            env.reset()
        actions = {a: int(rng.integers(3)) for a in env.agents}
        env.step(actions)
        done += len(actions)
    return done / (time.perf_counter() - start)


def ppo(env, steps: int) -> float:
    model = SharedPPO(env, n_steps=512, batch_size=256, n_epochs=5, seed=0)
    model.learn(total_timesteps=512 * 2)  # warm-up: imports, kernels, first update
    start, before = time.perf_counter(), model.num_timesteps
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    return (model.num_timesteps - before) / (time.perf_counter() - start)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20_000, help="agent steps for each measurement")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    env = arena.parallel_env(n_egos=2)
    try:
        env_only(env, 2_000)  # warm-up
        baseline = env_only(env, args.steps)
        learning = ppo(env, args.steps)
    finally:
        env.close()
    result = {"env_agent_steps_per_s": baseline, "ppo_agent_steps_per_s": learning, "ppo_over_env": learning / baseline}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"env alone (random actions)   {baseline:8.0f} agent steps/s")
        print(f"SharedPPO learning           {learning:8.0f} agent steps/s")
        print(f"ratio (learning / env)       {learning / baseline:8.2f}")
    return result


if __name__ == "__main__":
    main()
