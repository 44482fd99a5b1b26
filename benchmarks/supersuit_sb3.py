"""A trainer nobody here wrote learns on the env: SuperSuit's PettingZoo-to-SB3 path, SB3's PPO
at its defaults, against a uniformly random policy measured in the same run (issue 18, item 7).

    python benchmarks/supersuit_sb3.py [--steps 100000] [--seeds 0 1 2] [--episodes 100]
                                       [--paper-reward] [--json]

For each training seed: ``arena.parallel_env(**RECOMMENDED)`` (the env section of
``configs/warm_start.json``, the settings the README's *The env* recommends; ``--paper-reward``
keeps eq. 4's default reward instead), wrapped the way PettingZoo's SB3 tutorial does it (``black_death_v3`` for egos that finish at different times,
``pettingzoo_env_to_vec_env_v1``, ``concat_vec_envs_v1(base_class="stable_baselines3")``), then
``PPO("MlpPolicy", env)`` with every setting at SB3's default, for ``--steps`` agent steps.
Seeded: SB3's ``set_random_seed(seed)`` before the model is built (``PPO(seed=...)`` calls the
vector env's ``seed()``, which SuperSuit's ``ConcatVecEnv`` lacks), and the env's generator is
reset with the training seed before SB3 takes it; every later reset continues that generator,
so a run repeats.

Then the trained policy (greedy) and a uniformly random policy (its own seeded generator) drive
the same ``--episodes`` episodes of the test split (``arena.splits``). The figure is each
policy's mean episode return per ego (the sum of the env's rewards over an ego's drive), and
the paired difference (trained minus random, per episode, summed over its egos) with a 95 %
interval. ``--json`` prints one JSON object.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from pettingzoo.utils import BaseParallelWrapper

import arena
from arena.splits import split_seeds
from arena.stats import mean_interval

# The README's recommended settings are the env section every config here trains with: the ego
# frame with the heading, signal and present fields, and a reward in which a crash costs far more
# than waiting (eq. 4's default charges -1 per 0.5 s decision, so a 60 s wait costs more than a
# crash and a learner that waits is punished for it).
RECOMMENDED = json.loads((Path(__file__).parent.parent / "configs" / "warm_start.json").read_text())["env"]


class SeededFirstReset(BaseParallelWrapper):
    """The wrapped env's first reset gets ``seed`` (SuperSuit's vector envs reset without one)."""

    def __init__(self, env, seed: int) -> None:
        super().__init__(env)
        self._first_seed = seed

    def reset(self, seed=None, options=None):
        if seed is None and self._first_seed is not None:
            seed = self._first_seed
        self._first_seed = None
        return self.env.reset(seed=seed, options=options)


def make_env(paper_reward: bool):
    settings = dict(RECOMMENDED)
    if paper_reward:
        settings.pop("reward")
    return arena.parallel_env(**settings)


def train(seed: int, steps: int, paper_reward: bool):
    import supersuit as ss
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.utils import set_random_seed

    # concat_vec_envs_v1 drives a pickled copy of the env it is given, so the seed travels with
    # the env: its first reset uses it, and every later (unseeded) reset continues that generator
    env = SeededFirstReset(make_env(paper_reward), seed)
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(ss.black_death_v3(env)), 1, num_cpus=0,
                                base_class="stable_baselines3")
    # PPO(seed=...) would call vec.seed(), which SuperSuit's ConcatVecEnv does not have: seed
    # torch, numpy and random the way SB3 does (the env is seeded through its first reset)
    set_random_seed(seed)
    model = PPO("MlpPolicy", vec, verbose=0)
    # a logger that writes nowhere (it draws no random numbers): SB3's default would leave an
    # empty SB3-<time> folder in the system temp folder on every run
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.learn(total_timesteps=steps)
    vec.close()  # closes the copy's SUMO (libsumo is one simulation per process)
    return model


def episode_returns(env, act, seeds: list[int]) -> np.ndarray:
    """(episodes, egos) returns of ``act(agent, observation) -> action`` on ``seeds``."""
    out = np.zeros((len(seeds), len(env.possible_agents)))
    column = {a: k for k, a in enumerate(env.possible_agents)}
    for row, seed in enumerate(seeds):
        observations, _ = env.reset(seed=seed)
        while env.agents:
            observations, rewards, _, _, _ = env.step({a: act(a, observations[a]) for a in env.agents})
            for agent, reward in rewards.items():
                out[row, column[agent]] += reward
    return out


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=100_000, help="agent steps of training per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="training seeds")
    parser.add_argument("--episodes", type=int, default=100, help="test-split episodes for each policy")
    parser.add_argument("--paper-reward", action="store_true", help="eq. 4's default reward instead of the README's")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    seeds = split_seeds("test", args.episodes)
    env = make_env(args.paper_reward)
    random_rng = np.random.default_rng(12345)
    random = episode_returns(env, lambda agent, obs: int(random_rng.integers(3)), seeds)
    env.close()
    runs = []
    for seed in args.seeds:
        started = time.perf_counter()
        model = train(seed, args.steps, args.paper_reward)
        train_s = time.perf_counter() - started
        env = make_env(args.paper_reward)
        trained = episode_returns(env, lambda agent, obs: int(model.predict(obs, deterministic=True)[0]), seeds)
        env.close()
        difference = dict(zip(("mean", "low", "high"), mean_interval((trained - random).sum(axis=1))))
        runs.append({"seed": seed, "train_s": round(train_s, 1), "trained_mean_return": float(trained.mean()),
                     "random_mean_return": float(random.mean()),
                     "paired_difference_per_episode": difference,
                     "beats_random": bool(trained.mean() > random.mean())})
    result = {"steps": args.steps, "episodes": args.episodes, "split": "test", "seeds_of_episodes": [seeds[0], seeds[-1]],
              "reward": "paper (eq. 4)" if args.paper_reward else RECOMMENDED["reward"], "runs": runs,
              "beats_random": sum(r["beats_random"] for r in runs)}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"SuperSuit + SB3 PPO (defaults), {args.steps} agent steps, {args.episodes} test episodes, "
              f"reward {result['reward']}")
        print(f"uniformly random policy: mean episode return per ego {random.mean():9.2f}")
        for r in runs:
            d = r["paired_difference_per_episode"]
            print(f"seed {r['seed']}: trained {r['trained_mean_return']:9.2f}  paired difference per episode "
                  f"{d['mean']:+.1f} [{d['low']:+.1f}, {d['high']:+.1f}]  ({r['train_s']:.0f} s of training)")
        print(f"beats random: {result['beats_random']} of {len(runs)} seeds")
    return result


if __name__ == "__main__":
    main()
