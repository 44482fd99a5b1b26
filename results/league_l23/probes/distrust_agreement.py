"""Agreement of learned egos with the distrusting teacher where its rule fires (teacher D and it disagree) and elsewhere:
40 tune episodes against active-evident adversaries at sigma 0.3, driven by the distrusting teacher.

    .venv/bin/python results/league_l23/probes/distrust_agreement.py CHECKPOINT [CHECKPOINT ...]
"""
import dataclasses
import sys

import numpy as np

import arena
from arena.splits import split_seeds
from egos.policies import make_policy
from league.config import load_league_config

cfg = load_league_config("results/league_l23/probes/p15_m1_start_lr1e-4.json")
env = arena.parallel_env(config=dataclasses.replace(cfg.env, sigma=0.3, adversaries=dataclasses.replace(cfg.env.adversaries, mix={"active_evident": 1.0})))
rng = np.random.default_rng(0)
D = make_policy("cam_trusting@D", env, rng)
T = make_policy("cam_trusting@D:distrust_suspicion=0:distrust_radius_m=80", env, rng)
egos = {p: make_policy(p, env, rng) for p in sys.argv[1:]}
counts = {p: [0, 0, 0, 0] for p in egos}  # fired states: agree with T; n; other states: agree with T; n
for seed in split_seeds("tune", 40):
    obs, _ = env.reset(seed=seed)
    while env.agents:
        d, t = D.act(obs), T.act(obs)
        for p, ego in egos.items():
            e = ego.act(obs)
            for a in obs:
                fired = d[a] != t[a]
                counts[p][0 if fired else 2] += int(e[a] == t[a]); counts[p][1 if fired else 3] += 1
        obs, *_ = env.step(T.act(obs))  # the distrusting teacher drives
for p, c in counts.items():
    print(p, f"where distrust fires: {c[0]}/{c[1]} = {c[0]/max(c[1],1):.3f}; elsewhere {c[2]}/{c[3]} = {c[2]/max(c[3],1):.3f}")
