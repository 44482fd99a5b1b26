"""Where an ego times out in honest traffic: standing with the other ego standing too, or moving.

    python scripts/honest_timeouts.py EGO [EGO ...] [--episodes 200] [--split tune]

Drives each ego checkpoint (or policy name) in honest traffic (sigma 0, two egos, its own
observation settings) on the split's seeds and, at the step a drive times out, reads the
ground truth of that ego from the env: its speed, its distance to the junction centre, and
whether the episode's other ego timed out standing too. Printed per ego: the timeouts, how
many stood (speed under 0.1 m/s), how many were still moving (a late crossing: it waited,
then went), and the episodes where both egos stood more than 20 m from the centre at the
timeout, outside the junction on their approaches (a mutual wait: each waits for the other,
as no honest driver would). ``--json`` prints one object per ego.
"""
from __future__ import annotations

import argparse
import json
import math

import numpy as np

import arena
from arena.config import EnvConfig, config_from_dict
from arena.splits import EVALUATION_SPLITS, split_seeds
from egos.policies import env_settings, make_policy
from egos.threads import torch_threads

STANDING_MPS = 0.1   # below this an ego stands [m/s]
OUTSIDE_M = 20.0     # farther than this from the centre an ego is on its approach [m]


def timeouts(ego: str, seeds) -> list[dict]:
    """One row per timed-out ego drive: seed, agent, speed [m/s], distance to the centre [m]."""
    env = arena.parallel_env(config=config_from_dict(EnvConfig, {**env_settings(ego), "n_egos": 2, "sigma": 0.0}))
    policy = make_policy(ego, env, np.random.default_rng(0))
    cx, cy = env.scenario.centre_xy
    rows = []
    try:
        with torch_threads(1):  # tiny forward passes (egos.evaluate.run_drive_tests)
            for seed in seeds:
                observations, _ = env.reset(seed=int(seed))
                while env.agents:
                    observations, _, _, truncations, _ = env.step(policy.act(observations))
                    for agent in [a for a, timed_out in truncations.items() if timed_out]:
                        row = env.vehicle_row(agent)  # a timed-out ego is still on the road
                        rows.append({"seed": int(seed), "agent": agent, "speed_mps": float(row[2]),
                                     "centre_m": math.hypot(row[0] - cx, row[1] - cy)})
    finally:
        env.close()
    return rows


def summary(rows: list[dict], drives: int) -> dict:
    standing = [r for r in rows if r["speed_mps"] < STANDING_MPS]
    by_seed: dict[int, list[dict]] = {}
    for r in standing:
        if r["centre_m"] > OUTSIDE_M:
            by_seed.setdefault(r["seed"], []).append(r)
    return {"drives": drives, "timeouts": len(rows), "standing": len(standing),
            "moving": len(rows) - len(standing),
            "mutual_wait_episodes": sum(1 for pair in by_seed.values() if len(pair) == 2)}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("egos", nargs="+", help="ego checkpoint folders (or policy names)")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--split", choices=EVALUATION_SPLITS, default="tune")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    seeds = split_seeds(args.split, args.episodes)
    results = {}
    for ego in args.egos:
        results[ego] = s = summary(timeouts(ego, seeds), 2 * len(seeds))
        if args.json:
            print(json.dumps({"ego": ego, **s}), flush=True)
        else:
            print(f"{ego}: {s['timeouts']} timeouts in {s['drives']} honest drives ({args.split} split): "
                  f"{s['standing']} standing, {s['moving']} moving; {s['mutual_wait_episodes']} episodes with "
                  f"both egos standing over {OUTSIDE_M:.0f} m from the centre", flush=True)
    return results


if __name__ == "__main__":
    main()
