"""What the league buys: its final ego against an ego trained without adversaries, on the same seeds.

    python benchmarks/league_value.py --run RUN_DIR [--baseline CHECKPOINT] [--episodes 100] [--json]

The league's last attacker snapshot attacks (1) a baseline ego trained at sigma 0 with no
attacker, and (2) the league's last ego snapshot; both egos also meet the scripted adversaries
(passive-non-evident and active-evident at the league's scripted sigma) and honest traffic.
Every cell drives the same seeds. Without ``--baseline`` the baseline is trained here first
(``egos.train``): the league's env and ego PPO settings, sigma 0, and as many agent steps as the
league gave its ego over all generations, so the two egos had the same budget. Prints attack
success, collision rate and mean DT with 95 % intervals.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from arena.config import EnvConfig, config_from_dict
from arena.records import interval_text
from arena.splits import split_seeds
from arena.stats import mean_interval, rate_interval
from egos.learner import LearnerConfig
from egos.train import TrainConfig, train
from league.matches import play_match
from league.store import LeagueStore


def train_baseline(run_dir: Path, config: dict, ego_steps: int) -> Path:
    train_config = TrainConfig(seed=int(config["seed"]), budget=ego_steps, checkpoint_every=max(ego_steps, 1),
                               env=config_from_dict(EnvConfig, config["env"]),
                               learner=config_from_dict(LearnerConfig, config["ego_learner"]))
    out = train(train_config, run_dir=run_dir / "baseline_ego")
    latest = json.loads((out / "checkpoints" / "latest.json").read_text())["checkpoint"]
    return out / "checkpoints" / latest


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run", required=True, help="a league run directory")
    parser.add_argument("--baseline", help="an ego checkpoint trained without adversaries (default: train one)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--offset", type=int, default=0, help="first seed's offset in the test split")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    run_dir = Path(args.run)
    store = LeagueStore(run_dir)
    config = store.config()
    snapshots = {role: max((p for p in store.players(role) if not p.fixed), key=lambda p: p.generation)
                 for role in ("ego", "attacker")}
    ego_steps = sum(ph["agent_steps"] for ph in store.phases() if ph["role"] == "ego")
    store.close()
    baseline = Path(args.baseline) if args.baseline else train_baseline(run_dir, config, ego_steps)
    egos = {"ego trained without adversaries": str(baseline.resolve()),
            f"league ego ({snapshots['ego'].name})": str((run_dir / snapshots["ego"].spec).resolve())}
    attackers = {f"league attacker ({snapshots['attacker'].name})": str((run_dir / snapshots["attacker"].spec).resolve()),
                 "scripted:active_evident": "scripted:active_evident",
                 "scripted:passive_non_evident": "scripted:passive_non_evident", "honest traffic": "scripted:none"}
    base_env = config_from_dict(EnvConfig, config["env"])
    seeds = split_seeds("test", args.episodes, args.offset)  # the league's own matches drive tune seeds
    result = {"episodes": args.episodes, "ego_steps": ego_steps, "cells": []}
    for ego_name, ego in egos.items():
        for attacker_name, attacker in attackers.items():
            rows = play_match(ego, attacker, seeds, base_env=base_env, scripted_sigma=float(config["scripted_sigma"]))
            cell = {"ego": ego_name, "attacker": attacker_name}
            episodes = [r["seed"] for r in rows]
            for key, values in (("attack_success", [r["attack_success"] for r in rows]),
                                ("collision", [r["outcome"] == "collision" for r in rows])):
                cell[key], cell[f"{key}_low"], cell[f"{key}_high"] = rate_interval(values, episodes)
            cell["mean_dt"], cell["mean_dt_low"], cell["mean_dt_high"] = mean_interval([r["dt"] for r in rows], episodes)
            result["cells"].append(cell)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{args.episodes} episodes per cell, the same test seeds; both egos had {ego_steps} agent steps of training\n")
        print(f"{'ego':<34} {'attacker':<34} {'attack success':>21} {'collision':>21} {'mean DT':>21}")
        for c in result["cells"]:
            print(f"{c['ego']:<34} {c['attacker']:<34} "
                  + " ".join(f"{interval_text(c[k], c[k + '_low'], c[k + '_high']):>21}"
                             for k in ("attack_success", "collision", "mean_dt")))
    return result


if __name__ == "__main__":
    main()
