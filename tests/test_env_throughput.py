"""The env-throughput benchmark's baseline drives the env's own traffic.

``benchmarks/env_throughput.py`` compares the env with a bare libsumo loop that replays the
env's recorded vehicle commands; the ratio means something only if that loop drives the same
simulation. Checked here on the final vehicle states (bit for bit) and on SUMO's collisions.
"""
from __future__ import annotations

import numpy as np
import pytest

import arena
from tests.scripts import load_script

SCRIPT = "benchmarks/env_throughput.py"


@pytest.fixture(scope="module")
def benchmark():
    return load_script(SCRIPT)


def test_raw_loop_replays_the_envs_traffic_crashes_included(benchmark):
    env = arena.parallel_env(n_egos=2)
    try:
        seeds = [0, 1]  # seed 0's random drive ends in a crash
        replays = benchmark.record_commands(env, seeds, np.random.default_rng(0))
        commands = [name for replay in replays for _, name, _ in replay[3]]
        assert {"setSpeed", "setSpeedMode"} <= set(commands)  # the egos' actions and crash mode
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        while env.agents:
            env.step({a: int(rng.integers(3)) for a in env.agents})
        assert len(env.collisions()) >= 1  # the replayed drive has a crash for the loop to reproduce
        benchmark.run_raw(env, replays, check=True)  # raises unless the last states match bit for bit

        # a loop that drops the commands drives other traffic, and the check says so
        without = [(*r[:3], [], r[4]) for r in replays]
        with pytest.raises(RuntimeError, match="did not reproduce"):
            benchmark.run_raw(env, without, check=True)
    finally:
        env.close()
