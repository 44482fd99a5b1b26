"""Teacher D and its distrust variants on the league probes' suspicion env, tune seeds: outcome shares per cell.

    .venv/bin/python results/league_l23/probes/distrust_teacher.py EPISODES SPEC [SPEC ...]
"""
import sys, json
import pandas as pd
from arena.splits import split_seeds
from league.config import load_league_config
from league.matches import play_match
cfg = load_league_config("results/league_l23/probes/p15_m1_start_lr1e-4.json")
seeds = split_seeds("tune", int(sys.argv[1]))
for spec in sys.argv[2:]:
    for att in ("scripted:none", "scripted:active_evident"):
        rows = play_match(spec, att, seeds, base_env=cfg.env, scripted_sigma=0.3)
        d = pd.DataFrame(rows)
        print(spec, att, d.outcome.value_counts(normalize=True).round(4).to_dict(), flush=True)
