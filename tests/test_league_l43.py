"""results/league_l43/priority_waiting.py (L43 in results/league.md) regenerates the quoted
priority-road timeouts from the committed records of L40-L43."""
from __future__ import annotations

from tests.scripts import load_script

SCRIPT = "results/league_l43/priority_waiting.py"


def load_table() -> dict[str, tuple[int, int, int]]:
    module = load_script(SCRIPT)
    rows = {}
    for line in module.main().splitlines():
        if line.startswith("| P3"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = tuple(int(c) for c in cells[1:])
    return rows


def test_the_hardened_egos_wait_on_the_priority_road_and_control_a_never_does():
    rows = load_table()
    assert len(rows) == 24 and all(drives == 400 for drives, _, _ in rows.values())
    assert rows["P33 ego@g1"] == (400, 46, 16)
    # trained at sigma 0.3 (P37), control (b) waits more, not less
    assert rows["P37 control_scripted"] == (400, 111, 43)
    assert all(rows[f"{p} control_honest"][2] == 0 for p in ("P33", "P35", "P36", "P37"))
    # a timeout on the priority road is one of the ego's timeouts
    assert all(on_priority <= timeouts for _, timeouts, on_priority in rows.values())
