"""results/league_l42/honest_waiting.py (L40-L42 in results/league.md) regenerates the quoted
honest-traffic figures from the committed records."""
from __future__ import annotations

from tests.scripts import load_script

SCRIPT = "results/league_l42/honest_waiting.py"


def test_the_waiting_table_pairs_the_probes_on_the_same_400_honest_drives():
    table = load_script(SCRIPT).main()
    rows = {line.split("|")[1].strip(): line for line in table.splitlines() if line.startswith("| P3")}
    assert len(rows) == 15 and all("| 400 |" in row for row in rows.values())
    timeouts = {name: int(row.split("|")[4]) for name, row in rows.items()}
    assert (timeouts["P36 ego@g1"], timeouts["P36 ego@g2"], timeouts["P36 control_honest"]) == (41, 39, 20)
    # a control reads no honest_share: P35's controls are P33's, drive for drive
    assert "- P35 minus P33, control_honest, honest success: +0.0000 [+0.000, +0.000] (400 drives)" in table
    assert "- P36 minus P33, ego@g2, honest success: -0.0225 [-0.053, +0.008] (400 drives)" in table
