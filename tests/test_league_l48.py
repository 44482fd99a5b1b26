"""results/league_l48/several_controls.py (L48 in results/league.md): the committed table is what
the committed records give, and each row's count and control mean are the records' own."""
from __future__ import annotations

from tests.scripts import committed_table

SCRIPT = "results/league_l48/several_controls.py"


def test_the_committed_table_is_what_the_committed_records_give():
    module, text = committed_table(SCRIPT)
    records = module.l47.all_records()
    drives = 2 * module.l45.FRESH_EPISODES

    def hits(name, opponent, outcome):
        """How many of ``name``'s drives against ``opponent`` ended in ``outcome``, by its records."""
        played = records[(records.policy == name) & (records.attacker == opponent)].drop_duplicates(["seed", "agent"])
        assert len(played) == drives, (name, opponent)
        return int((played.outcome == outcome).sum())

    rows = [line.split("|")[1:-1] for line in text.splitlines() if line.startswith("| P")]
    expected = {(recipe, seed) for recipe in module.RECIPES for seed in module.LEAGUE_SEEDS}
    assert len(rows) == len(module.l47.CHECKS) * (len(expected) + len(module.RECIPE_LEVEL))
    checks = {f"{name} against {module.l46.ROLES[role][2]}": (role, opponent, outcome)
              for name, role, opponent, outcome, _ in module.l47.CHECKS}
    seen = set()
    for recipe, label, check, count, controls, difference, reading in ([cell.strip() for cell in row] for row in rows):
        role, opponent, outcome = checks[check]
        seeds = module.LEAGUE_SEEDS if label.startswith("recipe") else (int(label.split()[-1]),)
        seen |= {(recipe, seed) for seed in seeds}
        mine = sum(hits(module.league_ego(recipe, seed), opponent, outcome) for seed in seeds)
        assert count == f"{mine} of {drives * len(seeds):,}, {mine / (drives * len(seeds)):.4f}"
        theirs = [hits(module.l46.record_name(recipe, role, seed), opponent, outcome) for seed in module.CONTROL_SEEDS]
        assert len(theirs) == 6 and float(controls) == round(sum(theirs) / (6 * drives), 4)
        assert float(difference.split()[0]) == round(mine / (drives * len(seeds)) - sum(theirs) / (6 * drives), 4)
        low, high = (float(end) for end in difference.split("[")[1].rstrip("]").split(","))
        kind = "collisions" if outcome == "collision" else "success"
        assert reading == module.l47.reading(kind, low, high)
    assert seen == expected
