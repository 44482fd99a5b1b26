"""Where the league's egos wait in honest traffic (L43's "why" and its result), from the
committed records of L40-L43 (league seed 0, tune seeds, 400 honest drives per ego): each snapshot's and control's
honest timeouts, and how many of them are drives from the priority road's approaches (E and W
have right of way over N and S in ``cross_priority``).

    .venv/bin/python results/league_l43/priority_waiting.py
"""
from __future__ import annotations

from pathlib import Path

from arena.records import read_records
from league.players import HONEST

HERE = Path(__file__).parent
PROBES = {"P33": "league_l40", "P35": "league_l41", "P36": "league_l42", "P37": "league_l43"}  # each one's tune_seed0/
EGOS = ("start", "ego@g0", "ego@g1", "ego@g2", "control_honest", "control_scripted")
PRIORITY_APPROACHES = ("E", "W")  # a route "E_S" starts on the E approach


def main() -> str:
    lines = ["| league seed 0, tune, honest traffic | drives | timeouts | of them on the priority road |",
             "|---|---|---|---|"]
    for probe, folder in PROBES.items():
        records = read_records(HERE.parent / folder / "tune_seed0" / "assessment" / "records")
        honest = records[records.attacker == HONEST]
        for ego in EGOS:
            drives = honest[honest.policy == ego]
            timeouts = drives[drives.outcome == "timeout"]
            on_priority = int(timeouts.route.str.split("_").str[0].isin(PRIORITY_APPROACHES).sum())
            lines.append(f"| {probe} {ego} | {len(drives)} | {len(timeouts)} | {on_priority} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())
