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


def drives(folder: str, policy: str | None = None):
    """One ego's drives from ``HERE/folder/records`` (``policy``: which, where the folder holds several)."""
    frame = read_records(HERE / folder / "records")
    if policy is not None:
        frame = frame[frame.policy == policy]
    assert frame.policy.nunique() == 1, folder
    return frame.sort_values(["seed", "agent"]).reset_index(drop=True)


def line(name: str, frame) -> str:
    rate, low, high = rate_interval(frame.outcome == "collision", frame.seed)
    return f"| {name} | {len(frame)} | {rate:.3f} [{low:.3f}, {high:.3f}] | {(frame.outcome == 'success').mean():.3f} |"


def paired_line(name: str, arm, base) -> str:
    """``arm`` minus ``base`` in honest collisions, drive by drive (checked: the same drives)."""
    assert arm.seed.equals(base.seed) and arm.agent.equals(base.agent) and arm.route.equals(base.route), "the same drives"
    d = paired_difference(list(arm.outcome == "collision"), list(base.outcome == "collision"), list(arm.seed))
    return f"{name}, collisions {d['difference']:+.3f} [{d['low']:+.3f}, {d['high']:+.3f}] (McNemar p {d['mcnemar_p']:.2g})"


def report(lines: list[str], paired: list[str]) -> str:
    text = "\n".join(["| ego | drives | honest collisions | honest success |", "|---|---|---|---|", *lines, "", *paired])
    print(text)
    return text


def main() -> str:
    lines, paired = [line("the remade clone (the start)", drives("honest_clone"))], []
    for seed in (0, 1):
        arms = {arm: drives(f"honest_{arm}_s{seed}") for arm in ARMS}
        lines += [line(f"league seed {seed}, control (a): {label}", arms[arm]) for arm, label in ARMS.items()]
        paired.append(paired_line(f"league seed {seed}: demonstrations minus baseline", arms["ctlA"], arms["base"]))
    return report(lines, paired)


if __name__ == "__main__":
    main()
