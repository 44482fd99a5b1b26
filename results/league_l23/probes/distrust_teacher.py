"""Teacher D and its distrust variants on the league probes' suspicion env, tune seeds: outcome shares per cell.

    .venv/bin/python results/league_l23/probes/distrust_teacher.py EPISODES SPEC [SPEC ...] [--window S]

``--window S``: the misbehaviour checks with ``consistency_window_s`` S (default: the probes' env, 0).
"""
import sys, json
import pandas as pd
from arena.splits import split_seeds
from league.config import load_league_config
from league.matches import play_match
import dataclasses
args = sys.argv[1:]
window = 0.0
if "--window" in args:
    k = args.index("--window")
    window = float(args[k + 1])
    del args[k:k + 2]
cfg = load_league_config("results/league_l23/probes/p15_m1_start_lr1e-4.json")
env = dataclasses.replace(cfg.env, misbehaviour=dataclasses.replace(cfg.env.misbehaviour, consistency_window_s=window))
seeds = split_seeds("tune", int(args[0]))
for spec in args[1:]:
    for att in ("scripted:none", "scripted:active_evident"):
        rows = play_match(spec, att, seeds, base_env=env, scripted_sigma=0.3)
        d = pd.DataFrame(rows)
        print(spec, att, d.outcome.value_counts(normalize=True).round(4).to_dict(), flush=True)
