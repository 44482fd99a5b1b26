"""How often the misbehaviour checks flag honest senders: the suspicion field in honest traffic.

    python scripts/suspicion_false_alarms.py [--config configs/league_suspicion.json] [--episodes 200] [--split tune]

Drives the config's env (a league config's ``env``, at sigma 0: honest traffic only) with teacher
D (``cam_trusting@D``, which ignores the field, so the drives do not depend on it) and reads the
egos' own observations: the share of ego decisions at which some slot's ``suspicion`` (the share
of that sender's CAMs that failed a plausibility check, ``arena.misbehaviour``) is above 0, the
share of ego drives with at least one such decision, the median of the largest suspicion on
those decisions, and whose CAMs were flagged: the egos' own or the other vehicles'. Every such
flag is a false alarm, since no sender lies at sigma 0. An ego that
learnt to wait for suspicious senders pays for these in honest traffic (results/league.md L16:
21 % of ego drives, every flag a crossed ego's own CAM over the speed limit; L17: none, since
the ego vType's speedDev 0).
"""
from __future__ import annotations

import argparse
import json

import numpy as np

import arena
from arena.config import EnvConfig, config_from_dict
from arena.splits import EVALUATION_SPLITS, split_seeds
from egos.policies import make_policy


def false_alarms(env_settings: dict, seeds) -> dict:
    env = arena.parallel_env(config=config_from_dict(EnvConfig, env_settings))
    fields = env.layouts["ego"].describe()["fields_per_slot"]
    if "suspicion" not in fields:
        raise SystemExit("the config's observation has no suspicion field (observation.extra_fields)")
    column = fields.index("suspicion")
    teacher = make_policy("cam_trusting@D", env, np.random.default_rng(0))
    decisions = flagged = 0
    drives, flagged_drives, peaks = set(), set(), []
    flagged_cams = {"egos": 0, "others": 0}
    try:
        for seed in seeds:
            observations, _ = env.reset(seed=int(seed))
            while env.agents:
                mine = {a: o for a, o in observations.items() if env.roles[a] == "ego"}
                for agent, observation in mine.items():
                    suspicion = np.asarray(observation).reshape(-1, len(fields))[:, column]
                    decisions += 1
                    drives.add((seed, agent))
                    if (suspicion > 0).any():
                        flagged += 1
                        flagged_drives.add((seed, agent))
                        peaks.append(float(suspicion.max()))
                observations, *_ = env.step(teacher.act(mine))
            # the episode's flagged CAMs per sender slot, split by the env's own slot roles
            # (private: the analysis needs the slot -> role map that the observation hides)
            per_slot = env.channel.detector.flagged
            flagged_cams["egos"] += int(per_slot[env._is_agent_slot].sum())
            flagged_cams["others"] += int(per_slot[~env._is_agent_slot].sum())
    finally:
        env.close()
    return {"decisions": decisions, "flagged_decisions": flagged, "drives": len(drives),
            "flagged_drives": len(flagged_drives), "median_peak": float(np.median(peaks)) if peaks else 0.0,
            "flagged_cams": flagged_cams}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default="configs/league_suspicion.json", help="a league config (its env)")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--split", choices=EVALUATION_SPLITS, default="tune")
    args = parser.parse_args(argv)
    settings = json.loads(open(args.config).read())["env"]
    if settings.get("sigma", 0.0) != 0.0:
        raise SystemExit("the config's env.sigma must be 0: this counts false alarms in honest traffic")
    result = false_alarms(settings, split_seeds(args.split, args.episodes))
    print(f"honest traffic ({args.split} split, {args.episodes} episodes, {result['drives']} ego drives): "
          f"decisions with a flagged sender {result['flagged_decisions']}/{result['decisions']} = "
          f"{result['flagged_decisions'] / result['decisions']:.3f}; drives with one {result['flagged_drives']}/"
          f"{result['drives']} = {result['flagged_drives'] / result['drives']:.3f}; median largest suspicion then "
          f"{result['median_peak']:.3f}; flagged CAMs from egos {result['flagged_cams']['egos']}, from other "
          f"vehicles {result['flagged_cams']['others']}")
    return result


if __name__ == "__main__":
    main()
