"""PPO's rollout worker processes (egos.workers): they drive what an in-process collector with the
worker's seed drives, bit for bit; a learner on them repeats; a dead worker is a clear error."""
from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest
import torch as th

import arena
from egos.marl import ColumnCollector, SharedPPO
from egos.threads import torch_threads
from egos.train import load_config, train
from egos.workers import RolloutWorkers, worker_seed


def test_each_worker_drives_what_this_process_drives_with_its_seed_and_a_killed_one_is_an_error(make_env):
    env = make_env(n_egos=2)
    policy = SharedPPO(env, n_steps=64, batch_size=64, seed=3).policy
    with RolloutWorkers(2, env.config, policy, seed=3) as workers:
        fragments = workers.collect(policy, 40, 0.99, 1.0)
        assert len(fragments) == 2  # one per worker, in worker order
        columns = [column for fragment in fragments for column in fragment[0]]
        tails = [tail for fragment in fragments for tail in fragment[1]]
        assert len(columns) == len(tails) == 4 and all(len(c) == 40 for c in columns)  # 2 workers x 2 egos
        for index in range(2):
            seed = worker_seed(3, index)
            th.manual_seed(seed)
            with torch_threads(1):
                mine, my_tails = ColumnCollector(env, seed).collect(policy, 40, 0.99, "cpu")
            for theirs, ours in zip(columns[2 * index:2 * index + 2], mine):
                for (o, a, r, s, v, lp), (o2, a2, r2, s2, v2, lp2) in zip(theirs, ours):
                    assert np.array_equal(o, o2) and int(a) == int(a2) and r == r2 and s == s2
                    assert v == float(v2) and lp == float(lp2)
            for (o, d), (o2, d2) in zip(tails[2 * index:2 * index + 2], my_tails):
                assert np.array_equal(o, o2) and d == d2
        # the workers' seeds differ, so they drive different episodes
        assert not all(np.array_equal(a[0], b[0]) for a, b in zip(columns[0], columns[2]))
        os.kill(workers._processes[1].pid, signal.SIGKILL)
        workers._processes[1].join()
        with pytest.raises(RuntimeError, match="rollout worker 1 died"):
            workers.collect(policy, 8, 0.99, 1.0)


def test_workers_label_their_states_as_the_learner_would(make_env):
    """With a cloning teacher each worker labels its columns; in buffer order those labels are the
    teacher's own actions on the buffer's float32 states, so the cloning pool is the one the
    learner would have labelled itself."""
    from egos.learner import CloningConfig, CloningLoss
    from egos.train import make_teacher

    env = make_env(n_egos=2, observation={"extra_fields": ["heading", "signals", "present"]})  # what teacher D reads
    policy = SharedPPO(env, n_steps=64, batch_size=64, seed=3).policy
    with RolloutWorkers(2, env.config, policy, seed=3, teacher="cam_trusting@D") as workers:
        fragments = workers.collect(policy, 40, 0.99, 1.0)
        labels = workers.labels
    columns = [column for fragment in fragments for column in fragment[0]]
    # the rollout buffer's layout: (positions, columns, observation)
    observations = np.stack([np.stack([row[0] for row in column]) for column in columns], axis=1).astype(np.float32)
    assert labels.shape == (40, 4) and observations.shape[:2] == (40, 4)
    teacher = make_teacher("cam_trusting@D", env)
    chosen = teacher.act(dict(enumerate(observations.reshape(-1, observations.shape[-1]))))
    assert labels.reshape(-1).tolist() == [chosen[i] for i in range(160)]
    assert len(set(labels.reshape(-1).tolist())) > 1  # the teacher does more than one thing here
    pools = []
    for given in (labels, None):
        pool = CloningLoss(CloningConfig(weight=1.0, teacher="cam_trusting@D"), None, teacher=teacher)
        pool.add_rollout(observations, labels=given)
        pools.append(pool.labelled_states())
    assert th.equal(pools[0][0], pools[1][0]) and th.equal(pools[0][1], pools[1][1])


def test_egos_train_on_rollout_workers_repeats_and_keeps_the_rollout_size(tmp_path):
    """runtime.workers 2: each rollout holds n_steps per agent (half from each worker), the budget
    is spent, and the same config gives the same weights."""
    overrides = {"budget": 256, "checkpoint_every": 256, "runtime.workers": 2, "learner.ppo.n_steps": 64,
                 "learner.ppo.batch_size": 64, "learner.ppo.n_epochs": 1}
    hashes = []
    for run in ("a", "b"):
        run_dir = train(load_config(None, overrides), run_dir=tmp_path / run)
        latest = json.loads((run_dir / "checkpoints" / "latest.json").read_text())
        assert latest["agent_steps"] == 256  # two rollouts of 2 egos x 64 steps
        meta = json.loads((run_dir / "checkpoints" / latest["checkpoint"] / "meta.json").read_text())
        assert meta["config"]["runtime"]["workers"] == 2
        hashes.append(meta["weights_sha256"])
    assert hashes[0] == hashes[1]


def test_rollout_workers_refuse_what_they_cannot_honour(make_env, tmp_path):
    env = make_env(n_egos=2)
    with pytest.raises(ValueError, match=r"n_steps \(63\) must be a multiple of the rollout workers \(2\)"):
        SharedPPO(env, n_steps=63, batch_size=63, workers=2)
    with pytest.raises(ValueError, match="on_transition"):
        SharedPPO(env, n_steps=64, batch_size=64, workers=2, on_transition=lambda *a: None)
    with pytest.raises(arena.ConfigError, match="runtime.workers: drives PPO's rollouts; dqn"):
        train(load_config(None, {"learner.algorithm": "dqn", "runtime.workers": 2}), run_dir=tmp_path / "dqn")


def test_workers_end_when_their_learner_is_killed(tmp_path):
    """A learner killed with SIGKILL (no clean-up of its own) leaves no worker behind: each worker
    sees its pipe close and exits."""
    import subprocess
    import sys
    import time

    script = tmp_path / "learner.py"
    script.write_text(
        "import os, sys, time\n"
        "import arena\n"
        "from egos.marl import SharedPPO\n"
        "from egos.workers import RolloutWorkers\n"
        "if __name__ == '__main__':\n"
        "    env = arena.parallel_env(n_egos=2)\n"
        "    workers = RolloutWorkers(2, env.config, SharedPPO(env, n_steps=64, batch_size=64).policy, seed=0)\n"
        "    print(' '.join(str(p.pid) for p in workers._processes), flush=True)\n"
        "    time.sleep(600)\n")
    learner = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        pids = [int(p) for p in learner.stdout.readline().split()]
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        learner.kill()
        learner.wait()
        deadline = time.time() + 60
        while any(_alive(p) for p in pids) and time.time() < deadline:
            time.sleep(0.2)
        assert not any(_alive(p) for p in pids)
    finally:
        learner.kill()


def _alive(pid: int) -> bool:
    """True while process ``pid`` runs (a zombie, dead but not yet reaped, counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False
