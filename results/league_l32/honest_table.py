"""L32's honest-traffic table from the committed records: the remade clone and, per league seed,
the two weight-1.0 controls (a) on L31's 1,000 tune drives (seeds 100,200-100,699), and the
demonstrations arm minus the baseline, paired drive by drive.

    .venv/bin/python results/league_l32/honest_table.py
"""
from pathlib import Path

from arena.records import read_records
from arena.stats import paired_difference, rate_interval

HERE = Path(__file__).parent
ARMS = {"base": "weight 1.0, rollout states only (L31's)", "ctlA": "weight 1.0 and the clone's demonstrations"}


def drives(folder: str):
    frame = read_records(HERE / folder / "records")
    assert frame.policy.nunique() == 1, folder
    return frame.sort_values(["seed", "agent"]).reset_index(drop=True)


def line(name: str, frame) -> str:
    rate, low, high = rate_interval(frame.outcome == "collision", frame.seed)
    return f"| {name} | {len(frame)} | {rate:.3f} [{low:.3f}, {high:.3f}] | {(frame.outcome == 'success').mean():.3f} |"


def main() -> str:
    lines = ["| ego | drives | honest collisions | honest success |", "|---|---|---|---|",
             line("the remade clone (the start)", drives("honest_clone"))]
    paired = []
    for seed in (0, 1):
        arms = {arm: drives(f"honest_{arm}_s{seed}") for arm in ARMS}
        lines += [line(f"league seed {seed}, control (a): {label}", arms[arm]) for arm, label in ARMS.items()]
        a, b = arms["ctlA"], arms["base"]
        assert a.seed.equals(b.seed) and a.agent.equals(b.agent) and a.route.equals(b.route), "the same drives"
        d = paired_difference(list(a.outcome == "collision"), list(b.outcome == "collision"), list(a.seed))
        paired.append(f"league seed {seed}: demonstrations minus baseline, collisions {d['difference']:+.3f} "
                      f"[{d['low']:+.3f}, {d['high']:+.3f}] (McNemar p {d['mcnemar_p']:.2g})")
    text = "\n".join(lines + [""] + paired)
    print(text)
    return text


if __name__ == "__main__":
    main()
