"""How often issue 20's acceptance figure would hold by chance: resampled from the committed records.

    .venv/bin/python results/fig2/acceptance_power.py [--draws 4000] [--variant robust]

The figure (``egos.fig2.acceptance``) holds when step 1's pi_0.3 (``--variant robust``: step 4's) collides with active-evident
adversaries at sigma 0.3 at most half as often as its pi_0 (the ratio of the means over the three
training seeds and 200 test episodes), the paired interval lies below 0, and pi_0.3's honest
success is at least pi_0's minus 0.03. On the committed test records it fails on the ratio alone
(0.505). This script asks how much of that is the draw of episodes and training seeds:

* **fresh test episodes**: the three trained seeds' policies as they are, 200 episodes drawn with
  replacement from the 200 measured (a bootstrap of the test set), many times;
* **fresh training seeds too**: the training seeds drawn with replacement as well (a crossed
  bootstrap, the same resampling as the intervals of ``egos.fig2``), for a rerun of the whole
  experiment with new seeds.

Each draw keeps the pairing (the same episodes and seeds for pi_0.3 and pi_0) and applies the
ratio and the honest clause; the paired interval is not recomputed per draw (it lies far below 0
on the records, -0.125 [-0.177, -0.074]). The draws are seeded, so the figures repeat.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from egos.fig2 import HEADLINE_SIGMA, KINDS, load_sweep, value_table

HERE = Path(__file__).parent


def tables(folder: Path, variant: str = "plain") -> dict[str, np.ndarray]:
    """Training seeds x test episodes of the four quantities the figure compares."""
    rows = load_sweep(folder, variant)
    kind, s = KINDS[0], HEADLINE_SIGMA
    out = {"hits_pi03": value_table(rows, variant, kind, s, kind, s, "collision_rate"),
           "hits_pi0": value_table(rows, variant, "honest", 0.0, kind, s, "collision_rate"),
           "honest_pi03": value_table(rows, variant, kind, s, "honest", 0.0, "success_rate"),
           "honest_pi0": value_table(rows, variant, "honest", 0.0, "honest", 0.0, "success_rate")}
    seeds, episodes = out["hits_pi03"].index, out["hits_pi03"].columns
    for name, table in out.items():
        assert table.index.equals(seeds) and table.columns.equals(episodes), f"{name}: the seeds and episodes must match"
        assert not table.isna().any().any(), f"{name}: every episode measured"
    return {name: table.to_numpy() for name, table in out.items()}


def holds(t: dict[str, np.ndarray], seeds: np.ndarray, episodes: np.ndarray) -> tuple[bool, bool, float]:
    """(the ratio clause, the honest clause, the ratio) on the chosen rows and columns."""
    pick = {name: table[np.ix_(seeds, episodes)] for name, table in t.items()}
    ratio = pick["hits_pi03"].mean() / pick["hits_pi0"].mean()
    honest = pick["honest_pi03"].mean() - pick["honest_pi0"].mean()
    return bool(ratio <= 0.5), bool(honest >= -0.03), float(ratio)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--draws", type=int, default=4000)
    parser.add_argument("--sweep", default=None, help="the sweep's folder (default: the committed records of --variant)")
    parser.add_argument("--variant", choices=("plain", "robust"), default="plain",
                        help="plain: step 1's pi_0.3 (the default); robust: step 4's")
    args = parser.parse_args(argv)
    t = tables(Path(args.sweep or HERE / "sweeps" / f"fig2_{args.variant}"), args.variant)
    n_seeds, n_episodes = t["hits_pi03"].shape
    all_seeds, all_episodes = np.arange(n_seeds), np.arange(n_episodes)
    ratio_clause, honest_clause, ratio = holds(t, all_seeds, all_episodes)
    print(f"on the records ({n_seeds} training seeds x {n_episodes} test episodes): ratio {ratio:.3f}, "
          f"ratio clause {'holds' if ratio_clause else 'fails'}, honest clause {'holds' if honest_clause else 'fails'}")
    rng = np.random.default_rng(0)
    out = {"ratio": ratio}
    for name, resample_seeds in (("fresh test episodes", False), ("fresh training seeds too", True)):
        counts = np.zeros(3)
        ratios = np.empty(args.draws)
        for k in range(args.draws):
            seeds = rng.integers(0, n_seeds, n_seeds) if resample_seeds else all_seeds
            episodes = rng.integers(0, n_episodes, n_episodes)
            r, h, ratios[k] = holds(t, seeds, episodes)
            counts += (r, h, r and h)
        shares = counts / args.draws
        low, high = np.quantile(ratios, [0.025, 0.975])
        out[name] = {"ratio_clause": shares[0], "honest_clause": shares[1], "both": shares[2],
                     "ratio_95": [float(low), float(high)]}
        print(f"{name}, {args.draws} draws: the ratio clause holds in {shares[0]:.2f}, the honest clause in "
              f"{shares[1]:.2f}, both in {shares[2]:.2f}; the ratio's central 95 % {low:.3f}-{high:.3f}")
    return out


if __name__ == "__main__":
    main()
