"""The payoff table ego x attacker, as pure functions on plain data.

An entry is the pair's decayed counts ``(successes, drives)``: attack successes (an ego drive
ending in a collision with the attacker's side, by SUMO's report) and drives. Adding a match
first multiplies the pair's old counts by ``decay`` (recent matches weigh more, as players that
still learn change), then adds the new counts. The table's value for a pair is the attack
success rate ``successes / drives``; a pair never played is NaN, never 0.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping

Pair = tuple[str, str]  # (ego, attacker)


def add_match(table: Mapping[Pair, tuple[float, float]], ego: str, attacker: str, successes: int, drives: int,
              decay: float = 0.99) -> dict[Pair, tuple[float, float]]:
    """A new table with one match added (the input is not changed)."""
    if drives <= 0 or not 0 <= successes <= drives:
        raise ValueError(f"a match needs drives > 0 and 0 <= successes <= drives, got {successes}/{drives}")
    if not 0.0 < decay <= 1.0:
        raise ValueError(f"decay: must be in (0, 1], got {decay}")
    out = dict(table)
    old_s, old_n = out.get((ego, attacker), (0.0, 0.0))
    out[(ego, attacker)] = (old_s * decay + successes, old_n * decay + drives)
    return out


def success_rate(table: Mapping[Pair, tuple[float, float]], ego: str, attacker: str) -> float:
    """The attack success rate of the pair; NaN if it was never played."""
    successes, drives = table.get((ego, attacker), (0.0, 0.0))
    return successes / drives if drives > 0 else math.nan


def matrix(table: Mapping[Pair, tuple[float, float]], egos: Iterable[str], attackers: Iterable[str]):
    """The table as a pandas DataFrame (rows egos, columns attackers), NaN where unplayed."""
    import pandas as pd

    egos, attackers = list(egos), list(attackers)
    return pd.DataFrame([[success_rate(table, e, a) for a in attackers] for e in egos], index=egos, columns=attackers)
