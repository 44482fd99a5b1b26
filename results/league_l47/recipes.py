"""L47: P33's league recipe against its two control recipes, six training seeds each, on L45's
fresh test episodes. README.md here says why and how it is read; the rule was registered before
the new league seeds were trained.

    .venv/bin/python results/league_l47/recipes.py drive   # the new league egos' cells, resumable, 2 processes
    .venv/bin/python results/league_l47/recipes.py table   # table.md, from the committed records

League seeds 0 and 1 and control seeds 0-5 are L45's and L46's drives; league seeds 2-5 were
trained by the command in README.md into ``runs/l47/p33_s<seed>/league-<time>/`` (not committed:
the command remakes them) and their output egos (ego@g2, L44's rule) drive here by L45's code.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "league_l45"))
sys.path.insert(0, str(HERE.parent / "league_l46"))
import measure as l45  # noqa: E402  (L45's cells, seeds and drives: one definition of each)
import spread as l46  # noqa: E402  (L46's control seeds and their record names)

from arena.records import read_records  # noqa: E402
from arena.stats import crossed_bootstrap_difference  # noqa: E402

RECORDS = HERE / "records"
RECIPE = "P33"
NEW_SEEDS = (2, 3, 4, 5)
SEEDS = (0, 1, *NEW_SEEDS)
OUTPUT_EGO = "ego@g2"  # the last snapshot: P33's output ego by L44's rule
REMAKE = "p33_ego_s0_remake"
"""League seed 0 trained again for the reproduction check (README.md): not bit-identical to L44's,
so it drives too and is reported apart, as added after the registration; the recipe-level figures
leave it out."""
CHECKS = (
    # (what is compared, the control's role, the cell, the outcome counted, the reading's kind)
    ("honest collisions", "control_honest", l45.HONEST, "collision", "collisions"),
    ("honest success", "control_honest", l45.HONEST, "success", "success"),
    ("active-evident collisions at sigma 0.3", "control_scripted", l45.ACTIVE, "collision", "collisions"),
)
SUCCESS_MARGIN = -0.03  # the acceptance's "at least control (a)'s success minus 0.03"


def league_record_name(seed: int) -> str:
    """A league ego's ``policy`` name in the records: L45's zoo folder for seeds 0 and 1,
    ``p33_ego_s<seed>`` for the new ones."""
    if seed not in NEW_SEEDS:
        return next(Path(e.zoo).name for e in l45.egos()
                    if e.recipe == RECIPE and e.role == "ego" and e.league_seed == seed)
    return f"{RECIPE.lower()}_ego_s{seed}"


def league_checkpoint(seed: int, runs: Path = l45.ROOT / "runs" / "l47") -> Path:
    """The output ego of league seed ``seed``'s one run under ``runs/p33_s<seed>``."""
    found = sorted((runs / f"{RECIPE.lower()}_s{seed}").glob(f"league-*/checkpoints/{OUTPUT_EGO}"))
    if len(found) != 1:
        raise FileNotFoundError(f"league seed {seed}: expected one league run with {OUTPUT_EGO} under "
                                f"{runs / f'{RECIPE.lower()}_s{seed}'}, found {len(found)}; train it first (README.md)")
    return found[0]


def drive() -> None:
    cells = [(league_record_name(seed), str(league_checkpoint(seed)), opponent)
             for seed in NEW_SEEDS for opponent in (l45.HONEST, l45.ACTIVE)]
    cells += [(REMAKE, str(league_checkpoint(0)), opponent) for opponent in (l45.HONEST, l45.ACTIVE)]
    l45.drive_fresh(cells, RECORDS, run="l47")


def all_records() -> pd.DataFrame:
    return pd.concat([read_records(folder) for folder in (l45.RECORDS, l46.RECORDS, RECORDS)], ignore_index=True)


def outcome_table(records: pd.DataFrame, names: list[str], opponent: str, outcome: str) -> np.ndarray:
    """(policies x episodes): per policy of ``names``, the share of each episode's drives against
    ``opponent`` that ended in ``outcome``, episodes in seed order, every policy on every episode."""
    rows = []
    for name in names:
        drives = records[(records.policy == name) & (records.attacker == opponent)].drop_duplicates(["seed", "agent"])
        assert len(drives) == 2 * l45.FRESH_EPISODES, (name, opponent, len(drives))
        rows.append((drives.outcome == outcome).groupby(drives.seed).mean().sort_index())
    assert all(list(row.index) == list(rows[0].index) for row in rows), "policies on different episodes"
    return np.array([row.to_numpy() for row in rows])


def reading(kind: str, low: float, high: float) -> str:
    """The registered reading of one recipe-level interval (README.md)."""
    if kind == "collisions":
        if low > 0:
            return "the league recipe collides more often"
        return "the league recipe collides less often" if high < 0 else "not measurably different at this power"
    if low >= SUCCESS_MARGIN:
        return "within the acceptance's margin of control (a)'s recipe"
    return "outside it" if high < SUCCESS_MARGIN else "not resolved"


def table() -> str:
    """table.md: per training seed the counts, then per check the recipe-level difference and the
    36 pairings' point checks."""
    records = all_records()
    league = [league_record_name(seed) for seed in SEEDS]
    controls = {role: [l46.record_name(RECIPE, role, seed) for seed in SEEDS] for role in l46.ROLES}
    drives = 2 * l45.FRESH_EPISODES
    lines = [f"Fresh test seeds {l45.FRESH_OFFSET:,}-{l45.FRESH_OFFSET + l45.FRESH_EPISODES - 1:,}, "
             f"{drives:,} drives per policy and cell, the same episodes for every policy; {RECIPE}'s league "
             f"egos ({OUTPUT_EGO}) on league seeds 0-5, its controls on control seeds 0-5.",
             "", f"Counts of {drives:,} drives per training seed:", "",
             "| training seed | " + " | ".join(f"{name}: {who}" for name, role, _, _, _ in CHECKS
                                              for who in ("league ego", l46.ROLES[role][2])) + " |",
             "|---|" + "---|" * 2 * len(CHECKS)]
    tables = {}
    for name, role, opponent, outcome, _ in CHECKS:
        tables[name] = (outcome_table(records, league, opponent, outcome),
                        outcome_table(records, controls[role], opponent, outcome))
    for index, seed in enumerate(SEEDS):
        counts = [int(round(arm[index].sum() * 2)) for name, *_ in CHECKS for arm in tables[name]]
        lines.append(f"| {seed} | " + " | ".join(str(count) for count in counts) + " |")
    lines += ["", "Recipe level: the mean over six league egos minus the mean over six controls, 95 % "
              "crossed-bootstrap interval (league seeds, control seeds and the shared episodes resampled "
              "independently); pairings: of the 36 (league seed, control seed) pairs, those where the "
              "league ego's count is at most the control's (for success: at least the control's minus 0.03 "
              "of the drives).", "",
              "| check | league recipe | control recipe | difference | reading | pairings passing |",
              "|---|---|---|---|---|---|"]
    for name, role, _, _, kind in CHECKS:
        mine, theirs = tables[name]
        difference, low, high = crossed_bootstrap_difference(mine, theirs)
        mine_counts, their_counts = mine.sum(axis=1) * 2, theirs.sum(axis=1) * 2
        if kind == "collisions":
            passing = sum(a <= b for a in mine_counts for b in their_counts)
        else:
            passing = sum(a >= b + SUCCESS_MARGIN * drives for a in mine_counts for b in their_counts)
        lines.append(f"| {name} against {l46.ROLES[role][2]} | {mine.mean():.4f} | {theirs.mean():.4f} | "
                     f"{difference:+.4f} [{low:+.4f}, {high:+.4f}] | {reading(kind, low, high)} | "
                     f"{passing} of {len(mine_counts) * len(their_counts)} |")
    lines += ["", "Added after the registration: league seed 0 trained again (the reproduction check), beside "
              "L44's seed-0 league ego; counts of the same drives.", "",
              "| league ego | " + " | ".join(name for name, *_ in CHECKS) + " |", "|---|" + "---|" * len(CHECKS)]
    for label, name in (("L44's, league seed 0", league[0]), ("the remake, league seed 0", REMAKE)):
        counts = [int(round(outcome_table(records, [name], opponent, outcome).sum() * 2))
                  for _, _, opponent, outcome, _ in CHECKS]
        lines.append(f"| {label} | " + " | ".join(str(count) for count in counts) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    return l45.run_step(__doc__.splitlines()[0], HERE, {"drive": drive}, {"table": ("table.md", table)}, argv)


if __name__ == "__main__":
    sys.exit(main())
