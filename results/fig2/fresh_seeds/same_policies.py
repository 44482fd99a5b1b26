"""Whether a sweep folder's policies are those behind a committed table: each training seed's
pi_0.3 (active-evident) drives the first test seeds of the table again, at active-evident 0.3,
and its records must be the committed ones, drive by drive.

    .venv/bin/python results/fig2/fresh_seeds/same_policies.py SWEEP_DIR \\
        [--committed results/fig2/sweeps/fig2_robust] [--episodes 10]

SWEEP_DIR holds the trained pieces (``s<seed>-pi-.../checkpoints``) of the sweep whose records
were committed. Exits 1, naming the policy and the first drive that differs, if any does.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from arena.config import config_from_dict
from arena.records import first_difference, read_records
from arena.splits import split_seeds
from egos.evaluate import evaluate
from egos.sweep import SweepConfig

COMPARED = ["seed", "agent", "route", "outcome", "dt", "min_ttc_s", "min_gap_m", "crossing_time_s", "collision_partner"]
"""What each drive is compared on: everything the drive test and the tables read."""


def differences(sweep_dir: Path, committed: Path, episodes: int, kind: str = "active_evident",
                sigma: float = 0.3) -> list[str]:
    """One line per compared policy whose fresh drives differ from the committed ones (empty: all the same)."""
    policies = json.loads((committed / "policies.json").read_text())
    sweep = config_from_dict(SweepConfig, json.loads((committed / "config.json").read_text()))
    records = read_records(committed / "records")
    seeds = split_seeds(sweep.eval_split, episodes, sweep.eval_offset)
    chosen = [p for p in policies if p["train_kind"] == kind and abs(p["sigma_train"] - sigma) < 1e-9]
    if not chosen:
        raise SystemExit(f"{committed}: no policy trained against {kind} at {sigma:g}")
    problems = []
    for pi in chosen:
        mine = records[(records.policy == pi["policy"]) & (records.sigma == sigma)
                       & (records.adversary_mix == f"{kind}:1") & records.seed.isin(seeds)]
        with tempfile.TemporaryDirectory() as tmp:
            evaluate([str(sweep_dir / pi["checkpoint"])], [sigma], [kind], seeds, scenario=sweep.train.env.scenario,
                     records_dir=Path(tmp) / "records", run="same_policies")
            again = read_records(Path(tmp) / "records")
        first = first_difference(mine, again, COMPARED)
        if len(mine) != sweep.train.env.n_egos * episodes or first is not None:
            first = len(mine) if first is None else first
            problems.append(f"{pi['policy']}: drive {first} differs ({len(mine)} committed drives, {len(again)} again)")
        else:
            print(f"{pi['policy']}: {len(mine)} drives on seeds {seeds[0]}-{seeds[-1]}, the same as committed")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir", type=Path)
    parser.add_argument("--committed", type=Path, default=Path("results/fig2/sweeps/fig2_robust"))
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args(argv)
    problems = differences(args.sweep_dir, args.committed, args.episodes)
    for line in problems:
        print(line)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
