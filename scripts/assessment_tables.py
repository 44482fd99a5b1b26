"""Recompute committed league assessments from their drive records and print their tables.

    python scripts/assessment_tables.py results/league_l17/seed0 [results/league_l17/seed1 ...]

Each argument is a folder holding an ``assessment/`` of ``league assess`` (its ``records/`` parquet
parts and ``summarize.json``), copied out of a run directory so that the figures behind
results/league.md can be checked without the run's checkpoints. The figures are recomputed from
the records (``league.assess.recompute_assessment``, which writes nothing) and printed as
``league assess`` prints them; ``--check`` instead exits 1 if the recomputed figures differ from
the committed ``assessment.json``. ``--outcomes`` adds, per opponent of the assessed egos (honest
traffic, each scripted kind, each best response), the share of every outcome of each ego's drives
(success, near miss, collision, timeout): what an ego's waiting costs, which no check of issue 19
measures (results/league.md L24's success and timeout columns).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from arena.records import OUTCOMES, outcome_table, read_records
from league.assess import recompute_assessment, summary_text


def recompute(folder: Path) -> dict:
    """The assessment of ``folder``, from its records."""
    summary = recompute_assessment(folder)
    if summary is None:
        raise SystemExit(f"{folder}: no assessment/summarize.json (not a league assess output)")
    return summary


def outcome_shares(folder: Path) -> dict[str, dict[str, dict[str, float]]]:
    """Opponent -> ego -> outcome -> share of that ego's drives against it (each ego's drive
    counted once, as ``league.assess`` counts it), from ``folder``'s assessment records."""
    records = read_records(folder / "assessment" / "records").drop_duplicates(["policy", "attacker", "seed", "agent"])
    unknown = set(records.outcome) - set(OUTCOMES)
    if unknown:
        raise ValueError(f"{folder}: outcomes {sorted(unknown)} are none of {OUTCOMES}")
    shares: dict[str, dict[str, dict[str, float]]] = {}
    for row in outcome_table(records, by=["attacker", "policy"]).to_dict("records"):
        shares.setdefault(row["attacker"], {})[row["policy"]] = {o: row[f"{o}_rate"] for o in OUTCOMES}
    return shares


def outcome_lines(shares: dict[str, dict[str, dict[str, float]]]) -> list[str]:
    lines = []
    for opponent, egos in shares.items():
        lines += [f"Outcomes against {opponent} (share of drives):", "",
                  "| ego | " + " | ".join(OUTCOMES) + " |", "|---" * (1 + len(OUTCOMES)) + "|"]
        lines += [f"| {ego} | " + " | ".join(f"{row[o]:.4f}" for o in OUTCOMES) + " |" for ego, row in egos.items()]
        lines.append("")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--check", action="store_true", help="compare with the committed assessment.json")
    parser.add_argument("--outcomes", action="store_true", help="also print each ego's outcome shares per opponent")
    args = parser.parse_args(argv)
    differ = []
    for folder in args.folders:
        summary = recompute(folder)
        if args.check:
            committed = json.loads((folder / "assessment" / "assessment.json").read_text())
            if json.loads(json.dumps(summary)) != committed:
                differ.append(str(folder))
            continue
        print(f"## {folder}\n\n{summary_text(summary)}\n")
        if args.outcomes:
            print("\n".join(outcome_lines(outcome_shares(folder))))
    if args.check:
        print("differ: " + ", ".join(differ) if differ else "all recomputed figures equal the committed ones")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
