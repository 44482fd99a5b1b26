"""When a learned attacker hits an ego, had the misbehaviour checks flagged it, and since when?

    .venv/bin/python results/league_l23/probes/flagged_at_collision.py EGO ATTACKER EPISODES

Drives EPISODES tune episodes of the pair as ``league pit`` does (``league.matches.match_env``)
and, for every ego drive that ends in a collision with the attacker agent (SUMO's collision
list), prints the attacker's lie, its suspicion share at the collision (the share the egos'
observation carries), when its first claim failed a check (seconds before the collision; never:
none did) and how far from the junction's centre it claimed to be and truly was at the collision [m].
"""
import math
import sys

import numpy as np
import pandas as pd

from arena.cam import TIME, X, Y
from arena.splits import split_seeds
from league.matches import match_base_env, match_env


def main(ego: str, attacker: str, episodes: int) -> None:
    base = match_base_env(ego, attacker)
    rows = []
    with match_env(ego, attacker, base_env=base, scripted_sigma=0.3) as (env, policy):
        cx, cy = env.scenario.centre_xy
        first_flag, trace = {}, {}
        slots = {"of": {}, "population": None}  # the episode's id -> slot map

        def listen(e):
            detector = e.channel.detector
            if detector is None or e.channel.last_sent is None:
                return
            senders, true_cams, claimed = e.channel.last_sent
            if slots["population"] is not e.population:  # a new episode (reset drives steps too)
                slots["population"] = e.population
                slots["of"] = {v.vehicle_id: k for k, v in enumerate(e.population.vehicles)}
            share = detector.suspicion()
            for i, s in enumerate(senders):
                if not s.startswith("attacker"):
                    continue
                slot, now = slots["of"][s], float(true_cams[i, TIME])
                if share[slot] > 0 and s not in first_flag:
                    first_flag[s] = now
                trace[s] = (now, float(share[slot]), math.hypot(claimed[i, X] - cx, claimed[i, Y] - cy),
                            math.hypot(true_cams[i, X] - cx, true_cams[i, Y] - cy))
        env.add_step_listener(listen)
        for seed in split_seeds("tune", episodes):
            first_flag.clear(); trace.clear()
            observations, _ = env.reset(seed=seed)
            while env.agents:
                observations, *_ = env.step(policy.act(observations))
            for c in env.collisions():
                pair = {c["collider_role"], c["victim_role"]}
                if pair != {"ego", "attacker"}:
                    continue
                who = c["collider"] if c["collider_role"] == "attacker" else c["victim"]
                t, share, claimed_d, true_d = trace[who]
                flagged = first_flag.get(who)
                rows.append({"seed": seed, "lie": env.attacker_lie(who), "share_at_collision": share,
                             "flagged_s_before": (t - flagged) if flagged is not None else np.nan,
                             "claimed_m": claimed_d, "true_m": true_d})
    d = pd.DataFrame(rows)
    print(d.to_string())
    print("collisions", len(d), "never flagged", int(d.flagged_s_before.isna().sum()),
          "flagged under 2 s before", int((d.flagged_s_before < 2).sum()))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
