"""Ray rollout workers: each actor is one process that owns one SUMO.

A Ray round trip costs about 1.3 ms here, tens of SUMO steps, so an actor never serves one env
step per call. It runs whole units of work with what it was sent:

* **evaluation**: a chunk of whole episodes of one match (``league.matches.play_match``), the
  drive records coming back in one reply;
* **training**: a rollout fragment, ``n_steps`` transitions per learner agent, collected with
  the policy weights the learner broadcast once for that rollout (``ray.put``: one copy, every
  actor reads it). :class:`RayPPO` is stable-baselines3's PPO whose rollout buffer has one
  column per (actor, learner agent); GAE and the update are SB3's own.

Faults: actors are created with ``max_restarts=-1``. When one dies (a crash, an OOM kill,
``kill -9``), Ray restarts it (its constructor runs again, so its SUMO starts from nothing), the
pool resubmits the unit it was running, and the partial unit is never seen: a reply is all of a
unit or nothing. Evaluation chunks have fixed seeds, so a redone chunk gives the very records
the lost one would have. A redone training fragment starts new episodes (its worker's episode
seeds continue from a generator that knows how many times it was restarted).

``runtime.workers`` in the league config sets the actor count; ``runtime.ray_address`` joins a running cluster,
otherwise a local Ray starts with this machine's cores.
"""
from __future__ import annotations

import contextlib
import logging
import os
import time
from typing import Callable

import numpy as np
import torch as th

from egos.marl import ColumnCollector, SharedPPO
from egos.threads import one_thread_per_worker
from egos.workers import collect_fragment, policy_weights

EVAL_CHUNK_EPISODES = 10  # episodes per evaluation task at most (measured: 5 gave 1.2x on 2 actors, 10 gave 1.9x)


def _ray():
    import ray

    return ray


@contextlib.contextmanager
def open_pool(config):
    """``with open_pool(config) as pool``: a :class:`WorkerPool` of ``config.runtime.workers``
    actors, closed on leaving, or None for in-process (0 workers)."""
    if config.runtime.workers == 0:
        yield None
        return
    pool = WorkerPool(config.runtime.workers, address=config.runtime.ray_address)
    try:
        yield pool
    finally:
        pool.close()


def play_jobs(jobs: list[dict], pool=None, progress=None) -> list[list[dict]]:
    """Every match's drive records (``league.matches.play_match`` keyword sets), on ``pool``'s
    actors or, with None, one after another in this process; ``progress`` advances per match."""
    if pool is not None:
        return pool.play_matches(jobs, progress=progress)
    from league.matches import play_match

    results = []
    for job in jobs:
        results.append(play_match(**job))
        if progress is not None:
            progress.update(1)
    return results


class _Worker:
    """The actor's class (wrapped with ``ray.remote`` in :class:`WorkerPool`)."""

    def __init__(self, index: int) -> None:
        import warnings

        warnings.filterwarnings("ignore")
        one_thread_per_worker()  # one core per actor: SUMO and a small MLP
        self.index = index
        self._phase_key = None
        self._view = self._collector = self._policy = None

    def pid(self) -> int:
        return os.getpid()

    def play(self, job: dict) -> list[dict]:
        from league.matches import play_match

        self._close_view()  # one SUMO per process: the training view's env must be closed
        return play_match(**job)

    def collect(self, setup: dict, weights: dict, n_steps: int, gamma: float, attempt: int):
        """One fragment: ``n_steps`` transitions per learner agent with ``weights``.

        ``setup`` (role, opponents, view settings, policy kwargs, seed) names the phase; the
        worker builds its view and policy once per phase (and again after a restart)."""
        key = (setup["key"], attempt)
        if key != self._phase_key:
            self._start_phase(setup, attempt)
            self._phase_key = key
        self._policy.load_state_dict({k: th.as_tensor(v) for k, v in weights.items()})
        self._policy.set_training_mode(False)
        return collect_fragment(self._collector, self._policy, n_steps, gamma, setup["reward_scale"])

    def _start_phase(self, setup: dict, attempt: int) -> None:
        from stable_baselines3.common.policies import ActorCriticPolicy

        from league.matches import RoleView

        self._close_view()
        seed = int(np.random.default_rng([setup["seed"], self.index, attempt]).integers(0, 2**31 - 1))
        th.manual_seed(seed)  # its action sampling
        self._view = RoleView(setup["role"], setup["opponents"], seed=seed, **setup["view_args"])
        self._collector = ColumnCollector(self._view, seed)
        agent = self._view.possible_agents[0]
        self._policy = ActorCriticPolicy(self._view.observation_space(agent), self._view.action_space(agent),
                                         lr_schedule=lambda _: 0.0, **setup["policy_kwargs"])

    def _close_view(self) -> None:
        if self._view is not None:
            self._view.close()
        self._view = self._collector = None
        self._phase_key = None


class WorkerPool:
    """``n`` rollout actors with fault-tolerant task submission (see the module docstring)."""

    def __init__(self, n: int, *, address: str | None = None) -> None:
        ray = _ray()
        if not ray.is_initialized():
            quiet = dict(include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR)
            if address:
                ray.init(address=address, **quiet)
            else:
                ray.init(num_cpus=os.cpu_count(), **quiet)
        actor = ray.remote(num_cpus=1, max_restarts=-1, max_task_retries=0)(_Worker)
        self.workers = [actor.remote(i) for i in range(n)]
        self.restarts = [0] * n  # faults seen per worker (each one a resubmitted unit)

    def __len__(self) -> int:
        return len(self.workers)

    def pids(self) -> list[int]:
        ray = _ray()
        return ray.get([w.pid.remote() for w in self.workers])

    def close(self) -> None:
        ray = _ray()
        for w in self.workers:
            ray.kill(w)
        self.workers = []

    def run(self, units: list[Callable], on_done: Callable | None = None) -> list:
        """Run ``units`` over the actors; results in unit order.

        A unit is ``submit(actor, restarts) -> ObjectRef``: it calls one actor method, and may pass
        on how often that actor was restarted. Each idle actor takes the next unit; a unit whose
        actor died is resubmitted (to an actor Ray has brought back) until it completes."""
        ray = _ray()
        from ray.exceptions import ActorDiedError, ActorUnavailableError, RayActorError

        results: list = [None] * len(units)
        pending = list(range(len(units)))
        running: dict = {}  # object ref -> (unit index, worker index)
        idle = list(range(len(self.workers)))
        while pending or running:
            while pending and idle:
                unit, w = pending.pop(0), idle.pop(0)
                running[units[unit](self.workers[w], self.restarts[w])] = (unit, w)
            done, _ = ray.wait(list(running), num_returns=1)
            unit, w = running.pop(done[0])
            try:
                results[unit] = ray.get(done[0])
            except (RayActorError, ActorDiedError, ActorUnavailableError):
                self.restarts[w] += 1
                pending.insert(0, unit)  # the partial unit is gone; do it again, whole
                self._await_restart(w)
            else:
                if on_done is not None:
                    on_done(unit)
            idle.append(w)
        return results

    def _await_restart(self, w: int, timeout_s: float = 120.0) -> None:
        """Wait until Ray has brought actor ``w`` back (its constructor has run again)."""
        ray = _ray()
        from ray.exceptions import GetTimeoutError, RayActorError

        deadline = time.time() + timeout_s
        while True:
            try:
                ray.get(self.workers[w].pid.remote(), timeout=10)
                return
            except (RayActorError, GetTimeoutError):
                if time.time() > deadline:
                    raise RuntimeError(f"rollout actor {w} did not come back within {timeout_s} s") from None
                time.sleep(0.2)

    def play_matches(self, jobs: list[dict], progress=None) -> list[list[dict]]:
        """Every match's drive records, its episodes split into chunks across the actors."""
        units, owner = [], []
        for m, job in enumerate(jobs):
            seeds = list(job["seeds"])
            chunk = max(1, min(EVAL_CHUNK_EPISODES, -(-len(seeds) // len(self.workers))))  # every actor gets work
            for i in range(0, len(seeds), chunk):
                part = {**job, "seeds": seeds[i:i + chunk]}
                units.append(lambda actor, _restarts, part=part: actor.play.remote(part))
                owner.append(m)
        remaining = [sum(1 for o in owner if o == m) for m in range(len(jobs))]

        def on_done(unit: int) -> None:
            remaining[owner[unit]] -= 1
            if progress is not None and remaining[owner[unit]] == 0:
                progress.update(1)

        results = self.run(units, on_done)
        out: list[list[dict]] = [[] for _ in jobs]
        for m, rows in zip(owner, results):
            out[m].extend(rows)
        return out

class RayPPO(SharedPPO):
    """SharedPPO whose rollouts come from the pool's actors (see the module docstring). Built by
    ``egos.learner.make_learner`` (``learner_class=RayPPO`` with ``pool``, ``opponents`` and
    ``view_args``); ``probe`` is a local RoleView of the learner's role, only for the spaces (its
    SUMO never starts)."""

    def __init__(self, probe, *, pool: WorkerPool, opponents, view_args: dict, **ppo_kwargs) -> None:
        seed, role = int(ppo_kwargs["seed"]), probe.role
        super().__init__(probe, n_slots=len(pool) * len(probe.possible_agents), **ppo_kwargs)
        self.pool = pool
        self.setup = {"key": (role, seed, id(self)), "role": role, "opponents": opponents, "view_args": view_args,
                      "seed": seed, "policy_kwargs": dict(ppo_kwargs.get("policy_kwargs") or {}),
                      "reward_scale": float(ppo_kwargs.get("reward_scale", 1.0))}

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps: int) -> bool:
        ray = _ray()
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        weights = ray.put(policy_weights(self.policy))
        def fragment(actor, restarts):  # the restart count reseeds a rebuilt actor's episodes
            return actor.collect.remote(self.setup, weights, n_rollout_steps, self.gamma, restarts)

        return self.take_fragments(self.pool.run([fragment] * len(self.pool)), callback, rollout_buffer)
