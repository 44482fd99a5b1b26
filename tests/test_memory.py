"""Resets must not leak: 1000 resets keep the process's memory growth small."""
from __future__ import annotations

import psutil
import pytest

GROWTH_BOUND_MB = 20.0  # measured here: 1.4 MB over 1000 resets, 2.5 MB with adversary code and routes


@pytest.mark.slow  # hundreds of SUMO episodes
def test_thousand_resets_keep_memory_flat(make_env):
    env = make_env()
    process = psutil.Process()
    for seed in range(50):  # warm up caches, numba and SUMO's allocator
        env.reset(seed=seed)
    baseline = process.memory_info().rss
    for seed in range(1000):
        env.reset(seed=seed)
        env.step({a: 1 for a in env.agents})
    growth_mb = (process.memory_info().rss - baseline) / 2**20
    assert growth_mb < GROWTH_BOUND_MB, f"memory grew by {growth_mb:.1f} MB over 1000 resets"
