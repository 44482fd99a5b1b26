"""Can an ego that sees only the plain observation resist active-evident liars at all?

    .venv/bin/python results/fig2/recipe_probe/plain_oracle.py --out results/fig2/recipe_probe/plain_oracle

The step-1 policies of Fig. 2 see the plain observation (positions, speeds, heading, blinker,
presence; no misbehaviour checks). No fine-tune recipe made step 1's pi_0.3 beat its clone, and
the robust variant's did only with a teacher that distrusts flagged senders. This probe asks
whether the plain observation carries what that teacher acts on, with the strongest learner at
hand, supervised imitation of the teacher on plenty of labelled states:

* the teacher, ``cam_trusting@D`` distrusting flagged senders within 80 m of the centre, drives
  ``--honest-episodes`` training episodes in honest traffic and ``--attacked-episodes`` against
  active-evident adversaries at sigma 0.3, on the robust warm start's env (the checks with a 1 s
  window, the flagged measure), every state labelled with its action;
* two students of the warm start's network are fitted to those labels with the warm start's own
  fit (its epochs, learning rates and action weights), from the same initial weights:
  **sighted** on the states as they are, **blind** on the same states with the suspicion field
  zeroed in every slot, which leaves exactly the plain observation's information;
* on 200 tune episodes (seeds 100,000-100,199) of honest traffic and of active-evident 0.3 the
  teacher, teacher D (the same rule without the distrust), both students (the blind one driven
  with the field zeroed) and, with ``--clone``, the robust sweep's warm start (teacher D's clone)
  drive the same episodes; per cell the collision and success rates and the paired differences
  against the clone (or teacher D), clustered by episode.

No DAgger round (the warm start has one): both students are fitted on the teacher's own states
alike, so the comparison between them is fair; each drives a little worse than a DAgger clone
would. Everything is seeded; the records go to ``OUT/records`` and the figures to
``OUT/summary.json``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import arena
from arena.records import write_records
from arena.splits import split_seeds
from arena.stats import paired_difference, rate_interval
from egos.checkpoint import greedy_actions
from egos.evaluate import run_drive_tests
from egos.learner import make_learner
from egos.policies import make_policy
from egos.pretrain import Demonstrations, EpisodeWorkers, clone, episode_seeds
from egos.warm_start import load_warm_start_config

HERE = Path(__file__).parent
TEACHER = "cam_trusting@D:distrust_suspicion=0:distrust_radius_m=80"
KIND = "active_evident"
SIGMA = 0.3


def env_at(config, sigma: float):
    """The warm start's env at adversary share ``sigma`` of the active-evident kind."""
    return dataclasses.replace(config.env, sigma=sigma,
                               adversaries=dataclasses.replace(config.env.adversaries, mix={KIND: 1.0}))


def suspicion_columns(layout: dict) -> np.ndarray:
    """The observation's indices of the suspicion field, every slot of every frame."""
    fields = layout["fields_per_slot"]
    slots = sum(layout["slots"].values())
    per_slot = len(fields)
    return np.arange(slots * layout["frame_stack"]) * per_slot + fields.index("suspicion")


def blinded(observations: np.ndarray, columns: np.ndarray) -> np.ndarray:
    out = np.array(observations, dtype=np.float32, copy=True)
    out[..., columns] = 0.0
    return out


def student_driver(name: str, policy, columns: np.ndarray | None) -> SimpleNamespace:
    """A greedy driver of ``policy``; with ``columns``, it never sees the suspicion field."""
    def act(observations):
        if columns is not None:
            observations = {agent: blinded(obs, columns) for agent, obs in observations.items()}
        return greedy_actions(policy, observations)
    return SimpleNamespace(name=name, act=act)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True)
    parser.add_argument("--warm-start", default=str(HERE / "defence" / "warm_start.json"),
                        help="the robust warm start's config: its env, network and fit")
    parser.add_argument("--honest-episodes", type=int, default=600)
    parser.add_argument("--attacked-episodes", type=int, default=600)
    parser.add_argument("--test-episodes", type=int, default=200)
    parser.add_argument("--clone", default=None, help="the robust warm start's checkpoint, driven for reference")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    config = load_warm_start_config(args.warm_start)
    gamma, reward_scale = config.learner.gamma, config.learner.ppo.reward_scale

    # the layout and two students with the same initial weights
    env = arena.parallel_env(config=env_at(config, 0.0))
    try:
        layout = env.layout.describe()
        sighted = make_learner(config.learner, env, seed=args.seed, layout=layout).policy
        blind = make_learner(config.learner, env, seed=args.seed, layout=layout).policy
    finally:
        env.close()
    columns = suspicion_columns(layout)

    rng = np.random.default_rng([args.seed, 1])
    demos: Demonstrations | None = None
    for sigma, episodes in ((0.0, args.honest_episodes), (SIGMA, args.attacked_episodes)):
        with EpisodeWorkers(config.runtime.workers, env_at(config, sigma), TEACHER, seed=args.seed, policy=sighted,
                            gamma=gamma, reward_scale=reward_scale) as workers:
            part = workers.drive(episode_seeds(rng, episodes))
        print(f"teacher at sigma {sigma:g}: {len(part.actions)} states, outcomes {part.outcomes}")
        demos = part if demos is None else demos + part
    fits = {"sighted": clone(sighted, demos, config, seed=args.seed),
            "blind": clone(blind, dataclasses.replace(demos, observations=blinded(demos.observations, columns)),
                           config, seed=args.seed)}
    print("fits:", json.dumps(fits))

    seeds = split_seeds("tune", args.test_episodes)
    rows = []
    names: list[str] = []
    for sigma in (0.0, SIGMA):
        env = arena.parallel_env(config=env_at(config, sigma))
        try:
            drivers = [make_policy(TEACHER, env, np.random.default_rng(0)),
                       make_policy("cam_trusting@D", env, np.random.default_rng(0)),
                       student_driver("sighted student", sighted, None),
                       student_driver("blind student", blind, columns)]
            if args.clone:
                drivers.append(make_policy(args.clone, env, np.random.default_rng(0)))
            names = [driver.name for driver in drivers]
            for driver in drivers:
                rows += run_drive_tests(env, driver, seeds, run="plain_oracle")
                print(f"sigma {sigma:g}: {driver.name} driven")
        finally:
            env.close()
    write_records(rows, out / "records")

    summary = {"teacher": TEACHER, "honest_episodes": args.honest_episodes, "attacked_episodes": args.attacked_episodes,
               "states": len(demos.actions), "fits": fits, "cells": {}}
    reference = names[-1] if args.clone else names[1]  # the clone, or teacher D
    for sigma in (0.0, SIGMA):
        cell = {}
        in_cell = [r for r in rows if r["sigma"] == sigma]
        by_policy: dict[str, list[dict]] = {}
        for r in in_cell:
            by_policy.setdefault(r["policy"], []).append(r)
        for policy, drives in by_policy.items():
            drives.sort(key=lambda r: (r["seed"], r["agent"]))
        base = by_policy[reference]
        for policy, drives in by_policy.items():
            assert [(r["seed"], r["agent"]) for r in drives] == [(r["seed"], r["agent"]) for r in base]
            clusters = [r["seed"] for r in drives]
            entry = {}
            for outcome in ("collision", "success", "timeout"):
                hits = [r["outcome"] == outcome for r in drives]
                rate, low, high = rate_interval(hits, clusters)
                entry[outcome] = [rate, low, high]
                if policy != reference:
                    d = paired_difference(hits, [r["outcome"] == outcome for r in base], clusters)
                    entry[f"{outcome}_minus_reference"] = [d["difference"], d["low"], d["high"]]
            cell[policy] = entry
        summary["cells"][f"{'honest' if sigma == 0 else KIND} {sigma:g}"] = cell
    summary["reference"] = reference
    summary["wall_s"] = round(time.time() - started, 1)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    for cell, policies in summary["cells"].items():
        print(f"\n{cell} ({args.test_episodes} tune episodes; paired differences against {reference})")
        for policy, e in policies.items():
            extra = "" if policy == reference else "  minus ref: collisions %+.3f [%+.3f, %+.3f], success %+.3f [%+.3f, %+.3f]" % (
                *e["collision_minus_reference"], *e["success_minus_reference"])
            print(f"  {policy:60s} collisions {e['collision'][0]:.3f}  success {e['success'][0]:.3f}  "
                  f"timeouts {e['timeout'][0]:.3f}{extra}")
    print(f"wall {summary['wall_s']} s")
    return summary


if __name__ == "__main__":
    main()
