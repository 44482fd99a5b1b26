"""Training throughput of the shared-policy PPO ego, against the bare env in the same run.

    python benchmarks/training_throughput.py [--steps 4096] [--rounds 4] [--cloning-epochs N] [--workers 2] [--json]

Measures agent steps per second (one per ego per decision, 2 egos) of

1. the env alone driven by random actions (the baseline), on the default scenario and on the
   fine-tune config's env (the ego frame with extra fields and the shaped reward);
2. plain PPO: ``egos.marl.SharedPPO`` learning with its default settings (n_steps 512, batch
   256, 5 epochs, SB3's 64x64 MLP) on the default scenario;
3. PPO with the cloning loss: ``configs/fine_tune.json``'s learner (its networks, today slot-set
   encoders of 64x64 and 128x128 heads; 4 epochs of batch 1,024 on 2 update threads, the cloning
   loss with teacher D labelling every rollout state), started from ``zoo/warm_start_s0`` (the
   clone of ``configs/warm_start.json``, which has those networks) without the critic warm-up
   and without stored demonstrations (the zoo keeps none), on that config's env;

each learner after a warm-up of two rollouts and updates, first driving in this process, then
with its rollouts on ``--workers`` processes (``egos.workers``, as ``runtime.workers`` gives in
``egos.train``; 0 skips those rows). The baseline stays the env alone in this one process. The env alone and its learner take
turns on the same env, ``--rounds`` times ``--steps`` agent steps each, and each ratio is the
learner's total rate over the env's: this host's speed drifts by up to 1.4 times within
minutes, and single back-to-back measurements moved the ratio by as much (plain PPO 0.52 and
0.76 in two runs of the same code). Then one rollout forward pass for two egos (plain PPO's
policy on real observations) through ``egos.inference.Sampler`` against SB3's ``policy(obs)``
(the baseline), in µs per call. ``--json`` prints one JSON object.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import arena
from egos.marl import SharedPPO

ROOT = Path(__file__).parent.parent


def env_only(env, steps: int) -> int:
    """Drive at least ``steps`` agent steps with random actions from a fresh episode; the count driven."""
    rng = np.random.default_rng(0)
    done = 0
    env.reset(seed=0)
    while done < steps:
        if not env.agents:
            env.reset()
        actions = {a: int(rng.integers(3)) for a in env.agents}
        env.step(actions)
        done += len(actions)
    return done


def plain_ppo(env, workers: int = 0):
    return SharedPPO(env, n_steps=512, batch_size=256, n_epochs=5, seed=0, workers=workers)


def sampler_call_us(env, calls: int = 3000) -> tuple[float, float]:
    """(Sampler, SB3's policy(obs)) µs per rollout forward pass for two egos, plain PPO's policy."""
    import torch as th

    from egos.inference import Sampler

    policy = SharedPPO(env, seed=0).policy
    observations, _ = env.reset(seed=0)
    batch = np.stack([observations[a] for a in env.agents])
    sample = Sampler(policy)

    def sb3():
        with th.no_grad():
            policy(th.as_tensor(batch))

    timings = []
    for call in (lambda: sample(batch), sb3):
        for _ in range(100):
            call()
        start = time.perf_counter()
        for _ in range(calls):
            call()
        timings.append((time.perf_counter() - start) / calls * 1e6)
    return timings[0], timings[1]


def interleaved(env, model, warm_up: int, steps: int, rounds: int) -> tuple[float, float, list[float]]:
    """(env alone, learner) agent steps/s over ``rounds`` turns of ``steps`` each on ``env``, and
    each round's ratio. The learner starts a new episode after each turn of the env alone."""
    model.learn(total_timesteps=warm_up)  # imports, kernels, first updates
    env_s = learn_s = 0.0
    env_steps = learn_steps = 0
    ratios = []
    for _ in range(rounds):
        start = time.perf_counter()
        done = env_only(env, steps)
        turn_env = time.perf_counter() - start
        model.collector._observations = None  # env_only left the env in an episode of its own (workers have their own)
        start, before = time.perf_counter(), model.num_timesteps
        model.learn(total_timesteps=steps, reset_num_timesteps=False)
        turn_learn = time.perf_counter() - start
        learned = model.num_timesteps - before
        ratios.append((learned / turn_learn) / (done / turn_env))
        env_s, learn_s, env_steps, learn_steps = env_s + turn_env, learn_s + turn_learn, env_steps + done, learn_steps + learned
    return env_steps / env_s, learn_steps / learn_s, ratios


def ppo_with_cloning(steps: int, rounds: int, n_epochs: int | None = None,
                     workers: int = 0) -> tuple[float, float, list[float]]:
    """(bare env, learner) agent steps/s and per-round ratios on configs/fine_tune.json's env;
    ``n_epochs`` replaces the config's PPO epochs (None keeps them); ``workers`` rollout processes."""
    from egos.learner import make_learner
    from egos.threads import torch_threads
    from egos.train import load_config, make_teacher

    overrides = {"learner.init": str(ROOT / "zoo" / "warm_start_s0"), "learner.ppo.critic_warmup_steps": 0,
                 "learner.cloning.demonstrations": False}
    if n_epochs is not None:
        overrides["learner.ppo.n_epochs"] = n_epochs
    config = load_config(ROOT / "configs" / "fine_tune.json", overrides)
    env = arena.parallel_env(config=config.env)
    try:
        with torch_threads(1):
            env_only(env, 2_000)
            model = make_learner(config.learner, env, seed=0, layout=env.layout.describe(), runtime=config.runtime,
                                 teacher=make_teacher(config.learner.cloning.teacher, env), workers=workers)
            try:
                return interleaved(env, model, 2 * 2 * config.learner.ppo.n_steps, steps, rounds)
            finally:
                model.close_workers()
    finally:
        env.close()


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=4096, help="agent steps of each turn")
    parser.add_argument("--rounds", type=int, default=4, help="turns of the env alone and of each learner")
    parser.add_argument("--cloning-epochs", type=int, default=None,
                        help="PPO epochs of the cloning learner (default: configs/fine_tune.json's)")
    parser.add_argument("--workers", type=int, default=2,
                        help="rollout worker processes of the second row of each learner (0: skip those rows)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    from egos.threads import torch_threads

    result = {}

    def record(key: str, baseline: float, learning: float, ratios: list[float]) -> None:
        result.update({f"{key}_agent_steps_per_s": learning, f"{key}_env_agent_steps_per_s": baseline,
                       f"{key}_over_env": learning / baseline, f"{key}_over_env_each_round": ratios})

    env = arena.parallel_env(n_egos=2)
    try:
        with torch_threads(1):  # as egos.train drives (its updates take runtime.update_threads)
            env_only(env, 2_000)  # warm-up
            record("ppo", *interleaved(env, plain_ppo(env), 512 * 2, args.steps, args.rounds))
            if args.workers:
                model = plain_ppo(env, args.workers)
                try:
                    record("ppo_workers", *interleaved(env, model, 512 * 2, args.steps, args.rounds))
                finally:
                    model.close_workers()
            sampler_us, sb3_us = sampler_call_us(env)
    finally:
        env.close()
    record("ppo_cloning", *ppo_with_cloning(args.steps, args.rounds, args.cloning_epochs))
    if args.workers:
        record("ppo_cloning_workers", *ppo_with_cloning(args.steps, args.rounds, args.cloning_epochs, args.workers))
    result.update({"workers": args.workers, "sampler_call_us": sampler_us, "sb3_policy_call_us": sb3_us,
                   "sampler_over_sb3": sampler_us / sb3_us})
    if args.json:
        print(json.dumps(result))
    else:
        rows = [("ppo", "plain SharedPPO"), ("ppo_workers", f"plain SharedPPO, {args.workers} rollout workers"),
                ("ppo_cloning", "PPO with the cloning loss"),
                ("ppo_cloning_workers", f"PPO with the cloning loss, {args.workers} rollout workers")]
        for key, name in rows:
            if f"{key}_over_env" in result:
                each = " ".join(f"{v:.2f}" for v in result[f"{key}_over_env_each_round"])
                print(f"{name:<46} {result[f'{key}_agent_steps_per_s']:7.0f} agent steps/s, env alone "
                      f"{result[f'{key}_env_agent_steps_per_s']:7.0f}: ratio {result[f'{key}_over_env']:.2f} (rounds {each})")
        print(f"rollout forward pass, SB3's policy(obs)  {sb3_us:8.1f} µs per call")
        print(f"rollout forward pass, egos Sampler       {sampler_us:8.1f} µs per call      ratio {sampler_us / sb3_us:.2f}")
    return result


if __name__ == "__main__":
    main()
