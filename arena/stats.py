"""Intervals for drive-test figures that hold when drives are not independent.

The egos of one episode share its traffic (and may crash into each other), so the drives of an
episode are a cluster, not independent draws. Every interval here clusters by episode:

* :func:`rate_interval`: a rate's 95 % Wilson score interval, with the number of drives replaced
  by the effective sample size n / deff, where deff is the design effect of the cluster-robust
  variance against the binomial one (Korn & Graubard 1998; deff is kept at >= 1, so clustering
  only ever widens the interval). Wilson never gives +-0 at a rate of 0 or 1: 0 of 400 drives has
  the upper bound 1.96^2 / (400 + 1.96^2) = 0.0095.
* :func:`mean_interval`: a mean (e.g. mean DT) with the cluster-robust normal interval.
* :func:`paired_difference`: two policies on the same drives (same seed, same ego), the
  difference of their rates with a cluster-robust interval over the shared episodes, and
  McNemar's exact test on the discordant drives (:func:`mcnemar_exact`).
* :func:`crossed_bootstrap`: a mean over training seeds and episodes, each training seed's
  policies driven on the same episodes, with an interval that carries both the learner's spread
  between seeds and the traffic's between episodes; :func:`crossed_bootstrap_difference` the same
  for the difference of two recipes, each with its own training seeds, on the same episodes.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Z95 = 1.959963984540054


def _clusters(values: Sequence[float], clusters: Sequence | None) -> tuple[np.ndarray, np.ndarray]:
    """Per cluster: the sum of the values and the count (each value its own cluster if None)."""
    values = np.asarray(values, dtype=float)
    if clusters is None:
        return values, np.ones_like(values)
    keys, index = np.unique(np.asarray(clusters, dtype=object).astype(str), return_inverse=True)
    return np.bincount(index, weights=values, minlength=len(keys)), np.bincount(index, minlength=len(keys)).astype(float)


def cluster_variance_of_mean(values: Sequence[float], clusters: Sequence | None = None) -> float:
    """The cluster-robust (sandwich) variance of the mean of ``values``, clustered by ``clusters``,
    with the small-sample factor C / (C - 1) for C clusters; NaN with fewer than two clusters."""
    sums, counts = _clusters(values, clusters)
    c, n = len(sums), counts.sum()
    if c < 2:
        return math.nan
    mean = sums.sum() / n
    return float(c / (c - 1) * np.sum((sums - mean * counts) ** 2) / n**2)


def wilson_interval(successes: float, n: float, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial rate (``n`` may be an effective, fractional count)."""
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def rate_interval(hits: Sequence[bool], clusters: Sequence | None = None) -> tuple[float, float, float]:
    """(rate, low, high): the rate of ``hits`` and its 95 % Wilson interval at the effective
    sample size of the clustering (see the module docstring)."""
    hits = np.asarray(hits, dtype=float)
    n = len(hits)
    if n == 0:
        return math.nan, math.nan, math.nan
    p = float(hits.mean())
    deff = 1.0
    if 0.0 < p < 1.0 and clusters is not None:
        clustered = cluster_variance_of_mean(hits, clusters)
        if not math.isnan(clustered):
            deff = max(1.0, clustered / (p * (1 - p) / n))
    low, high = wilson_interval(p * n / deff, n / deff)
    return p, low, high


def mean_interval(values: Sequence[float], clusters: Sequence | None = None) -> tuple[float, float, float]:
    """(mean, low, high) with the cluster-robust normal 95 % interval (NaN bounds for one cluster)."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return math.nan, math.nan, math.nan
    mean = float(values.mean())
    half = Z95 * math.sqrt(cluster_variance_of_mean(values, clusters))
    return mean, mean - half, mean + half


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """McNemar's exact two-sided p-value: ``only_a`` drives where only A had the outcome, ``only_b``
    where only B had it; under no difference each discordant drive is a fair coin."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    k = min(only_a, only_b)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2 * tail)


def paired_difference(a: Sequence[bool], b: Sequence[bool], clusters: Sequence | None = None) -> dict:
    """Rates of A and B on the same drives (element i of both is one drive) and their difference
    A - B with a cluster-robust 95 % interval; McNemar's exact p on the discordant drives."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"paired_difference: {len(a)} drives of A against {len(b)} of B; pair them first")
    diff, low, high = mean_interval(a - b, clusters)
    only_a, only_b = int(np.sum((a == 1) & (b == 0))), int(np.sum((a == 0) & (b == 1)))
    return {"drives": len(a), "rate_a": float(a.mean()) if len(a) else math.nan,
            "rate_b": float(b.mean()) if len(b) else math.nan, "difference": diff, "low": low, "high": high,
            "only_a": only_a, "only_b": only_b, "mcnemar_p": mcnemar_exact(only_a, only_b)}


def _seeds_by_episodes(table, caller: str) -> np.ndarray:
    """``table`` as a float array, refused unless it is a full (training seeds x episodes) table."""
    table = np.asarray(table, dtype=float)
    if table.ndim != 2 or table.size == 0:
        raise ValueError(f"{caller}: needs a non-empty (seeds x episodes) table, got shape {table.shape}")
    if np.isnan(table).any():
        raise ValueError(f"{caller}: the table has gaps (NaN); every seed must have every episode")
    return table


def _resample_weights(rng: np.random.Generator, size: int, resamples: int) -> np.ndarray:
    """(resamples x size) bootstrap weights: how often each of ``size`` units is drawn, over ``size``."""
    return rng.multinomial(size, np.full(size, 1.0 / size), size=resamples) / size


def crossed_bootstrap(table, *, resamples: int = 4000, seed: int = 0) -> tuple[float, float, float]:
    """(mean, low, high) of a (training seeds x episodes) table of per-cell values (e.g. an
    episode's mean DT over its egos, or a paired difference of two policies on that episode)
    with the 95 % percentile interval of the crossed ("pigeonhole") bootstrap (Owen 2007, Ann.
    Appl. Stat. 1(2)): rows and columns are resampled with replacement independently, so the
    interval widens with the spread between training seeds as well as between episodes (it is
    mildly conservative). With one training seed it is the episode-clustered bootstrap. The draws
    come from ``seed``, so the same table gives the same interval, bit for bit."""
    table = _seeds_by_episodes(table, "crossed_bootstrap")
    rows, columns = table.shape
    rng = np.random.default_rng(seed)
    row_weights = _resample_weights(rng, rows, resamples)
    column_weights = _resample_weights(rng, columns, resamples)
    means = np.einsum("bs,se,be->b", row_weights, table, column_weights)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(table.mean()), float(low), float(high)


def crossed_bootstrap_difference(first, second, *, resamples: int = 4000,
                                 seed: int = 0) -> tuple[float, float, float]:
    """(difference, low, high): the mean of ``first`` minus the mean of ``second``, two (training
    seeds x episodes) tables of two recipes whose policies drove the same episodes (the same
    columns) but come from separate training runs (rows that do not pair), with the 95 %
    percentile interval of the crossed bootstrap: each recipe's seeds are resampled on their own,
    the shared episodes once for both, so the interval carries both recipes' spread between
    training seeds and the traffic's between episodes while the traffic stays paired. Seeded as
    :func:`crossed_bootstrap`."""
    first = _seeds_by_episodes(first, "crossed_bootstrap_difference")
    second = _seeds_by_episodes(second, "crossed_bootstrap_difference")
    if first.shape[1] != second.shape[1]:
        raise ValueError(f"crossed_bootstrap_difference: {first.shape[1]} episodes against {second.shape[1]}; "
                         "both recipes must drive the same episodes")
    rng = np.random.default_rng(seed)
    first_weights = _resample_weights(rng, first.shape[0], resamples)
    second_weights = _resample_weights(rng, second.shape[0], resamples)
    column_weights = _resample_weights(rng, first.shape[1], resamples)
    differences = (np.einsum("bs,se,be->b", first_weights, first, column_weights)
                   - np.einsum("bs,se,be->b", second_weights, second, column_weights))
    low, high = np.percentile(differences, [2.5, 97.5])
    return float(first.mean() - second.mean()), float(low), float(high)
