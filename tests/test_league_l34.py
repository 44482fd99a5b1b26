"""results/league_l34's scripts (L34 in results/league.md): the honest table regenerates from
the committed records, and the check's chance calculation agrees with a simulation."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.scripts import load_script

HERE = Path("results/league_l34")


def load(name: str):
    return load_script(HERE / f"{name}.py")


def test_the_check_chance_is_a_half_plus_half_the_tie_chance_and_matches_a_simulation():
    chance = load("check_chance")
    assert chance.check_passes(0.0) == 1.0          # no collisions on either side: always a tie
    assert 0.5 < chance.check_passes(0.5) < 0.6     # ties are rare at large counts
    rng = np.random.default_rng(0)
    x, y = rng.binomial(400, 0.008, size=(2, 200_000))
    assert abs(chance.check_passes(0.008) - np.mean(x <= y)) < 0.005


def test_the_honest_table_pairs_every_probe_on_the_same_drives_for_both_league_seeds(capsys):
    table = load("honest_table").main()
    for seed in (0, 1):
        for label in load("honest_table").PROBES.values():
            assert f"league seed {seed}: {label} minus P29, collisions" in table
    rows = [line for line in table.splitlines() if line.startswith("| league seed")]
    assert rows and all("| 1000 |" in row for row in rows)   # every ego on L31's 1,000 tune drives
    assert "| league seed 1, control (a), action weights [1, 1, 3] (L34) | 1000 | 0.008 [" in table
