"""Matchmaking as pure functions: prioritized fictitious self-play (PFSP) and uniform.

The learner of one role draws its opponent for each training episode from a distribution over
the other role's players. ``win_rate`` is the learner's score against each opponent from the
payoff table (for an ego: 1 - attack success rate; for an attacker: the success rate), NaN for
opponents never played.

* **PFSP** (AlphaStar's "hard" weighting): weight ``(1 - win_rate) ** power``, so the opponents
  the learner still loses to come up most; an unplayed opponent counts as an even match (0.5),
  and every weight is at least ``floor`` so no opponent is ever dropped entirely.
* **uniform**: every opponent alike.

Fixed members (the scripted adversaries, a scripted ego) always stay in the mix: a share
``fixed_share`` of the probability is spread evenly over them, the rest follows the rule.
"""
from __future__ import annotations

import math

import numpy as np

MATCHMAKING = ("pfsp", "uniform")


def pfsp_weights(win_rates: list[float], power: float = 2.0, floor: float = 0.02) -> np.ndarray:
    """Normalized PFSP weights for the given learner win rates (NaN: not played yet)."""
    if not win_rates:
        raise ValueError("pfsp_weights: no opponents")
    rates = np.array([0.5 if math.isnan(w) else w for w in win_rates], dtype=float)
    if np.any((rates < 0) | (rates > 1)):
        raise ValueError(f"win rates must lie in [0, 1], got {win_rates}")
    weights = np.maximum((1.0 - rates) ** power, floor)
    return weights / weights.sum()


def opponent_distribution(opponents: list[str], win_rates: list[float], fixed: set[str], *, rule: str = "pfsp",
                          fixed_share: float = 0.3, power: float = 2.0) -> np.ndarray:
    """Probabilities over ``opponents`` (see the module docstring)."""
    if rule not in MATCHMAKING:
        raise ValueError(f"matchmaking: {rule!r} is not one of {MATCHMAKING}")
    if not 0.0 <= fixed_share <= 1.0:
        raise ValueError(f"fixed_share: must be in [0, 1], got {fixed_share}")
    n = len(opponents)
    base = pfsp_weights(win_rates, power) if rule == "pfsp" else np.full(n, 1.0 / n)
    is_fixed = np.array([o in fixed for o in opponents])
    if not is_fixed.any() or is_fixed.all():
        return base
    return (1.0 - fixed_share) * base + fixed_share * is_fixed / is_fixed.sum()


def draw(rng: np.random.Generator, opponents: list[str], probabilities: np.ndarray) -> str:
    return opponents[int(rng.choice(len(opponents), p=probabilities))]
