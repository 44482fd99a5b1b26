"""One drive of a league ego, printed every ``--every`` decisions (0.5 s each): each ego's action
(0 speed up, 1 keep, 2 slow down) and every vehicle's SUMO position [m], speed [m/s] and edge. L43
quotes P33 ego@g1 on tune seed 100,016 (ego_0 on E_S times out; control (a) crosses at 33.7 s);
results/league.md's "Where it stands" quotes P33 seed 1's ego@g2 on test seeds 982 (honest) and
860 (``--attacker scripted:active_evident``), the two drives that failed L44's checks.

    .venv/bin/python results/league_l43/trace_drive.py RUN_DIR checkpoints/ego@g1 100016
    .venv/bin/python results/league_l43/trace_drive.py RUN_DIR checkpoints/ego@g2 982 --every 1
    .venv/bin/python results/league_l43/trace_drive.py RUN_DIR checkpoints/ego@g2 860 --every 1 \
        --attacker scripted:active_evident

RUN_DIR is a league run folder (its config.json and checkpoints). P33's runs are under the
ignored runs/ (runs/l34p/p33_s0/league-20261224-224840, runs/l34p/p33_s1/league-20261224-203620);
their config names ``ego_teacher_g0``,
which main's ``league.config`` no longer knows and which no drive reads, so it is dropped here.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import libsumo

from league.config import load_league_config
from league.matches import match_env
from league.players import HONEST


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("ego", help="the ego's checkpoint folder, relative to RUN_DIR")
    parser.add_argument("seed", type=int)
    parser.add_argument("--attacker", default=HONEST, help=f"the other side (league.players), default {HONEST}")
    parser.add_argument("--every", type=int, default=10, help="print every N-th decision")
    args = parser.parse_args(argv)
    settings = json.loads((args.run_dir / "config.json").read_text())
    settings.pop("ego_teacher_g0", None)  # training only (see the docstring)
    config = load_league_config(None, settings)
    with match_env(args.ego, args.attacker, base_env=config.env, scripted_sigma=config.scripted_sigma,
                   root=args.run_dir) as (env, policy):
        observations, _ = env.reset(seed=args.seed)
        decision, finals = 0, {}
        while env.agents:
            actions = policy.act(observations)
            if decision % args.every == 0:
                cars = " ".join(f"{v}:({x:.1f},{y:.1f}) {libsumo.vehicle.getSpeed(v):.1f} {libsumo.vehicle.getRoadID(v)}"
                                for v in libsumo.vehicle.getIDList()
                                for x, y in [libsumo.vehicle.getPosition(v)])
                print(decision, {a: int(actions[a]) for a in sorted(actions)}, cars)
            observations, _, terminations, truncations, infos = env.step(actions)
            finals.update({a: (infos[a].get("outcome"), infos[a].get("collision_partner"))
                           for a in infos if terminations[a] or truncations[a]})
            decision += 1
        print("outcomes:", finals)


if __name__ == "__main__":
    main()
