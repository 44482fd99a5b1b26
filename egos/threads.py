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
Only numpy's BLAS is pinned (:func:`numpy_blas`).
"""
from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch as th
from threadpoolctl import ThreadpoolController


@contextlib.contextmanager
def torch_threads(n: int | None) -> Iterator[None]:
    """Torch's intra-op threads set to ``n`` (None: every core) inside the block, restored after."""
    before = th.get_num_threads()
    th.set_num_threads(n or os.cpu_count() or 1)
    try:
        yield
    finally:
        th.set_num_threads(before)


def numpy_blas() -> ThreadpoolController:
    """The thread pool of numpy's own BLAS (the library in numpy's package or its wheel's
    ``numpy.libs``), as a threadpoolctl selection; ``.limit(limits=1)`` pins it, as a context or for
    good. Other BLAS builds in the process are left alone: libsumo's wheel ships two OpenBLAS builds
    of its own, and setting the thread count of one of them also set torch's OpenMP thread count
    (measured on 2026-12-24), which the learners set themselves. A numpy linked to a BLAS elsewhere
    gives an empty selection, and the limit does nothing."""
    controller = ThreadpoolController()
    root = Path(np.__file__).parent
    homes = (f"{root}{os.sep}", f"{root}.libs{os.sep}")
    return controller.select(filepath=[info["filepath"] for info in controller.info()
                                       if info["user_api"] == "blas" and info["filepath"].startswith(homes)])


def one_thread_per_worker() -> None:
    """Pin this process's torch and numpy BLAS thread pools to one thread each, for the rest of its
    life (call it first thing in a worker process; see the module docstring)."""
    th.set_num_threads(1)
    numpy_blas().limit(limits=1)
