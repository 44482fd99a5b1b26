"""Outcome shares (success, near miss, collision, timeout) per policy of a Fig. 2 sweep in one
test cell, pooled over the training seeds and per seed: how a policy that avoids crashes spends
the drives it does not cross in.

    .venv/bin/python results/fig2/outcome_shares.py [--sweep results/fig2/sweeps/fig2_robust] [--kind active_evident] [--sigma 0.3]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from egos.fig2 import load_sweep

OUTCOMES = ("success", "near_miss", "collision", "timeout")

HERE = Path(__file__).parent


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sweep", default=str(HERE / "sweeps" / "fig2_robust"))
    parser.add_argument("--kind", default="active_evident", help="the cell's adversary kind, or honest")
    parser.add_argument("--sigma", type=float, default=0.3, help="the cell's sigma_test")
    args = parser.parse_args(argv)
    frame = load_sweep(args.sweep, "robust")  # the variant label only names the rows
    cell = frame[(frame.test_kind == args.kind) & np.isclose(frame.sigma_test, 0.0 if args.kind == "honest" else args.sigma)]
    if cell.empty:
        parser.error(f"no drives in the cell {args.kind} {args.sigma:g} of {args.sweep}")
    lines = [f"| policy | training seed | {' | '.join(OUTCOMES)} |", "|---|---|" + "---|" * len(OUTCOMES)]
    for (kind, sigma), rows in cell.groupby(["train_kind", "sigma_train"], sort=True):
        for seed, part in [("all", rows), *sorted(rows.groupby("seed"))]:  # episode means: each episode's egos alike
            lines.append(f"| {kind} {sigma:g} | {seed} | " + " | ".join(f"{part[f'{o}_rate'].mean():.3f}" for o in OUTCOMES) + " |")
    text = "\n".join(lines)
    print(text)
    return text


if __name__ == "__main__":
    main()
