"""Drive tests of an ego policy against adversaries at given sigma values.

    python -m egos.evaluate --policy cam_trusting|cam_trusting@D|keep_speed|random|sumo_driver|CHECKPOINT \\
        --sigma 0,0.1,0.3,0.5 --kinds passive_non_evident,active_evident --episodes 200 [--split test|tune] \\
        [--offset 0] [--scenario ...] [--ego-arms N,S] [--max-episode-s 90] [--out runs]

Every policy drives every cell (adversary kind, sigma_test) on the same seeds (the split's
seeds from ``--offset``, ``arena.splits``; default the test split), so all comparisons are
paired; sigma = 0 is one honest cell. Choose recipes on ``--split tune``; report on test.
Prints per policy and cell the collision, near-miss, success and timeout rates (Wilson
intervals clustered by episode, ``arena.stats``) and mean DT with 95 % intervals,
and writes under ``OUT/evaluate-<time>/``: per-episode records (``arena.records``, one call to
read), the resolved settings, and the sigma_train x sigma_test tables (``egos.tables``:
``tables.md`` and heatmaps). A CAM-trusting variant is named with its parameters, e.g.
``--policy cam_trusting:margin_s=3:headway_s=2:right_of_way=true`` (``egos.policies``).
``--max-episode-s`` drives with another time limit than the drive test's 60 s (a diagnostic:
does an ego that times out cross later, or never?).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

import arena
from arena.registry import require_visible_attacks
from arena.records import episode_records, interval_text, outcome_table, read_records, write_records
from arena.splits import EVALUATION_SPLITS, split_seeds
from egos.policies import POLICIES, env_settings, make_policy, record_name
from egos.tables import cell_of, write_tables
from egos.threads import torch_threads


def run_drive_tests(env, policy, seeds: list[int], *, run: str, progress: tqdm | None = None,
                    sigma_train: float = float("nan")) -> list[dict]:
    """Run one episode per seed with ``policy``; returns the per-ego records.

    It drives on one torch thread (restored after): a learned ego's forward pass is tiny, and a
    second thread that spins against SUMO or another run on the other core costs ~10x
    (measured: 3 s per episode; in 2026-12-18's `league pit` beside another run, 5 s per
    episode with two threads)."""
    rows = []
    with torch_threads(1):
        for episode, seed in enumerate(seeds):
            observations, _ = env.reset(seed=seed)
            finals = {}
            while env.agents:
                observations, _, terminations, truncations, infos = env.step(policy.act(observations))
                finals.update({a: infos[a] for a in infos if terminations[a] or truncations[a]})
            rows += episode_records(env, finals, run=run, policy=policy.name, seed=seed, episode=episode,
                                    sigma_train=sigma_train)
            if progress is not None:
                progress.update(1)
    return rows


def cells(sigmas: list[float], kinds: list[str]) -> list[tuple[str, float]]:
    """(kind, sigma) cells: one honest cell for sigma 0, then every kind at every sigma > 0."""
    out = [("honest", 0.0)] if 0.0 in sigmas else []
    return out + [(kind, sigma) for kind in kinds for sigma in sigmas if sigma > 0.0]


def sigma_train_of(policy_name: str) -> float:
    """The sigma a checkpoint trained at (NaN for a scripted policy)."""
    from egos.checkpoint import read_meta

    if (Path(policy_name) / "meta.json").is_file():
        return float(read_meta(policy_name)["config"]["env"]["sigma"])
    return float("nan")


def evaluate(policies: list[str], sigmas: list[float], kinds: list[str], seeds: list[int], *,
             scenario: str = arena.DEFAULT_SCENARIO, records_dir: str | Path, run: str,
             named_parts: bool = False, ego_arms: tuple[str, ...] | None = None,
             max_episode_s: float | None = None, attack: str | None = None) -> list[dict]:
    """Drive every policy through every (kind, sigma) cell on ``seeds``; append the records.

    With ``named_parts`` each cell's records go to a part named after the cell, so driving a
    cell again (a resumed sweep) replaces its records instead of adding a second copy.
    ``ego_arms`` restricts the arms the egos start on (e.g. the minor road), as EnvConfig.ego_arms.
    ``max_episode_s`` [s] replaces every env's time limit (EnvConfig.max_episode_s): drives with a
    longer limit than the drive test's tell an ego that is slow from one that is stuck.
    ``attack`` gives every adversary this one CAM attack instead of its kind's mix ("none": they
    tell the truth and harm only by how they drive), so the harm of each lie can be measured
    against the same seeds' truthful adversaries, drive by drive.
    """
    recorded_as: dict[str, str] = {}
    plan = []
    for name in policies:
        needs = env_settings(name)  # checks the policy name or checkpoint
        label = record_name(name)  # records are grouped by name, so two policies must not share one
        if label in recorded_as:
            raise ValueError(f"policies {recorded_as[label]!r} and {name!r} would both be recorded as {label!r}; "
                             "drive them in separate runs")
        recorded_as[label] = name
        for kind, sigma in cells(sigmas, kinds):
            settings = {"scenario": scenario, **needs, "sigma": sigma}
            if ego_arms is not None:
                settings["ego_arms"] = tuple(ego_arms)
            if max_episode_s is not None:
                settings["max_episode_s"] = max_episode_s
            if kind != "honest":
                settings["adversaries"] = {"mix": {kind: 1.0}}
                if attack is not None:
                    settings["adversaries"]["attacks"] = {kind: {} if attack == "none" else {attack: 1.0}}
            config = arena.make_config(**settings)  # validates sigma, names and keys before any driving
            if "observation" in needs:  # a policy that reads the observation (a checkpoint, cam_trusting)
                require_visible_attacks(config)  # sees every lie of the cell
            plan.append((name, kind, sigma, settings))
    # one torch thread while driving: see run_drive_tests
    with torch_threads(1), tqdm(total=len(plan) * len(seeds), desc="drive tests", unit="episode") as progress:
        for name, kind, sigma, settings in plan:
            env = arena.parallel_env(**settings)
            try:
                policy = make_policy(name, env, np.random.default_rng(seeds[0]))
                rows = run_drive_tests(env, policy, seeds, run=run, progress=progress, sigma_train=sigma_train_of(name))
            finally:
                env.close()
            part = hashlib.sha1(f"{name}|{kind}|{sigma:g}|{seeds[0]}|{len(seeds)}|{attack}".encode()).hexdigest() \
                if named_parts else None
            write_records(rows, records_dir, part=part)
    return [dict(policy=n, kind=k, sigma=s, settings=c) for n, k, s, c in plan]


def format_cells(table) -> str:
    width = max([28, *(len(name) for name in table["policy"])])  # checkpoint names differ only at the end
    columns = ("collision", "near_miss", "success", "timeout", "mean_dt")
    header = (f"{'policy':<{width}} {'adversaries':<20} {'sigma':>5} {'split':>5} {'drives':>6} "
              + " ".join(f"{c.replace('_', ' '):>21}" for c in columns))
    lines = [header, "-" * len(header)]
    for _, r in table.iterrows():
        cells = [interval_text(r[f"{c}_rate" if c != "mean_dt" else c], r[f"{c}_low"], r[f"{c}_high"]) for c in columns]
        lines.append(f"{r['policy']:<{width}} {r['cell']:<20} {r['sigma']:>5.2f} {r['split']:>5} {r['drives']:>6} "
                     + " ".join(f"{c:>21}" for c in cells))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", default="cam_trusting",
                        help=f"comma-separated: {list(POLICIES)}, a cam_trusting variant "
                             "(cam_trusting:margin_s=3:right_of_way=true) or checkpoint folders (egos.train)")
    parser.add_argument("--sigma", default="0,0.3", help="comma-separated sigma_test values in [0, 1]")
    parser.add_argument("--kinds", default="passive_non_evident,active_evident",
                        help="comma-separated adversary kinds (arena.registry.adversary_kinds())")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per cell")
    parser.add_argument("--split", default="test", choices=EVALUATION_SPLITS,
                        help="seed split (arena.splits): choose recipes on tune, report on test (default)")
    parser.add_argument("--offset", type=int, default=0,
                        help="first seed's offset in the split; the same seeds for every policy and cell")
    parser.add_argument("--scenario", default=arena.DEFAULT_SCENARIO, choices=arena.available_scenarios())
    parser.add_argument("--ego-arms", default=None,
                        help="comma-separated arms the egos start on, e.g. N,S (cross_priority's minor road); default any")
    parser.add_argument("--max-episode-s", type=float, default=None,
                        help="time limit of each drive [s] (default: the env's, 60 s); a longer one tells slow from stuck")
    parser.add_argument("--attack", default=None,
                        help="one CAM attack for every adversary instead of its kind's mix (adversaries.attacks); "
                             "'none': they tell the truth")
    parser.add_argument("--out", default="runs")
    args = parser.parse_args(argv)
    try:
        sigmas = [float(v) for v in args.sigma.split(",") if v.strip()]
    except ValueError:
        parser.error(f"--sigma: not a list of numbers: {args.sigma!r}")
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    policies = [p.strip() for p in args.policy.split(",") if p.strip()]
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    run = f"evaluate-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir = Path(args.out) / run
    records_dir = run_dir / "records"
    try:
        seeds = split_seeds(args.split, args.episodes, args.offset)
    except ValueError as exc:
        parser.error(str(exc))
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        ego_arms = None if args.ego_arms is None else tuple(a.strip() for a in args.ego_arms.split(",") if a.strip())
        plan = evaluate(policies, sigmas, kinds, seeds, scenario=args.scenario, records_dir=records_dir, run=run,
                        ego_arms=ego_arms, max_episode_s=args.max_episode_s, attack=args.attack)
    except ValueError as exc:  # a bad policy, sigma, kind or key: one clear message
        parser.error(str(exc))
    (run_dir / "config.json").write_text(json.dumps(
        {"policies": policies, "split": args.split, "seeds": [seeds[0], seeds[-1]], "attack": args.attack,
         "cells": [{**p, "settings": arena.config_to_dict(arena.make_config(**p["settings"]))} for p in plan]},
        indent=2))
    records = read_records(records_dir)
    records["cell"] = cell_of(records)
    table = outcome_table(records, by=["policy", "cell", "sigma"])
    lie = "" if args.attack is None else f", every adversary's CAM attack: {args.attack}"
    print(f"\nDrive tests on {args.scenario}{lie}, {args.episodes} episodes per cell ({args.split} split, seeds "
          f"{seeds[0]}-{seeds[-1]}), {records['agent'].nunique()} egos per episode (95 % intervals clustered by "
          f"episode):\n")
    print(format_cells(table))
    tables = write_tables(records, run_dir)
    print(f"\nsigma tables: {tables.resolve()} (and mean_dt.png, collision_rate.png, near_miss_rate.png)")
    print(f"Per-episode records: {records_dir.resolve()}  (arena.records.read_records)")
    return run_dir


if __name__ == "__main__":
    main()
