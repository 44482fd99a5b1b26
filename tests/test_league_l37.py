"""results/league_l37's gate table (L37 in results/league.md) regenerates from the committed
records: every arm's control (a) on L31's 1,000 honest tune drives, paired against P29's."""
from __future__ import annotations

from tests.scripts import load_script

TABLE = "results/league_l37/honest_table.py"


def test_the_gate_table_pairs_both_arms_on_the_same_drives_and_p32a_passes_the_gate():
    module = load_script(TABLE)
    table = module.main()
    for seed in (0, 1):
        for label in module.ARMS.values():
            assert f"league seed {seed}: {label} minus P29, collisions" in table
    rows = [line for line in table.splitlines() if line.startswith("| league seed")]
    assert len(rows) == 6 and all("| 1000 |" in row for row in rows)
    p32a = [row for row in rows if "P32a" in row]
    collisions = [float(row.split("|")[3].split()[0]) for row in p32a]
    assert collisions == [0.005, 0.002]  # the gate: at most 0.008 on both league seeds
