"""The same seed gives the same episode bit for bit, across separate processes."""
from __future__ import annotations

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import hashlib, sys
    import numpy as np
    import arena
    seed = int(sys.argv[1])
    env = arena.parallel_env(channel={"loss_prob": 0.2, "latency_s": 0.2})
    digest = hashlib.sha256()
    actions = np.random.default_rng(123)
    for episode in range(3):
        observations, _ = env.reset(seed=seed if episode == 0 else None)
        while env.agents:
            for agent in sorted(observations):
                digest.update(observations[agent].tobytes())
            observations, rewards, *_ = env.step({a: int(actions.integers(3)) for a in env.agents})
            for agent in sorted(rewards):
                digest.update(np.float64(rewards[agent]).tobytes())
        digest.update(str(env.sumo_seed).encode())
    env.close()
    print(digest.hexdigest())
""")


def episode_digest(seed: int) -> str:
    result = subprocess.run([sys.executable, "-c", SCRIPT, str(seed)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    return result.stdout.strip().splitlines()[-1]


def test_same_seed_same_episodes_in_separate_processes():
    assert episode_digest(11) == episode_digest(11)


def test_another_seed_gives_other_episodes():
    assert episode_digest(11) != episode_digest(12)
