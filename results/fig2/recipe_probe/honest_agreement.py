"""Where a probe's pi_0.3 waits in honest traffic: its actions against the distrusting teacher's,
on 30 tune episodes (seeds 100,000-100,029) at sigma 0 that the pi drives itself.

    .venv/bin/python results/fig2/recipe_probe/honest_agreement.py RUN/s0-pi-active_evident-sigma0.3

In honest traffic no claim fails a check, so the distrusting teacher's label is teacher D's; the
pairs (teacher's action, pi's action) show where the pi brakes (2) where the teacher speeds up (0).
"""
import dataclasses
import sys

import numpy as np

import arena
from arena.splits import split_seeds
from egos.policies import make_policy
from egos.train import load_config

run = sys.argv[1]
cfg = load_config(f"{run}/config.json", {})
env = arena.parallel_env(config=dataclasses.replace(cfg.env, sigma=0.0))
rng = np.random.default_rng(0)
teacher = make_policy("cam_trusting@D:distrust_suspicion=0:distrust_radius_m=80", env, rng)
pi = make_policy(f"{run}/checkpoints/step-000050176", env, rng)
pairs: dict[tuple[int, int], int] = {}
for seed in split_seeds("tune", 30):
    obs, _ = env.reset(seed=seed)
    while env.agents:
        labels, actions = teacher.act(obs), pi.act(obs)
        for agent in obs:
            key = (int(labels[agent]), int(actions[agent]))
            pairs[key] = pairs.get(key, 0) + 1
        obs, *_ = env.step(actions)
states = sum(pairs.values())
agree = sum(n for (t, p), n in pairs.items() if t == p)
print(f"{run}: {states} states, agreement with the teacher {agree / states:.3f}")
print("(teacher's action, pi's action): states  (0 speed up, 1 keep, 2 slow down)")
for key in sorted(pairs):
    print(f"  {key}: {pairs[key]}")
