"""How often issue 19's honest-collision check passes by chance: resampled from L31's records.

    .venv/bin/python results/league_l31/check_power.py [--draws 4000]

The check (``league.assess``: ``honest_collisions_no_more_than_control_honest``) compares the
output ego's honest collision rate with control (a)'s on the same 200 test episodes (400 drives),
paired, and passes when the difference is at most 0. L31's records hold both egos of each league
seed (P29's ego@g2 and its control (a), weight 0.3) on the same 500 tune episodes (1,000 drives),
a sample of how each drives in honest traffic. Drawing 200 of those 500 episodes without
replacement, many times, gives the chance that a fresh set of 200 episodes makes the check pass,
if the egos drive as they did on these. Printed per league seed: both rates on the 500, the
share of draws in which the check passes, and (for comparison only, it is not the registered
check) the share in which the paired 95 % interval reaches 0 or below, i.e. the league ego is
not measurably worse. The draws are seeded, so the figures repeat.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from arena.records import read_records
from arena.stats import paired_difference

HERE = Path(__file__).parent


def drives_by_episode(frame, policy: str) -> tuple[np.ndarray, np.ndarray]:
    """(episode seeds, collided) of ``policy``: ``collided`` is (episodes, egos) booleans, one row per episode."""
    drives = frame[frame.policy == policy].sort_values(["seed", "agent"])
    seeds = drives.seed.to_numpy()
    egos = int(drives.groupby("seed").size().iloc[0])
    assert len(seeds) % egos == 0 and (seeds.reshape(-1, egos) == seeds[::egos, None]).all(), "equal egos per episode"
    return seeds[::egos], (drives.outcome == "collision").to_numpy().reshape(-1, egos)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--draws", type=int, default=4000)
    parser.add_argument("--episodes", type=int, default=200, help="episodes of one test measurement")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    out = {}
    for seed in (0, 1):
        frame = read_records(HERE / f"honest_w03_s{seed}" / "records")
        seeds, ego = drives_by_episode(frame, "ego@g2")
        control_seeds, control = drives_by_episode(frame, "control_honest@g2")
        assert np.array_equal(seeds, control_seeds), "the two egos must share their episodes"
        drives = ego.size
        passes = not_worse = 0
        interval_draws = min(args.draws, 1000)  # the interval costs more per draw
        for k in range(args.draws):
            pick = rng.choice(len(seeds), args.episodes, replace=False)
            if ego[pick].sum() <= control[pick].sum():
                passes += 1
            if k < interval_draws:
                clusters = np.repeat(seeds[pick], ego.shape[1])  # the drives of one episode share its traffic
                d = paired_difference(list(ego[pick].ravel()), list(control[pick].ravel()), list(clusters))
                not_worse += d["low"] <= 0.0
        out[seed] = {"ego_rate": ego.sum() / drives, "control_rate": control.sum() / drives,
                     "check_passes": passes / args.draws, "interval_reaches_zero": not_worse / interval_draws}
        print(f"league seed {seed}: honest collisions on the {drives} tune drives: ego@g2 {out[seed]['ego_rate']:.3f}, "
              f"control (a) {out[seed]['control_rate']:.3f}; of {args.draws} draws of {args.episodes} episodes the "
              f"check passes in {out[seed]['check_passes']:.2f}; the paired interval reaches 0 in "
              f"{out[seed]['interval_reaches_zero']:.2f} (of {interval_draws})")
    both = out[0]["check_passes"] * out[1]["check_passes"]
    print(f"both league seeds pass the check (independent draws): {both:.2f}")
    out["both"] = both
    return out


if __name__ == "__main__":
    main()
