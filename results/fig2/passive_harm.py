"""The passive kind's harm to an ego, per lie, paired drive by drive against truthful adversaries.

    .venv/bin/python results/fig2/passive_harm.py --none DIR --lie stale=DIR --lie fake_turn_signal=DIR

Each DIR is one ``egos.evaluate`` run (``--sigma 0.3 --kinds passive_non_evident --attack A``, the
same policy, episodes and split): ``--attack none`` makes every adversary tell the truth, so each
lie is compared with the same seeds' truthful adversaries (the same vehicles, routes and SUMO
seeds; only the CAMs differ). Drives pair by (episode seed, ego); the pairing is checked (the same
drives on both sides, each ego on the same route, the same SUMO seed). Prints a Markdown table: per row the collision
and success rates with 95 % Wilson intervals clustered by episode (``arena.stats.rate_interval``), and each lie minus truthful with its
clustered interval and McNemar's exact p (``arena.stats.paired_difference``).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from arena.records import read_records
from arena.stats import paired_difference, rate_interval


def drives(folder: str | Path) -> pd.DataFrame:
    """The run's drives, one row per (episode seed, ego), from ``DIR`` or ``DIR/evaluate-*/``."""
    folder = Path(folder)
    found = [folder / "records"] if (folder / "records").is_dir() else sorted(folder.glob("evaluate-*/records"))
    if len(found) != 1:
        raise FileNotFoundError(f"{folder}: expected one egos.evaluate run (its records/), found {len(found)}")
    rows = read_records(found[0])
    if rows.policy.nunique() != 1 or rows.sigma.nunique() != 1:
        raise ValueError(f"{folder}: one policy at one sigma expected, found {rows.policy.unique()} at {rows.sigma.unique()}")
    return rows.set_index(["seed", "agent"]).sort_index()


def _rate(values: pd.Series) -> str:
    rate, low, high = rate_interval(values.to_numpy(), values.index.get_level_values("seed").to_numpy())
    return f"{rate:.3f} [{low:.3f}, {high:.3f}]"


def _paired(a: pd.Series, b: pd.Series) -> str:
    d = paired_difference(a.to_numpy(), b.to_numpy(), a.index.get_level_values("seed").to_numpy())
    return f"{d['difference']:+.3f} [{d['low']:+.3f}, {d['high']:+.3f}], p {d['mcnemar_p']:.2g}"


def table(truthful: pd.DataFrame, lies: dict[str, pd.DataFrame]) -> str:
    lines = ["| every adversary's lie | collision | minus truthful | success | minus truthful |", "|---|---|---|---|---|"]
    outcomes = lambda frame, o: frame.outcome == o  # noqa: E731
    lines.append(f"| none (truthful) | {_rate(outcomes(truthful, 'collision'))} | – | "
                 f"{_rate(outcomes(truthful, 'success'))} | – |")
    for name, lie in lies.items():
        if not lie.index.equals(truthful.index) or not ((lie.route == truthful.route) & (lie.sumo_seed == truthful.sumo_seed)).all():
            raise ValueError(f"{name}: its drives do not pair with the truthful run's (seeds, egos, routes or SUMO seeds differ)")
        lines.append(f"| `{name}` | {_rate(outcomes(lie, 'collision'))} | "
                     f"{_paired(outcomes(lie, 'collision'), outcomes(truthful, 'collision'))} | "
                     f"{_rate(outcomes(lie, 'success'))} | {_paired(outcomes(lie, 'success'), outcomes(truthful, 'success'))} |")
    return "\n".join(lines)


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--none", required=True, help="the run with truthful adversaries (--attack none)")
    parser.add_argument("--lie", action="append", default=[], metavar="NAME=DIR", help="a run with one lie")
    args = parser.parse_args(argv)
    lies = {}
    for item in args.lie:
        name, sep, folder = item.partition("=")
        if not sep:
            parser.error(f"--lie {item!r}: give NAME=DIR")
        lies[name] = drives(folder)
    text = table(drives(args.none), lies)
    print(text)
    return text


if __name__ == "__main__":
    main()
