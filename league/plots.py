"""Plots of a league run (``league.results``), each drawn on a matplotlib Axes the caller owns,
so a notebook shows them inline and saves them as it likes."""
from __future__ import annotations

import numpy as np
import pandas as pd

from arena.records import OUTCOMES
from egos.tables import draw_heatmap

OUTCOME_COLOURS = {"success": "tab:green", "near_miss": "tab:orange", "collision": "tab:red", "timeout": "tab:gray"}


def payoff_heatmap(ax, payoff: pd.DataFrame):
    """Egos x attackers, attack success rate; blank where a pair never played."""
    return draw_heatmap(ax, payoff, "attack success rate (rows egos, columns attackers)", cmap="magma_r", vmin=0.0,
                        vmax=max(0.05, float(np.nanmax(payoff.to_numpy(dtype=float))) if payoff.size else 1.0))


def attack_success_over_generations(ax, table: pd.DataFrame) -> None:
    """One line per attacker: its success rate against the ego snapshot of each generation."""
    for attacker, row in table.iterrows():
        ax.plot(row.index, row.values, marker="o", label=attacker)
    ax.set_xlabel("ego generation")
    ax.set_ylabel("attack success rate")
    ax.set_xticks(list(table.columns))
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.set_title("attack success of each attacker over the ego generations")


def ratings_over_time(ax, history: pd.DataFrame) -> None:
    for player, group in history.groupby("player"):
        ax.plot(group.phase, group.rating, marker=".", label=player)
    ax.set_xlabel("phase")
    ax.set_ylabel("Elo rating")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("ratings after each committed phase")


def outcome_breakdown(ax, records: pd.DataFrame, by: str) -> None:
    """Stacked shares of the drive outcomes per value of ``by`` (e.g. attacker, or the CAM attack)."""
    shares = (records.assign(**{by: records[by].fillna("(none)")}).groupby(by).outcome.value_counts(normalize=True)
              .unstack(fill_value=0.0).reindex(columns=list(OUTCOMES), fill_value=0.0))
    left = np.zeros(len(shares))
    for outcome in OUTCOMES:
        ax.barh(shares.index, shares[outcome], left=left, color=OUTCOME_COLOURS[outcome], label=outcome)
        left += shares[outcome].to_numpy()
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of drives")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title(f"outcomes by {by}")


def min_ttc_distribution(ax, records: pd.DataFrame, horizon_s: float = 5.0) -> None:
    """Histogram of each drive's minimum TTC (collisions at 0; none within the horizon not shown)."""
    ttc = records.min_ttc_s.replace(np.inf, np.nan).dropna()
    ax.hist(ttc.clip(upper=horizon_s), bins=np.linspace(0, horizon_s, 26), color="tab:blue")
    ax.axvline(1.5, color="tab:red", linestyle="--", label="near-miss threshold 1.5 s")
    ax.set_xlabel("minimum TTC of the drive [s]")
    ax.set_ylabel("drives")
    ax.legend(fontsize=8)
    ax.set_title(f"minimum TTC ({len(ttc)} of {len(records)} drives had a finite one)")


def attack_trajectory(ax, replay, vehicles: list[str]) -> None:
    """True against claimed positions of ``vehicles`` over the replayed episode; crashes marked."""
    cams = replay.cams
    for vehicle in vehicles:
        mine = cams[cams.sender == vehicle]
        line, = ax.plot(mine.true_x, mine.true_y, label=f"{vehicle} ({replay.roles.get(vehicle, '?')}), true")
        lied = (np.hypot(mine.claimed_x - mine.true_x, mine.claimed_y - mine.true_y) > 0.5).any()
        if lied:
            ax.plot(mine.claimed_x, mine.claimed_y, linestyle="--", color=line.get_color(), label=f"{vehicle}, claimed")
    for _, crash in replay.collisions.iterrows():
        ax.plot(crash.x, crash.y, marker="X", markersize=14, color="black", linestyle="none",
                label=f"collision {crash.collider}/{crash.victim} at {crash.time_s:.1f} s")
    if len(replay.collisions):  # the approach is 200 m long; the attack is at the junction
        x, y = float(replay.collisions.x.iloc[-1]), float(replay.collisions.y.iloc[-1])
        ax.set_xlim(x - 60, x + 60)
        ax.set_ylim(y - 60, y + 60)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=7)
    ax.set_title("one attack replayed: true (solid) and claimed (dashed) positions")
