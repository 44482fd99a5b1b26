"""The waiting that fails L40-L42 on league seed 0's tune seeds, from the committed records: each
snapshot's and control's honest outcomes (400 drives each), and P35's and P36's honest success
minus P33's, snapshot for snapshot on the same drives (``league.assess._paired``).

    .venv/bin/python results/league_l42/honest_waiting.py
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from arena.records import read_records
from league.assess import _paired
from league.players import HONEST

HERE = Path(__file__).parent
PROBES = {"P33": "league_l40", "P35": "league_l41", "P36": "league_l42"}  # each one's tune_seed0/
EGOS = ("ego@g0", "ego@g1", "ego@g2", "control_honest", "control_scripted")


def main() -> str:
    frames = []
    for probe, folder in PROBES.items():
        records = read_records(HERE.parent / folder / "tune_seed0" / "assessment" / "records")
        honest = records[records.attacker == HONEST].copy()
        honest["policy"] = probe + " " + honest.policy
        frames.append(honest)
    honest = pd.concat(frames, ignore_index=True)
    lines = ["| league seed 0, tune, honest traffic | drives | success | timeout | collision | near_miss |",
             "|---|---|---|---|---|---|"]
    for probe in PROBES:
        for ego in EGOS:
            outcomes = honest[honest.policy == f"{probe} {ego}"].outcome
            counts = outcomes.value_counts()
            lines.append(f"| {probe} {ego} | {len(outcomes)} | "
                         + " | ".join(str(int(counts.get(o, 0))) for o in ("success", "timeout", "collision", "near_miss"))
                         + " |")
    lines.append("")
    for probe in ("P35", "P36"):
        for ego in EGOS[:4]:
            d = _paired(honest, (f"{probe} {ego}", HONEST), (f"P33 {ego}", HONEST), outcome="success")
            lines.append(f"- {probe} minus P33, {ego}, honest success: {d['difference']:+.4f} "
                         f"[{d['low']:+.3f}, {d['high']:+.3f}] ({d['drives']} drives)")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())
