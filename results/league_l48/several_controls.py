"""L48: each league ego that issue 19's acceptance judges, against its recipe's six controls, on
L45's fresh test episodes, from committed records only (L45's, L46's and L47's drives). README.md
here says why and how it is read; the rule was registered before anything was computed.

    .venv/bin/python results/league_l48/several_controls.py table   # table.md

The checks, the readings and the record tables are L47's (``results/league_l47/recipes.py``),
the controls' names L46's, the league egos' L45's: one definition of each.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "league_l47"))
import recipes as l47  # noqa: E402  (the checks, readings, records and outcome tables of L47)

from arena.stats import crossed_bootstrap_difference  # noqa: E402

l45, l46 = l47.l45, l47.l46
RECIPES = ("P29", "P33")
LEAGUE_SEEDS = (0, 1)
CONTROL_SEEDS = (0, 1, *l46.NEW_SEEDS)
RECIPE_LEVEL = ("P29",)
"""Recipes whose two league egos are also compared with their six controls as a recipe (P33's
recipe level is L47's, over six league seeds)."""


def league_ego(recipe: str, seed: int) -> str:
    """The ``policy`` name of ``recipe``'s judged league ego of league seed ``seed`` (L45's zoo name)."""
    return next(Path(e.zoo).name for e in l45.egos() if e.recipe == recipe and e.role == "ego" and e.league_seed == seed)


def comparison(records, egos: list[str], recipe: str, check) -> tuple[int, float, float, float, float, str]:
    """(the egos' collisions or successes of all their drives, their mean rate, difference, low,
    high, reading) of ``egos`` against ``recipe``'s six controls in one of L47's checks."""
    _, role, opponent, outcome, kind = check
    mine = l47.outcome_table(records, egos, opponent, outcome)
    theirs = l47.outcome_table(records, [l46.record_name(recipe, role, seed) for seed in CONTROL_SEEDS],
                               opponent, outcome)
    difference, low, high = crossed_bootstrap_difference(mine, theirs)
    return int(round(mine.sum() * 2)), float(mine.mean()), difference, low, high, l47.reading(kind, low, high)


def table() -> str:
    records = l47.all_records()
    drives = 2 * l45.FRESH_EPISODES
    lines = [f"Fresh test seeds {l45.FRESH_OFFSET:,}-{l45.FRESH_OFFSET + l45.FRESH_EPISODES - 1:,}, {drives:,} "
             "drives per policy and cell, the same episodes for every policy. Each league ego against the mean "
             f"of its recipe's {len(CONTROL_SEEDS)} controls (control seeds {CONTROL_SEEDS[0]}-{CONTROL_SEEDS[-1]}); "
             "95 % crossed-bootstrap interval (control seeds and the shared episodes resampled).", "",
             "| recipe | league ego | check | league ego: count, rate | controls: mean rate | difference | reading |",
             "|---|---|---|---|---|---|---|"]
    for recipe in RECIPES:
        rows = [(f"league seed {seed}", [league_ego(recipe, seed)]) for seed in LEAGUE_SEEDS]
        if recipe in RECIPE_LEVEL:
            rows.append((f"recipe: league seeds {LEAGUE_SEEDS[0]}-{LEAGUE_SEEDS[-1]}",
                         [league_ego(recipe, seed) for seed in LEAGUE_SEEDS]))
        for label, egos in rows:
            for check in l47.CHECKS:
                name, role = check[0], check[1]
                count, rate, difference, low, high, reading = comparison(records, egos, recipe, check)
                lines.append(f"| {recipe} | {label} | {name} against {l46.ROLES[role][2]} | {count} of "
                             f"{drives * len(egos):,}, {rate:.4f} | {rate - difference:.4f} | "
                             f"{difference:+.4f} [{low:+.4f}, {high:+.4f}] | {reading} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    return l45.run_step(__doc__.splitlines()[0], HERE, {}, {"table": ("table.md", table)}, argv)


if __name__ == "__main__":
    sys.exit(main())
