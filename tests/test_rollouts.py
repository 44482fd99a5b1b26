"""Ray rollout workers: a league end to end on a local Ray, and actors killed mid-unit."""
from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from arena.config import EnvConfig, config_from_dict
from egos.checkpoint import read_meta
from egos.learner import LearnerConfig, make_learner
from league.config import LEAGUE_OBSERVATION, load_league_config
from league.matches import Opponents, RoleView, play_match
from league.rollouts import RayPPO
from league.run import League
from league.store import LeagueStore
from tests.test_league import TINY, _weights

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def pool():
    from league.rollouts import WorkerPool

    workers = WorkerPool(2)
    workers.pids()  # both actors up before any test starts timing
    yield workers
    workers.close()
    ray.shutdown()


def _kill_later(pid: int, delay_s: float) -> threading.Thread:
    thread = threading.Thread(target=lambda: (time.sleep(delay_s), os.kill(pid, signal.SIGKILL)))
    thread.start()
    return thread


def test_a_killed_evaluation_actor_is_restarted_and_its_chunk_redone_whole(pool):
    base = EnvConfig(observation=LEAGUE_OBSERVATION)
    job = dict(ego_spec="scripted:cam_trusting", attacker_spec="scripted:active_evident", seeds=list(range(20)),
               base_env=base, scripted_sigma=0.3)
    expected = play_match(**job)  # in this process
    pool.play_matches([job])      # warm: both actors have imported everything
    started = time.perf_counter()
    pool.play_matches([job])      # how long a chunk takes on this host today (0.4 s on a fast one)
    chunk_s = time.perf_counter() - started
    restarts = sum(pool.restarts)
    pid = pool.pids()[0]
    killer = _kill_later(pid, chunk_s / 3)  # well inside the chunk, whatever the host's speed
    (rows,) = pool.play_matches([job])  # two chunks of 10 episodes, one per actor
    killer.join()
    assert sum(pool.restarts) == restarts + 1, "the kill should have hit a running chunk"
    assert pool.pids()[0] != pid                       # Ray restarted the actor
    assert len(rows) == len(expected) == 40            # exactly every drive, once
    key = lambda r: (r["seed"], r["agent"])            # noqa: E731
    assert [(key(r), r["outcome"], r["dt"]) for r in sorted(rows, key=key)] == \
        [(key(r), r["outcome"], r["dt"]) for r in sorted(expected, key=key)]


def test_a_killed_training_actor_drops_its_fragment_and_training_goes_on(pool):
    opponents = Opponents(("scripted:active_evident",), (1.0,))
    view_args = dict(base_env=EnvConfig(observation=LEAGUE_OBSERVATION), scripted_sigma=0.3, root=".")
    probe = RoleView("ego", opponents, seed=3, **view_args)  # for the spaces: its SUMO never starts
    model = make_learner(config_from_dict(LearnerConfig, {"ppo": {"n_steps": 256, "batch_size": 128, "n_epochs": 1}}),
                         probe, seed=3, layout=probe.layout, learner_class=RayPPO, pool=pool,
                         opponents=opponents, view_args=view_args)
    model.learn(total_timesteps=1)  # warm: the actors build their views
    started = time.perf_counter()
    model.learn(total_timesteps=1, reset_num_timesteps=True)  # how long a rollout's fragments take today
    rollout_s = time.perf_counter() - started
    restarts = sum(pool.restarts)
    killer = _kill_later(pool.pids()[1], rollout_s / 3)  # inside the first rollout, whatever the host's speed
    model.learn(total_timesteps=2 * 2 * 256 * 2, reset_num_timesteps=True)
    killer.join()
    model.parallel_env.close()
    assert sum(pool.restarts) == restarts + 1
    # two rollouts of 2 actors x 2 egos x 256 transitions: the lost fragment was redone, not spliced
    assert model.num_timesteps == 2 * 2 * 2 * 256
    assert model.rollout_buffer.full and model.rollout_buffer.buffer_size == 256


def test_a_two_generation_league_on_ray_repeats_itself_bit_for_bit(pool, tmp_path):
    """Two runs of one config on the same actors: the same snapshots, weights hash for weights
    hash, and the same matches (L47 found a remake of a league seed that differed from its
    original from the first attacker phase on; on one host and one pool this must not happen)."""
    config = load_league_config(None, {**TINY, "runtime": {"workers": 2}})
    for name in ("run", "again"):
        league = League(tmp_path / name, config, pool=pool)
        league.run()
        league.close()
    store = LeagueStore(tmp_path / "run")
    assert store.committed_phases() == 4
    names = ["ego@g0", "attacker@g0", "ego@g1", "attacker@g1"]
    assert {p.name for p in store.players() if not p.fixed} == set(names)
    assert all(m["drives"] == 2 * TINY["eval_episodes"] for m in store.matches())
    assert [(r["rollout_workers"], r["actor_restarts"]) for r in store.phase_provenance().values()] == [(2, 0)] * 4
    store.close()
    assert _weights(tmp_path / "run", names) == _weights(tmp_path / "again", names)
    drop = ("train_s", "evaluate_s")
    matches = [[{k: v for k, v in m.items() if k not in drop} for m in LeagueStore(tmp_path / r).matches()]
               for r in ("run", "again")]
    assert matches[0] == matches[1]


def test_an_actor_killed_while_a_league_phase_trains_is_recorded_and_changes_the_weights(pool, tmp_path):
    """A restart during training is one of the two ways a phase's weights can differ from a
    fault-free run's (its fragment is redone with new episodes; the other is another host): the
    phase's provenance and its checkpoint count it, and the weights do differ."""
    config = load_league_config(None, {**TINY, "generations": 1, "ego_steps": 2048, "runtime": {"workers": 2}})
    for name in ("warm", "clean"):  # the first on actors that may not have imported the learner yet
        clean = League(tmp_path / name, config, pool=pool)
        clean.run()
        clean.close()
    assert _weights(tmp_path / "warm", ["ego@g0"]) == _weights(tmp_path / "clean", ["ego@g0"])
    store = LeagueStore(tmp_path / "clean")
    train_s = store.phases()[0]["train_s"]  # phase 0's training on this host today, fault-free
    store.close()
    league = League(tmp_path / "faulty", config, pool=pool)
    killer = _kill_later(pool.pids()[1], 0.5 * train_s)  # inside phase 0's rollouts, whatever the host's speed
    league.run()
    league.close()
    killer.join()
    store = LeagueStore(tmp_path / "faulty")
    records = store.phase_provenance()
    store.close()
    assert [records[p]["actor_restarts"] for p in (0, 1)] == [1, 0], "the kill should have hit phase 0's training"
    assert read_meta(tmp_path / "faulty" / "checkpoints" / "ego@g0")["actor_restarts"] == 1
    assert _weights(tmp_path / "faulty", ["ego@g0"]) != _weights(tmp_path / "clean", ["ego@g0"])
