"""Thread pools: torch's thread count set for one block of work and restored after, and a
worker process's pools pinned to one thread.

Torch's intra-op thread count is process-wide. Learners here keep it at one while they drive
(a policy's forward pass for two egos is faster on one thread, and SUMO runs on the other
core), and raise it only around work on large batches: the warm start's fits
(``egos.pretrain``) and, optionally, PPO's updates (``egos.marl.SharedPPO``'s
``update_threads``). Measured in ``benchmarks/fit_throughput.py``.

A worker process (rollout workers, the warm start's episode workers, the league's Ray actors,
the sweep's cell drivers) drives on one core beside others that do the same, so
:func:`one_thread_per_worker` pins both of its pools, torch's and numpy's BLAS, to one thread
for its whole life. NumPy's OpenBLAS otherwise starts a thread per core for its larger matrix
products (the critic's batched values over a rollout column, ``egos.inference.Sampler.values``),
and those threads spin-wait after the product, on the core the other worker drives on: on
2026-12-24's host that made the cloning learner's two rollout workers 14 % slower
(benchmarks/README.md). OpenBLAS also rounds some values of a large product differently on
more threads, so the one product whose values are kept, the rollout collector's batched critic
pass (``egos.marl.ColumnCollector.collect``), runs on one BLAS thread in every process, the
learner's own included: a worker and the learner store the same values for the same drive.
"""
from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

import torch as th
from threadpoolctl import threadpool_limits


@contextlib.contextmanager
def torch_threads(n: int | None) -> Iterator[None]:
    """Torch's intra-op threads set to ``n`` (None: every core) inside the block, restored after."""
    before = th.get_num_threads()
    th.set_num_threads(n or os.cpu_count() or 1)
    try:
        yield
    finally:
        th.set_num_threads(before)


def one_thread_per_worker() -> None:
    """Pin this process's torch and BLAS thread pools to one thread each, for the rest of its life
    (call it first thing in a worker process; see the module docstring)."""
    th.set_num_threads(1)
    threadpool_limits(1, user_api="blas")
