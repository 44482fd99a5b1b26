"""results/league_l46/spread.py (L46 in results/league.md): the committed table is what the
committed records give, every control (a) drove L45's honest episodes, and the spread it reports
is the controls' own."""
from __future__ import annotations

from arena.records import read_records
from tests.scripts import ROOT, load_script

SCRIPT = "results/league_l46/spread.py"


def test_the_committed_table_is_what_the_committed_records_give():
    module = load_script(SCRIPT)
    text = module.table()
    assert text == (ROOT / "results" / "league_l46" / "table.md").read_text()
    records = read_records(module.RECORDS)
    seeds = set(range(module.l45.FRESH_OFFSET, module.l45.FRESH_OFFSET + module.l45.FRESH_EPISODES))
    assert set(records.policy) == set(module.new_controls())  # the eight new controls, nothing else
    for name, drives in records.groupby("policy"):
        assert set(drives.seed) == seeds and len(drives) == 2 * len(seeds), name
        assert set(drives.attacker) == {module.l45.HONEST}, name
    for recipe in module.RECIPES:
        rows = [line.split("|") for line in text.splitlines() if line.startswith(f"| {recipe} | control (a), seed")]
        assert len(rows) == 6
        counts = [int(row[3]) for row in rows]
        spread = next(line for line in text.splitlines() if line.startswith(f"| {recipe} | control (a), six seeds"))
        assert f"| {min(counts)}-{max(counts)} |" in spread
