"""Where a fine-tuned control (a) leaves its clone and its teacher before an honest collision
(L34's diagnostic; tune seeds only).

    .venv/bin/python results/league_l34/divergence.py CONTROL_CHECKPOINT RECORDS_FOLDER [--window-s 5]

For every drive in which the control collided (read from its honest records on L31's tune drives,
e.g. ``results/league_l33/honest_lr3e-5_s0``), the episode is driven again with the control (the
same seed gives the same episode; checked: the same ego collides) and, at each of that ego's
decisions, the clone (``zoo/suspicion_clone_m1``, where every P29 control starts) and the cloning
teacher are asked what they would do in the control's place, on the control's observation. Printed:
per collision, the share of the last ``--window-s`` seconds of decisions in which the control
chose a faster action than the teacher and than the clone, and the same shares over every decision
of the drives that crossed cleanly in those episodes, for comparison. A control that crashes
where its teacher would have braked shows high shares before its collisions; a control that
crashes where the teacher would have done the same shows low ones (it reached states the clone
avoided, and there the teacher is no guide).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import arena
from arena.records import read_records
from egos.policies import env_settings, make_policy

CLONE = "zoo/suspicion_clone_m1"
TEACHER = "cam_trusting@D:distrust_suspicion=0:distrust_radius_m=300"
SPEED = {0: 1, 1: 0, 2: -1}  # speed up / keep / slow down, as a signed speed change


def drive(env, control, others, seed: int) -> tuple[dict, dict]:
    """One episode with ``control`` driving; per ego its decisions [(control, *others' actions)]
    and its final info."""
    observations, _ = env.reset(seed=seed)
    decisions, finals = {a: [] for a in env.agents}, {}
    while env.agents:
        chosen = control.act(observations)
        asked = [policy.act(observations) for policy in others]
        for agent in chosen:
            decisions[agent].append((chosen[agent], *(a[agent] for a in asked)))
        observations, _, terminations, truncations, infos = env.step(chosen)
        finals.update({a: infos[a] for a in infos if terminations[a] or truncations[a]})
    return decisions, finals


def faster_share(decisions: list[tuple[int, ...]], other: int) -> float:
    """Share of ``decisions`` in which the control's action was faster than policy ``other``'s."""
    return float(np.mean([SPEED[d[0]] > SPEED[d[other]] for d in decisions])) if decisions else float("nan")


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("control")
    parser.add_argument("records")
    parser.add_argument("--window-s", type=float, default=5.0)
    args = parser.parse_args(argv)
    frame = read_records(Path(args.records) / "records")
    assert frame.policy.nunique() == 1, "one ego's records"
    crashes = frame[frame.outcome == "collision"]
    env = arena.parallel_env(**env_settings(args.control), sigma=0.0)
    try:
        rng = np.random.default_rng(0)
        control = make_policy(args.control, env, rng)
        teacher, clone = make_policy(TEACHER, env, rng), make_policy(CLONE, env, rng)
        window = int(round(args.window_s / env.config.decision_interval_s))
        before, clean = [], []
        for row in crashes.itertuples():
            decisions, finals = drive(env, control, [teacher, clone], int(row.seed))
            assert finals[row.agent]["outcome"] == "collision", f"seed {row.seed}: the episode did not repeat"
            last = decisions[row.agent][-window:]
            before.append((faster_share(last, 1), faster_share(last, 2)))
            clean += [d for a, f in finals.items() if f["outcome"] == "success" for d in decisions[a]]
            print(f"seed {row.seed} {row.agent} ({row.route}, hit {row.collision_partner_kind}): last {len(last)} "
                  f"decisions faster than the teacher in {before[-1][0]:.2f}, than the clone in {before[-1][1]:.2f}")
    finally:
        env.close()
    out = {"collisions": len(before),
           "before_collision_faster_than_teacher": float(np.mean([b[0] for b in before])),
           "before_collision_faster_than_clone": float(np.mean([b[1] for b in before])),
           "clean_faster_than_teacher": faster_share(clean, 1), "clean_faster_than_clone": faster_share(clean, 2)}
    print(f"{out['collisions']} collisions: in their last {args.window_s:g} s the control chose a faster action than "
          f"the teacher in {out['before_collision_faster_than_teacher']:.2f} of its decisions and than the clone in "
          f"{out['before_collision_faster_than_clone']:.2f}; over the clean crossings of those episodes "
          f"{out['clean_faster_than_teacher']:.2f} and {out['clean_faster_than_clone']:.2f}")
    return out


if __name__ == "__main__":
    main()
