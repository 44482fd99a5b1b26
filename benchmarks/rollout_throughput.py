"""League rollouts on Ray actors against a single in-process loop, in the same run.

    python benchmarks/rollout_throughput.py [--episodes 120] [--steps 8192] [--rounds 3] [--json]

Evaluation: the same drive tests (the CAM-trusting ego against active-evident adversaries at
sigma 0.3, ``--episodes`` seeded episodes) (1) in this process, the baseline, (2) on a pool of
1 Ray actor, (3) on 2 actors; episodes per second and each pool's ratio to the baseline.
Training: shared-policy PPO for the ego against the same opponents, ``--steps`` agent steps,
(1) in this process (``egos.marl.SharedPPO`` on ``league.matches.RoleView``) and (2) with
rollout fragments from 2 actors (``league.rollouts.RayPPO``), the same PPO settings; agent steps
per second. Ray's start-up and each actor's first unit (imports, SUMO start) are excluded:
each measurement is preceded by a warm-up. The evaluation measurements alternate for
``--rounds`` rounds and the best round of each counts (single runs on this 2-core machine swing
with background load). ``--json`` prints one JSON object.
"""
from __future__ import annotations

import argparse
import json
import time

import torch as th

from arena.config import EnvConfig
from egos.learner import LearnerConfig, PPOConfig, make_learner
from league.config import LEAGUE_OBSERVATION
from league.matches import Opponents, RoleView, play_match
from league.rollouts import RayPPO, WorkerPool

BASE = EnvConfig(observation=LEAGUE_OBSERVATION)
JOB = dict(ego_spec="scripted:cam_trusting", attacker_spec="scripted:active_evident", base_env=BASE, scripted_sigma=0.3)
LEARNER = LearnerConfig(ppo=PPOConfig(n_steps=256, batch_size=256, n_epochs=4))
OPPONENTS = Opponents(("scripted:active_evident",), (1.0,))
VIEW = dict(base_env=BASE, scripted_sigma=0.3, root=".")


def evaluation_in_process(episodes: int) -> float:
    play_match(seeds=[0, 1], **JOB)
    start = time.perf_counter()
    play_match(seeds=list(range(episodes)), **JOB)
    return episodes / (time.perf_counter() - start)


def evaluation_on(pool: WorkerPool, episodes: int) -> float:
    pool.play_matches([{**JOB, "seeds": list(range(2 * len(pool)))}])
    start = time.perf_counter()
    pool.play_matches([{**JOB, "seeds": list(range(episodes))}])
    return episodes / (time.perf_counter() - start)


def _learn_rate(model, steps: int) -> float:
    model.learn(total_timesteps=1)  # warm-up
    start, before = time.perf_counter(), model.num_timesteps
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    rate = (model.num_timesteps - before) / (time.perf_counter() - start)
    model.parallel_env.close()
    return rate


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=120, help="evaluation episodes per measurement")
    parser.add_argument("--steps", type=int, default=8192, help="agent steps per training measurement")
    parser.add_argument("--rounds", type=int, default=3, help="evaluation rounds; the best of each counts")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    th.set_num_threads(1)  # as the league and egos.train do (each actor too)
    result = {"eval_in_process_eps": 0.0, "eval_1_actor_eps": 0.0, "eval_2_actor_eps": 0.0}
    for _ in range(args.rounds):
        result["eval_in_process_eps"] = max(result["eval_in_process_eps"], evaluation_in_process(args.episodes))
        for n in (1, 2):  # one pool at a time: idle actors would still hold a core's share
            pool = WorkerPool(n)
            pool.pids()
            result[f"eval_{n}_actor_eps"] = max(result[f"eval_{n}_actor_eps"], evaluation_on(pool, args.episodes))
            pool.close()
    view = RoleView("ego", OPPONENTS, seed=0, **VIEW)
    result["train_in_process_steps_per_s"] = _learn_rate(make_learner(LEARNER, view, seed=0, layout=view.layout),
                                                         args.steps)
    pool = WorkerPool(2)
    pool.pids()
    probe = RoleView("ego", OPPONENTS, seed=0, **VIEW)  # for the spaces: its SUMO never starts
    result["train_2_actors_steps_per_s"] = _learn_rate(
        make_learner(LEARNER, probe, seed=0, layout=probe.layout, learner_class=RayPPO, pool=pool,
                     opponents=OPPONENTS, view_args=VIEW), args.steps)
    pool.close()
    for n in (1, 2):
        result[f"eval_{n}_actor_over_in_process"] = result[f"eval_{n}_actor_eps"] / result["eval_in_process_eps"]
    result["train_2_actors_over_in_process"] = result["train_2_actors_steps_per_s"] / result["train_in_process_steps_per_s"]
    if args.json:
        print(json.dumps(result))
    else:
        print(f"evaluation, in process      {result['eval_in_process_eps']:7.2f} episodes/s")
        for n in (1, 2):
            print(f"evaluation, {n} Ray actor{'s' if n > 1 else ' '}     {result[f'eval_{n}_actor_eps']:7.2f} episodes/s"
                  f"   {result[f'eval_{n}_actor_over_in_process']:.2f}x")
        print(f"training, in process        {result['train_in_process_steps_per_s']:7.0f} agent steps/s")
        print(f"training, 2 Ray actors      {result['train_2_actors_steps_per_s']:7.0f} agent steps/s"
              f"   {result['train_2_actors_over_in_process']:.2f}x")
    return result


if __name__ == "__main__":
    main()
