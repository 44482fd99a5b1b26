"""The main job until the league exists: drive tests of scripted egos through honest traffic.

    python -m egos.demo [--episodes 30] [--seed 0] [--scenario cross_priority]
                        [--policies keep_speed,random] [--out runs]

Each policy drives the same seeded episodes (paired comparison). Prints a table of outcomes
(success, near miss, collision, timeout rates and mean DT, with 95 % intervals) and writes,
under ``OUT/demo-<time>/``, the resolved env config (``config.json``) and the per-episode
records (``records/``, read with ``arena.records.read_records``).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

import arena
from arena.records import interval_text, outcome_table, read_records, write_records
from egos.evaluate import run_drive_tests
from egos.policies import make_policy


def format_table(table) -> str:
    header = f"{'policy':<12} {'drives':>6} {'success':>18} {'near miss':>18} {'collision':>18} {'timeout':>18} {'mean DT':>18}"
    lines = [header, "-" * len(header)]
    for _, r in table.iterrows():
        cells = [interval_text(r[f"{o}_rate"], r[f"{o}_low"], r[f"{o}_high"], 2)
                 for o in ("success", "near_miss", "collision", "timeout")]
        cells.append(interval_text(r["mean_dt"], r["mean_dt_low"], r["mean_dt_high"], 2))
        lines.append(f"{r['policy']:<12} {r['drives']:>6} " + " ".join(f"{c:>18}" for c in cells))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=30, help="episodes per policy (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="first episode seed; episode i uses seed + i")
    parser.add_argument("--scenario", default=arena.DEFAULT_SCENARIO, choices=arena.available_scenarios())
    parser.add_argument("--policies", default="keep_speed,random", help="comma-separated scripted egos")
    parser.add_argument("--out", default="runs", help="parent folder of the run folder")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    names = [p.strip() for p in args.policies.split(",") if p.strip()]
    run = f"demo-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir = Path(args.out) / run
    records_dir = run_dir / "records"
    env = arena.parallel_env(scenario=args.scenario)
    try:
        policies = [make_policy(name, env, np.random.default_rng(args.seed)) for name in names]
    except ValueError as exc:
        env.close()
        parser.error(str(exc))
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.json").write_text(json.dumps(
        {"env": arena.config_to_dict(env.config), "policies": names, "seeds": [args.seed, args.seed + args.episodes - 1]},
        indent=2))
    seeds = [args.seed + i for i in range(args.episodes)]
    try:
        with tqdm(total=len(seeds) * len(policies), desc="drive tests", unit="episode") as progress:
            for policy in policies:
                write_records(run_drive_tests(env, policy, seeds, run=run, progress=progress), records_dir)
    finally:
        env.close()
    table = outcome_table(read_records(records_dir))
    print(f"\nDrive tests on {args.scenario}, {args.episodes} episodes per policy, "
          f"{env.config.n_egos} egos per episode (rates with 95 % intervals):\n")
    print(format_table(table))
    print(f"\nPer-episode records: {records_dir.resolve()}  (arena.records.read_records)")
    print(f"Config:              {(run_dir / 'config.json').resolve()}")
    return run_dir


if __name__ == "__main__":
    main()
