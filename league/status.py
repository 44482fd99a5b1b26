"""``python -m league status RUN_DIR``: players, ratings, phases and the payoff table of a run."""
from __future__ import annotations

from pathlib import Path

from egos.provenance import host_line
from league import payoff as payoff_table
from league.run import phase_plan
from league.store import LeagueStore


def status_text(run_dir: str | Path) -> str:
    store = LeagueStore(run_dir)
    try:
        config = store.config()
        players, ratings, table = store.players(), store.ratings(), store.payoff()
        plan = phase_plan(int(config["generations"]))
        lines = [f"League {Path(run_dir).resolve()}: {store.committed_phases()} of {len(plan)} phases committed", "",
                 f"{'player':<34} {'role':<9} {'kind':<9} {'rating':>7}"]
        for p in sorted(players, key=lambda p: (p.role, -ratings.get(p.name, 0.0))):
            lines.append(f"{p.name:<34} {p.role:<9} {p.kind:<9} {ratings.get(p.name, float('nan')):>7.1f}")
        egos = [p.name for p in players if p.role == "ego"]
        attackers = [p.name for p in players if p.role == "attacker"]
        frame = payoff_table.matrix(table, egos, attackers)
        lines += ["", "Payoff: attack success rate (rows egos, columns attackers; decayed counts; nan = not played)",
                  frame.to_string(float_format=lambda v: f"{v:.2f}", na_rep="nan")]
        phases, recorded = store.phases(), store.phase_provenance()
        if phases:
            # restarts: Ray actors restarted during the phase ("-": not recorded, an older store)
            lines += ["", f"{'phase':>5} {'snapshot':<16} {'steps':>8} {'train s':>8} {'eval s':>7} {'restarts':>8}"]
            lines += [f"{ph['phase']:>5} {ph['snapshot']:<16} {ph['agent_steps']:>8} {ph['train_s']:>8.0f} "
                      f"{ph['evaluate_s']:>7.0f} {recorded.get(ph['phase'], {}).get('actor_restarts', '-'):>8}"
                      for ph in phases]
            hosts = sorted({host_line(r) for r in recorded.values()})
            lines += [""] + ([f"computed on: {h}" for h in hosts] or ["computed on: not recorded"])
        return "\n".join(lines)
    finally:
        store.close()
