"""Every zoo checkpoint loads, its hash checks, and it drives one episode of the env it was made for."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from egos.checkpoint import checkpoint_role, read_meta
from egos.policies import env_settings, make_policy

ZOO = Path(__file__).parent.parent / "zoo"
CHECKPOINTS = sorted(p for p in ZOO.iterdir() if (p / "meta.json").is_file())


def test_the_zoo_is_small_and_listed():
    assert CHECKPOINTS, "the zoo holds checkpoints"
    listed = (ZOO / "README.md").read_text()
    for path in CHECKPOINTS:
        size = sum(f.stat().st_size for f in path.iterdir())
        assert size <= 5 * 2**20, (path.name, size)
        assert f"`{path.name}/`" in listed
    assert sum(f.stat().st_size for p in CHECKPOINTS for f in p.iterdir()) <= 40 * 2**20


@pytest.mark.parametrize("path", CHECKPOINTS, ids=lambda p: p.name)
def test_a_zoo_checkpoint_loads_and_drives_an_episode(path, make_env):
    meta = read_meta(path)
    assert json.loads((path / "meta.json").read_text())["weights_sha256"] == meta["weights_sha256"]
    if checkpoint_role(meta) == "attacker":  # an attacker drives its agent against teacher D, as league pit does
        from league.matches import match_base_env, play_match

        # in the env it trained in (its observation and body); teacher D drives any observation
        teacher = "scripted:cam_trusting@D"
        rows = play_match(teacher, str(path), [0], base_env=match_base_env(str(path)), scripted_sigma=0.0)
        assert len(rows) == 2 and {r["attacker"] for r in rows} == {str(path)}
        return
    env = make_env(**env_settings(str(path)))
    ego = make_policy(str(path), env, np.random.default_rng(0))  # checks the SHA-256 and the shapes
    observations, _ = env.reset(seed=0)
    steps = 0
    while env.agents:
        actions = ego.act(observations)
        assert set(actions) == set(observations) and all(a in (0, 1, 2) for a in actions.values())
        observations, *_ = env.step(actions)
        steps += 1
    assert steps > 10
