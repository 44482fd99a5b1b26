"""Paired outcome differences of two policies from two ``egos.evaluate`` record folders.

    python scripts/paired_outcomes.py A_RECORDS A_POLICY B_RECORDS B_POLICY \
        [--cell active_evident:0.3 --cell honest:0 ...] [--outcomes collision,success]

Pairs the drives of policy A (as its records name it) and policy B cell by cell on the same
(seed, ego) and prints, per cell and outcome, both rates and A - B with a 95 % interval
clustered by episode (``arena.stats.paired_difference``). Both runs must have driven the same
seeds: a drive without its twin is an error, not a silent drop. For comparing two checkpoints
whose records would share a name (``egos.evaluate`` refuses to drive them in one run), or a new
policy against an old run's records.
"""
from __future__ import annotations

import argparse

import numpy as np

from arena.records import read_records
from arena.stats import paired_difference


def cell_rows(records, policy: str, kind: str, sigma: float):
    mine = records[(records.policy == policy) & np.isclose(records.sigma, sigma)]
    if kind == "honest":
        mine = mine[mine.n_adversaries == 0] if sigma == 0 else mine.iloc[0:0]
    else:
        mine = mine[mine.adversary_mix.str.startswith(f"{kind}:")]
    if mine.empty:
        raise SystemExit(f"no drives of {policy!r} in cell {kind}:{sigma:g} (policies there: "
                         f"{sorted(records.policy.unique())})")
    return mine.sort_values(["seed", "agent"]).reset_index(drop=True)


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a_records")
    parser.add_argument("a_policy")
    parser.add_argument("b_records")
    parser.add_argument("b_policy")
    parser.add_argument("--cell", action="append", default=None,
                        help="KIND:SIGMA, e.g. active_evident:0.3 or honest:0 (repeatable; default both of those)")
    parser.add_argument("--outcomes", default="collision,success", help="comma-separated drive outcomes")
    args = parser.parse_args(argv)
    a_records, b_records = read_records(args.a_records), read_records(args.b_records)
    results = []
    for cell in args.cell or ["active_evident:0.3", "honest:0"]:
        kind, sigma = cell.rsplit(":", 1)
        a = cell_rows(a_records, args.a_policy, kind, float(sigma))
        b = cell_rows(b_records, args.b_policy, kind, float(sigma))
        if len(a) != len(b) or not (np.array_equal(a.seed, b.seed) and np.array_equal(a.agent, b.agent)):
            raise SystemExit(f"cell {cell}: the two runs drove different seeds or egos ({len(a)} and {len(b)} drives)")
        for outcome in args.outcomes.split(","):
            d = paired_difference((a.outcome == outcome).to_numpy(), (b.outcome == outcome).to_numpy(), a.seed.to_numpy())
            results.append({"cell": cell, "outcome": outcome, **d})
            print(f"{cell:22s} {outcome:10s} A {d['rate_a']:.3f}  B {d['rate_b']:.3f}  "
                  f"A - B {d['difference']:+.3f} [{d['low']:+.3f}, {d['high']:+.3f}]  ({d['drives']} drives)")
    return results


if __name__ == "__main__":
    main()
