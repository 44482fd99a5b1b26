"""Torch's thread count, set for one block of work and restored after.

Torch's intra-op thread count is process-wide. Learners here keep it at one while they drive
(a policy's forward pass for two egos is faster on one thread, and SUMO runs on the other
core), and raise it only around work on large batches: the warm start's fits
(``egos.pretrain``) and, optionally, PPO's updates (``egos.marl.SharedPPO``'s
``update_threads``). Measured in ``benchmarks/fit_throughput.py``.
"""
from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

import torch as th


@contextlib.contextmanager
def torch_threads(n: int | None) -> Iterator[None]:
    """Torch's intra-op threads set to ``n`` (None: every core) inside the block, restored after."""
    before = th.get_num_threads()
    th.set_num_threads(n or os.cpu_count() or 1)
    try:
        yield
    finally:
        th.set_num_threads(before)
