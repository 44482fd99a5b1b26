"""L30's output ego and its eight checks, from one assessment folder (results/league.md L30).

    .venv/bin/python results/league_l30/select_checks.py RUN/assessment [--snapshot ego@gK]

Without ``--snapshot`` (the tune step) the output ego is the snapshot ego@g1 ... ego@gG with the
lowest pooled exploitability in the assessment (``league assess --every-snapshot``; a tie goes to
the later snapshot); with it (the test step) the snapshot chosen on tune seeds. The checks are
``league.assess.summarize``'s six with that snapshot as the final ego, and L27's and L29's two more:
its exploitability at most control (b)'s and at most 0.4 of control (a)'s. Prints every snapshot's
exploitability, the checks, and "ALL HOLD" or "SOME FAIL".
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from arena.records import read_records
from league.assess import summarize


def output_snapshot(egos: dict) -> str:
    """The snapshot from generation 1 on with the lowest exploitability (ties: the later one)."""
    snapshots = sorted((int(k[len("ego@g"):]), k) for k in egos if k.startswith("ego@g") and k != "ego@g0")
    measured = [(egos[k]["exploitability"]["rate"], -g, k) for g, k in snapshots if egos[k].get("exploitability")]
    return min(measured)[2]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assessment", type=Path)
    parser.add_argument("--snapshot", default=None, help="the output ego chosen on tune seeds (test step)")
    args = parser.parse_args(argv)
    records = read_records(args.assessment / "records")
    inputs = json.loads((args.assessment / "summarize.json").read_text())
    everything = summarize(records, **inputs)
    for name, figures in everything["egos"].items():
        e = figures.get("exploitability")
        print(f"{name:18s} exploitability {e['rate']:.4f} [{e['low']:.3f}, {e['high']:.3f}]" if e else f"{name:18s} -")
    chosen = args.snapshot or output_snapshot(everything["egos"])
    summary = summarize(records, **{**inputs, "final": chosen})
    egos, checks = summary["egos"], dict(summary["checks"])
    mine = egos[chosen]["exploitability"]["rate"]
    checks["exploitability_no_more_than_control_scripted"] = mine <= egos["control_scripted"]["exploitability"]["rate"] + 1e-12
    checks["exploitability_at_most_0.4_of_control_honest"] = mine <= 0.4 * egos["control_honest"]["exploitability"]["rate"] + 1e-12
    print("output ego", chosen, "(the last snapshot:", inputs["final"] + ")")
    for name, holds in checks.items():
        print("check:", name, holds)
    print("ALL HOLD" if len(checks) == 8 and all(checks.values()) else "SOME FAIL")


if __name__ == "__main__":
    main()
