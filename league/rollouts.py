"""Ray rollout workers (placeholder until the Ray path lands)."""
from __future__ import annotations


def open_pool(config):
    if config.workers == 0:
        return None
    raise NotImplementedError("Ray workers are not built yet; run with --workers 0")
