"""Named, disjoint ranges of episode seeds: one place for the experiment protocol's seed splits.

An episode is fixed by its reset seed (the population, the adversaries and SUMO's ``--seed``
are all drawn from it), so a split of the seeds is a split of the episodes:

* ``test``: seeds 0 - 99,999. Reports only: a figure in the README or results/ comes from here.
* ``tune``: seeds 100,000 - 199,999. Choosing recipes, teachers, thresholds, checkpoints; the
  league's own evaluation matches (which steer its matchmaking) drive here too.
* ``train``: seeds 2^30 - (2^31 - 2). Every training episode (PPO rollouts, demonstrations,
  DAgger rounds) draws its seed from this range, so no training episode is ever a tune or
  test episode.

The rule (README): a recipe is chosen on tune seeds; test seeds only report. Every drive record
carries the split of its seed (:func:`split_of`), so a table can say where its numbers come from.
"""
from __future__ import annotations

import numpy as np

SPLITS: dict[str, tuple[int, int]] = {  # name -> [first, last] seed, inclusive
    "test": (0, 99_999),
    "tune": (100_000, 199_999),
    "train": (2**30, 2**31 - 2),
}
EVALUATION_SPLITS = ("tune", "test")


def split_seeds(split: str, episodes: int, offset: int = 0) -> list[int]:
    """``episodes`` consecutive seeds of ``split``, from its first seed plus ``offset``."""
    if split not in SPLITS:
        raise ValueError(f"split: unknown seed split {split!r}; known: {list(SPLITS)}")
    first, last = SPLITS[split]
    if offset < 0 or episodes < 0 or first + offset + episodes - 1 > last:
        raise ValueError(f"split {split!r}: {episodes} seeds from offset {offset} leave its range {first}-{last}")
    return list(range(first + offset, first + offset + episodes))


def split_of(seed: int) -> str:
    """The split a seed belongs to ("other" for one outside every split)."""
    for name, (first, last) in SPLITS.items():
        if first <= seed <= last:
            return name
    return "other"


def draw_training_seed(rng: np.random.Generator) -> int:
    """One training episode's reset seed, drawn from ``rng`` inside the train split."""
    first, last = SPLITS["train"]
    return int(rng.integers(first, last + 1))
