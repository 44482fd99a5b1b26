"""File one tune probe's drives into L23's records: its pits into ``tune_pits.parquet`` (a ``probe``
column) and its best responses under ``tune_best_responses/``.

    .venv/bin/python results/league_l23/probes/file_probe.py PREFIX RUN_DIR

RUN_DIR is the probe's chain folder (``runs/p22`` for P22): ``pits/<name>`` holds ``league pit``'s
results store of each ego and ``br/<name>`` its ``league exploit`` run, for ``name`` in g2, ctlA,
ctlB and g0. The pits are filed as ``PREFIX-g2``, ``PREFIX-control-a``, ``PREFIX-control-b`` and
``PREFIX-g0`` (the names ``tune_checks.py`` takes), the best responses as ``PREFIX-<name>``.
Refuses a prefix already filed, so a probe's records are never mixed with another run's.
"""
import argparse
import shutil
from pathlib import Path

import pandas as pd

from arena.records import read_records

HERE = Path(__file__).parent.parent
PIT_NAMES = {"g2": "g2", "ctlA": "control-a", "ctlB": "control-b", "g0": "g0"}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("prefix", help="e.g. p22-s1")
    parser.add_argument("run_dir", type=Path)
    args = parser.parse_args()
    store = HERE / "tune_pits.parquet"
    pits = pd.read_parquet(store)
    if pits.probe.str.startswith(f"{args.prefix}-").any():
        raise SystemExit(f"{args.prefix}: already in {store}")
    new = []
    for name, probe in PIT_NAMES.items():
        folder = args.run_dir / "pits" / name
        if folder.exists():
            rows = read_records(folder)
            rows.insert(0, "probe", f"{args.prefix}-{probe}")
            new.append(rows[pits.columns])
            print(f"{args.prefix}-{probe}: {len(rows)} drives", rows.groupby("attacker").size().to_dict())
    pd.concat([pits, *new], ignore_index=True).to_parquet(store, index=False)
    for name in PIT_NAMES:
        run = args.run_dir / "br" / name
        if (run / "exploit.json").exists():
            target = HERE / "tune_best_responses" / f"{args.prefix}-{name}"
            target.mkdir(parents=True)
            shutil.copy(run / "exploit.json", target / "exploit.json")
            shutil.copytree(run / "records", target / "records")
            print(f"best response {target.name}: filed")


if __name__ == "__main__":
    main()
