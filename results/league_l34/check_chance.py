"""How often issue 19's honest-collision check would pass if the output ego and its control (a)
were two independent draws of one learner: a calculation, not a measurement.

    .venv/bin/python results/league_l34/check_chance.py

The check passes when the output ego's honest collisions on 400 test drives are at most control
(a)'s on the same drives. If both collide independently with the same probability p per drive
(the drives' clustering by episode ignored), the counts X and Y are Binomial(400, p) and the check
passes with P(X <= Y) = 1/2 + P(X = Y)/2: a little over a half, whatever p is, because only ties
help. Printed for the erosion levels measured on L31's tune drives: the clone's (0.003), L34b's
pull (0.008) and P29's (0.02); both league seeds pass together with that chance squared.
"""
from __future__ import annotations

import math

DRIVES = 400


def check_passes(p: float, drives: int = DRIVES) -> float:
    """P(X <= Y) for independent X, Y ~ Binomial(drives, p)."""
    pmf = [math.comb(drives, k) * p ** k * (1 - p) ** (drives - k) for k in range(drives + 1)]
    return 0.5 + 0.5 * sum(q * q for q in pmf)


def main() -> dict:
    out = {}
    for label, p in (("the clone's 0.003", 0.003), ("L34b's 0.008", 0.008), ("P29's 0.020", 0.020)):
        one = check_passes(p)
        out[p] = one
        print(f"honest collisions {label}: one league seed passes in {one:.2f}, both in {one ** 2:.2f}")
    return out


if __name__ == "__main__":
    main()
