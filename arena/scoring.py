"""Drive-test scoring, eq. 6 of the paper: DT = 0 on failure, a in (0, 1) on a near miss, 1 on success.

The paper leaves the near-miss value ``a`` open ("a function of how close and how many
vehicles were involved"). It is defined here, in :func:`drive_test_score`, from ground truth:

* each other vehicle j that came close has a *closeness* c_j in (0, 1]: the larger of
  ``1 - minTTC_j / ttc_threshold`` and ``1 - min_gap_j / gap_threshold`` (each clipped at 0);
  a vehicle with c_j = 0 (never under either threshold) is not involved;
* the *severity* of the crossing combines them as independent hazards,
  ``s = 1 - prod_j (1 - c_j)``, so it rises with closeness and with the number involved;
* ``a = 1 - (1 - min_score) * s``, which lies in [min_score, 1): strictly below the 1 of a
  clean crossing and, with ``min_score > 0``, strictly above the 0 of a collision. It is
  continuous at the thresholds (a barely-near miss scores just under 1).

A timeout (the ego neither crashed nor left the zone) scores 0: the drive test was not passed.
"""
from __future__ import annotations

import math
from typing import Iterable

from numba import njit

from arena.config import NearMissConfig

OUTCOMES = ("success", "near_miss", "collision", "timeout")


def closeness(min_ttc_s: float, min_gap_m: float, thresholds: NearMissConfig) -> float:
    """c in [0, 1] for one other vehicle from its minimum TTC [s] and minimum gap [m]."""
    return closeness_value(min_ttc_s, min_gap_m, thresholds.ttc_threshold_s, thresholds.gap_threshold_m)


@njit(cache=True)
def closeness_value(min_ttc_s: float, min_gap_m: float, ttc_threshold_s: float, gap_threshold_m: float) -> float:
    """:func:`closeness` on plain numbers, compiled, so the env's per-step kernel
    (``arena.geometry.PairMinima.add_step``) scores with this very code."""
    by_ttc = 1.0 - min_ttc_s / ttc_threshold_s if math.isfinite(min_ttc_s) else 0.0
    by_gap = 1.0 - min_gap_m / gap_threshold_m if math.isfinite(min_gap_m) else 0.0
    return min(1.0, max(0.0, max(by_ttc, by_gap)))


def near_miss_score(closenesses: Iterable[float], thresholds: NearMissConfig) -> float:
    """``a`` from the closeness of every vehicle involved; 1.0 when none is involved."""
    survival = 1.0
    for c in closenesses:
        survival *= 1.0 - c
    severity = 1.0 - survival
    return 1.0 - (1.0 - thresholds.min_score) * severity


def drive_test_score(
    collided: bool,
    crossed: bool,
    per_vehicle_minima: dict[str, tuple[float, float]],
    thresholds: NearMissConfig,
) -> tuple[str, float]:
    """Outcome and DT for one ego's drive test.

    Args:
        collided: SUMO reported a collision involving the ego.
        crossed: the ego left the intersection zone after entering it.
        per_vehicle_minima: other vehicle id -> (minimum TTC [s], minimum gap [m]) over the
            ego's drive, from ground truth; vehicles never within reach may be absent.
        thresholds: the near-miss thresholds.

    Returns:
        (outcome, DT): ("collision", 0.0), ("timeout", 0.0), ("success", 1.0) or
        ("near_miss", a) with 0 < a < 1.
    """
    if collided:
        return "collision", 0.0
    if not crossed:
        return "timeout", 0.0
    involved = [c for c in (closeness(t, g, thresholds) for t, g in per_vehicle_minima.values()) if c > 0.0]
    if not involved:
        return "success", 1.0
    return "near_miss", near_miss_score(involved, thresholds)
