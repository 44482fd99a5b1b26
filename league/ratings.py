"""Elo ratings for league players, as pure functions.

A match between an ego and an attacker is a batch of drives; its result is the ego's score
``s`` in [0, 1], the share of drives the attack did *not* succeed on (the attacker scores
``1 - s``). One Elo update per match, the batch weighing like one game:

    E_ego = 1 / (1 + 10 ** ((R_attacker - R_ego) / 400))
    R_ego' = R_ego + k (s - E_ego),   R_attacker' = R_attacker - k (s - E_ego)

so the sum of ratings is conserved. A fixed (scripted) member's rating moves like anyone's; it is
the league's common yardstick because it never changes its play.
"""
from __future__ import annotations

INITIAL_RATING = 1000.0


def expected_score(rating: float, opponent: float) -> float:
    """Elo's expected score of a player rated ``rating`` against one rated ``opponent``."""
    return 1.0 / (1.0 + 10.0 ** ((opponent - rating) / 400.0))


def elo_update(ego: float, attacker: float, ego_score: float, k: float = 32.0) -> tuple[float, float]:
    """New (ego, attacker) ratings after a match the ego scored ``ego_score`` in [0, 1]."""
    if not 0.0 <= ego_score <= 1.0:
        raise ValueError(f"ego_score: must be in [0, 1], got {ego_score}")
    delta = k * (ego_score - expected_score(ego, attacker))
    return ego + delta, attacker - delta
