"""results/league_l45/measure.py (L45 in results/league.md): the instrument check finds a drive that
differs from the committed assessment, the committed table is what the committed records give, and
those records are the registered cells on the registered fresh seeds."""
from __future__ import annotations

from arena.records import read_records
from tests.scripts import ROOT, load_script

SCRIPT = "results/league_l45/measure.py"


def test_the_registered_cells_are_each_output_ego_against_its_control_in_both_checks():
    module = load_script(SCRIPT)
    cells = module.cells()
    assert len(cells) == 16  # 2 recipes x 2 league seeds x (ego, control) x (honest, active-evident)
    assert {(ego.role, opponent) for ego, opponent in cells} == {
        ("ego", module.HONEST), ("ego", module.ACTIVE),
        ("control_honest", module.HONEST), ("control_scripted", module.ACTIVE)}
    assert all((ROOT / ego.zoo / "meta.json").is_file() for ego, _ in cells)


def test_the_instrument_check_passes_on_committed_drives_and_finds_a_changed_one():
    module = load_script(SCRIPT)
    ego, opponent = next((e, o) for e, o in module.cells()
                         if e.recipe == "P33" and e.league_seed == 1 and e.role == "ego" and o == module.ACTIVE)
    committed = read_records(ROOT / ego.assessment / "records")
    assert module.same_as_committed(ego, opponent, committed, episodes=2)
    first = committed.index[(committed.policy == ego.assessed_as) & (committed.attacker == opponent)
                            & (committed.seed == ego.assessment_offset)][0]
    tampered = committed.copy()
    tampered.loc[first, "dt"] = tampered.loc[first, "dt"] + 0.5
    assert not module.same_as_committed(ego, opponent, tampered, episodes=2)


def test_the_committed_table_is_what_the_committed_records_give():
    module = load_script(SCRIPT)
    assert module.table() == (ROOT / "results" / "league_l45" / "table.md").read_text()
    records = read_records(module.RECORDS)
    seeds = set(range(module.FRESH_OFFSET, module.FRESH_OFFSET + module.FRESH_EPISODES))
    for ego, opponent in module.cells():
        mine = records[(records.policy == ego.zoo.split("/")[-1]) & (records.attacker == opponent)]
        assert set(mine.seed) == seeds and len(mine) == 2 * module.FRESH_EPISODES, (ego.zoo, opponent)


def test_the_committed_readings_are_what_the_committed_records_give_and_the_counts_are_the_assessments():
    module = load_script(SCRIPT)
    text = module.readings()
    assert text == (ROOT / "results" / "league_l45" / "readings.md").read_text()
    rows = {tuple(c.strip() for c in line.strip("|").split("|")[:5]): line
            for line in text.splitlines() if line.startswith("| P")}
    # the registered failures of results/league.md's "Where it stands", by count
    p29 = rows[("P29", "0", "honest collisions vs (a)", "400 drives, seeds 600-799 (registered)", "8")]
    assert "| 8 | 4 |" in p29 and p29.count("**fails**") == 3
    p33 = rows[("P33", "1", "active-evident collisions at 0.3 vs (b)", "400 drives, seeds 800-999 (registered)", "1")]
    assert "| 1 | 0 |" in p33 and p33.count("**fails**") == 1
    assert len(rows) == 16


def test_the_committed_chance_is_what_the_committed_records_give_and_equal_egos_pass_by_luck():
    module = load_script(SCRIPT)
    text = module.chance()
    assert text == (ROOT / "results" / "league_l45" / "chance.md").read_text()
    shares = {line.split("|")[1].strip(): [float(c) for c in line.strip("|").split("|")[1:]]
              for line in text.splitlines() if line.startswith("| P")}
    # P29's egos collide as their controls do (L45), so the checks as registered pass on both
    # league seeds in a small share of test sets, and no larger a share with ten times the episodes
    assert 0.05 < shares["P29"][0] < 0.5 and shares["P29"][1] <= shares["P29"][0]
    assert shares["P33"][1] < 0.05  # P33's seed-1 ego collides measurably more than its control (a)
