"""Teacher D and its distrust variants on the league probes' suspicion env, tune seeds: outcome shares per cell.

    .venv/bin/python results/league_l23/probes/distrust_teacher.py EPISODES SPEC [SPEC ...] [--window S]

``--window S``: the misbehaviour checks with ``consistency_window_s`` S (default: the probes' env, 0).
"""
import argparse
import dataclasses

import pandas as pd

from arena.splits import split_seeds
from league.config import load_league_config
from league.matches import play_match

parser = argparse.ArgumentParser()
parser.add_argument("episodes", type=int)
parser.add_argument("specs", nargs="+")
parser.add_argument("--window", type=float, default=0.0)
args = parser.parse_args()
cfg = load_league_config("results/league_l23/probes/p15_m1_start_lr1e-4.json")
env = dataclasses.replace(cfg.env, misbehaviour=dataclasses.replace(cfg.env.misbehaviour, consistency_window_s=args.window))
seeds = split_seeds("tune", args.episodes)
for spec in args.specs:
    for att in ("scripted:none", "scripted:active_evident"):
        rows = play_match(spec, att, seeds, base_env=env, scripted_sigma=0.3)
        d = pd.DataFrame(rows)
        print(spec, att, d.outcome.value_counts(normalize=True).round(4).to_dict(), flush=True)
