"""results/league_l47/recipes.py (L47 in results/league.md): the committed table is what the
committed records give, every new league ego drove L45's episodes of both cells, and the table's
recipe means and pairings are its own per-seed counts'."""
from __future__ import annotations

from tests.scripts import committed_fresh_table, load_script

SCRIPT = "results/league_l47/recipes.py"


def per_seed_counts(text: str) -> list[list[int]]:
    """The per-training-seed rows of table.md: league ego, control, for each check in turn."""
    rows = [line.split("|")[1:-1] for line in text.splitlines() if line[:4] in {f"| {s} " for s in range(6)}]
    return [[int(cell) for cell in row[1:]] for row in rows]


def test_the_committed_table_is_what_the_committed_records_give():
    module, text, records, seeds = committed_fresh_table(SCRIPT)
    assert set(records.policy) == {module.league_record_name(seed) for seed in module.NEW_SEEDS} | {module.REMAKE}
    for (name, attacker), drives in records.groupby(["policy", "attacker"]):
        assert set(drives.seed) == seeds and len(drives) == 2 * len(seeds), (name, attacker)
    assert set(records.attacker) == {module.l45.HONEST, module.l45.ACTIVE}
    counts = per_seed_counts(text)
    assert len(counts) == 6 and all(len(row) == 2 * len(module.CHECKS) for row in counts)
    drives = 2 * module.l45.FRESH_EPISODES
    summary = [line.split("|")[1:-1] for line in text.splitlines() if " against control (" in line]
    assert len(summary) == len(module.CHECKS)
    for index, (row, (_, _, _, _, kind)) in enumerate(zip(summary, module.CHECKS)):
        league = [seed_row[2 * index] for seed_row in counts]
        control = [seed_row[2 * index + 1] for seed_row in counts]
        assert float(row[1]) == round(sum(league) / (6 * drives), 4)
        assert float(row[2]) == round(sum(control) / (6 * drives), 4)
        if kind == "collisions":
            passing = sum(a <= b for a in league for b in control)
        else:
            passing = sum(a >= b - 0.03 * drives for a in league for b in control)
        assert row[5].strip() == f"{passing} of 36"


def test_the_readings_follow_the_registered_rule():
    module = load_script(SCRIPT)
    assert module.reading("collisions", 0.001, 0.004) == "the league recipe collides more often"
    assert module.reading("collisions", -0.004, -0.001) == "the league recipe collides less often"
    assert module.reading("collisions", -0.001, 0.001) == "not measurably different at this power"
    assert module.reading("success", -0.02, 0.01) == "within the acceptance's margin of control (a)'s recipe"
    assert module.reading("success", -0.06, -0.04) == "outside it"
    assert module.reading("success", -0.04, -0.01) == "not resolved"
