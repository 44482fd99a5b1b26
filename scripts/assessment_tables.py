"""Recompute committed league assessments from their drive records and print their tables.

    python scripts/assessment_tables.py results/league_l17/seed0 [results/league_l17/seed1 ...]

Each argument is a folder holding an ``assessment/`` of ``league assess`` (its ``records/`` parquet
parts and ``summarize.json``), copied out of a run directory so that the figures behind
results/league.md can be checked without the run's checkpoints. The figures are recomputed from
the records (``league.assess.recompute_assessment``, which writes nothing) and printed as
``league assess`` prints them; ``--check`` instead exits 1 if the recomputed figures differ from
the committed ``assessment.json``.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from league.assess import recompute_assessment, summary_text


def recompute(folder: Path) -> dict:
    """The assessment of ``folder``, from its records."""
    summary = recompute_assessment(folder)
    if summary is None:
        raise SystemExit(f"{folder}: no assessment/summarize.json (not a league assess output)")
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--check", action="store_true", help="compare with the committed assessment.json")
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
    if args.check:
        print("differ: " + ", ".join(differ) if differ else "all recomputed figures equal the committed ones")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
