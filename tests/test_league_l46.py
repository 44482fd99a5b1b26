"""results/league_l46/spread.py (L46 and L46b in results/league.md): the committed table is what
the committed records give, every new control drove L45's episodes of its cell, and the spread
the table reports is the six controls' own."""
from __future__ import annotations

from tests.scripts import committed_fresh_table

SCRIPT = "results/league_l46/spread.py"


def test_the_committed_table_is_what_the_committed_records_give():
    module, text, records, seeds = committed_fresh_table(SCRIPT)
    controls = module.new_controls()
    assert set(records.policy) == set(controls) and len(controls) == 16  # 2 recipes x 2 controls x 4 seeds
    for name, drives in records.groupby("policy"):
        assert set(drives.seed) == seeds and len(drives) == 2 * len(seeds), name
        assert set(drives.attacker) == {controls[name][1]}, name  # (a) in honest traffic, (b) against liars
    for _, _, label, _ in module.ROLES.values():
        for recipe in module.RECIPES:
            rows = [line.split("|") for line in text.splitlines() if line.startswith(f"| {recipe} | {label}, seed")]
            assert len(rows) == 6, (recipe, label)
            counts = [int(row[3]) for row in rows]
            spread = next(line for line in text.splitlines()
                          if line.startswith(f"| {recipe} | {label}, six seeds"))
            assert f"| {min(counts)}-{max(counts)} |" in spread
