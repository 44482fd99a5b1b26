"""L31's honest-traffic table from the committed records: each ego's collision and success rate on
the same 1,000 tune drives (seeds 100,200-100,699), and each against its league seed's weight-0.3
control (a), paired drive by drive.

    .venv/bin/python results/league_l31/honest_table.py
"""
from pathlib import Path

from arena.records import read_records
from arena.stats import paired_difference, rate_interval

HERE = Path(__file__).parent


def main() -> None:
    for seed in (0, 1):
        frames = [read_records(HERE / f"honest_w03_s{seed}" / "records")]
        w1 = HERE / f"honest_w1_s{seed}" / "records"
        if w1.exists():
            frame = read_records(w1)
            frame["policy"] = "control_honest_w1"
            frames.append(frame)
        print(f"league seed {seed}")
        for frame in frames:
            for policy, drives in frame.groupby("policy"):
                drives = drives.sort_values(["seed", "agent"])
                rate, low, high = rate_interval(drives.outcome == "collision", drives.seed)
                success = (drives.outcome == "success").mean()
                print(f"  {policy:22s} drives {len(drives):5d}  collisions {rate:.3f} [{low:.3f}, {high:.3f}]  success {success:.3f}")
        base = frames[0][frames[0].policy == "control_honest@g2"].sort_values(["seed", "agent"])
        for frame in frames:
            for policy, drives in frame.groupby("policy"):
                if policy == "control_honest@g2":
                    continue
                drives = drives.sort_values(["seed", "agent"])
                assert list(drives.seed) == list(base.seed) and list(drives.agent) == list(base.agent)
                d = paired_difference(list(drives.outcome == "collision"), list(base.outcome == "collision"), list(drives.seed))
                print(f"  {policy} minus control (a) at 0.3, collisions: {d['difference']:+.3f} [{d['low']:+.3f}, {d['high']:+.3f}]")


if __name__ == "__main__":
    main()
