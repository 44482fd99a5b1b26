"""L46: each recipe's controls over six training seeds, on L45's fresh test episodes: control (a)'s
honest collisions (L46) and control (b)'s active-evident collisions at sigma 0.3 (L46b). README.md
here says why and how it is read; each part was registered before its controls were trained.

    .venv/bin/python results/league_l46/spread.py drive   # the new controls' cells, resumable, 2 processes
    .venv/bin/python results/league_l46/spread.py table   # table.md, from the committed records

Control seeds 0 and 1 are L45's (their records are in results/league_l45/records); seeds 2-5 were
trained by the commands in README.md into ``runs/l46/`` (not committed: the commands remake them)
and drive here by L45's code on the same 2,000 episodes as L45's cell of that control.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "league_l45"))
import measure as l45  # noqa: E402  (L45's cells, seeds and pairing: one definition of each)

from arena.records import read_records  # noqa: E402
from arena.stats import rate_interval  # noqa: E402

RECORDS = HERE / "records"
NEW_SEEDS = (2, 3, 4, 5)
RECIPES = ("P33", "P29")
ROLES = {"control_honest": ("ctlA", l45.HONEST, "control (a)", "honest collisions"),
         "control_scripted": ("ctlB", l45.ACTIVE, "control (b)", "active-evident collisions at sigma 0.3")}
"""Per control: its run-dir tag, the cell it is compared in, its name and the check's measure."""


def record_name(recipe: str, role: str, seed: int) -> str:
    """A control's ``policy`` name in the records: L45's zoo folder names for seeds 0 and 1
    (P29's controls of those seeds are ``teacher03_*``), ``<recipe>_<role>_s<seed>`` for the new ones."""
    if seed not in NEW_SEEDS:
        return next(Path(e.zoo).name for e in l45.egos()
                    if e.recipe == recipe and e.role == role and e.league_seed == seed)
    return f"{recipe.lower()}_{role}_s{seed}"


def new_controls() -> dict[str, tuple[Path, str]]:
    """Record name -> (checkpoint, opponent) of every control trained for L46
    (``runs/l46/<recipe>_<ctlA|ctlB>_s<seed>``)."""
    return {record_name(recipe, role, seed): (l45.ROOT / "runs" / "l46" / f"{recipe.lower()}_{tag}_s{seed}" / "ego",
                                              opponent)
            for role, (tag, opponent, _, _) in ROLES.items() for recipe in RECIPES for seed in NEW_SEEDS}


def drive() -> None:
    l45.drive_fresh([(name, str(checkpoint), opponent) for name, (checkpoint, opponent) in new_controls().items()],
                    RECORDS, run="l46")


def table() -> str:
    """table.md: per check, each recipe's six controls and its two league egos in L45's cell."""
    records = pd.concat([read_records(l45.RECORDS), read_records(RECORDS)], ignore_index=True)
    lines = [f"Fresh test seeds {l45.FRESH_OFFSET:,}-{l45.FRESH_OFFSET + l45.FRESH_EPISODES - 1:,} "
             f"({2 * l45.FRESH_EPISODES} drives each, the same for every ego of a cell); 95 % intervals "
             "clustered by episode."]
    for role, (_, opponent, control_label, measure) in ROLES.items():
        lines += ["", f"{control_label}: {measure} ({opponent})", "",
                  "| recipe | ego | collisions | rate | success |", "|---|---|---|---|---|"]
        for recipe in RECIPES:
            league = [Path(e.zoo).name for e in l45.egos() if e.recipe == recipe and e.role == "ego"]
            counts = []
            for label, name in [*((f"league ego, league seed {i}", n) for i, n in enumerate(league)),
                                *((f"{control_label}, seed {seed}", record_name(recipe, role, seed))
                                  for seed in (0, 1, *NEW_SEEDS))]:
                drives = records[(records.policy == name) & (records.attacker == opponent)].drop_duplicates(["seed", "agent"])
                assert len(drives) == 2 * l45.FRESH_EPISODES, (name, opponent, len(drives))
                crashed = drives.outcome == "collision"
                rate, low, high = rate_interval(list(crashed), list(drives.seed))
                if not label.startswith("league"):
                    counts.append(int(crashed.sum()))
                lines.append(f"| {recipe} | {label} | {int(crashed.sum())} | {rate:.4f} [{low:.4f}, {high:.4f}] | "
                             f"{(drives.outcome == 'success').mean():.4f} |")
            lines.append(f"| {recipe} | {control_label}, six seeds: lowest-highest | {min(counts)}-{max(counts)} | | |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    return l45.run_step(__doc__.splitlines()[0], HERE, {"drive": drive}, {"table": ("table.md", table)}, argv)


if __name__ == "__main__":
    sys.exit(main())
