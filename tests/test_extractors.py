"""The slot-set encoder: blind to slot order and to empty slots, and rebuilt from a checkpoint."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch as th

import arena
from egos.checkpoint import CheckpointError, LearnedEgo, load_policy, save_checkpoint
from egos.extractors import SlotSetExtractor, policy_kwargs
from egos.marl import SharedPPO

OBSERVATION = {"frame": "ego", "extra_fields": ["heading", "signals", "present"], "max_vehicles": 6}


def _grid_from_env(frame_stack: int):
    env = arena.parallel_env(n_egos=2, observation={**OBSERVATION, "frame_stack": frame_stack})
    try:
        observations, _ = env.reset(seed=2)
        for _ in range(10):
            observations, *_ = env.step({a: 1 for a in env.agents})
        layout = env.layout.describe()
        return np.stack([observations[a] for a in sorted(observations)]), layout, env.observation_space("ego_0")
    finally:
        env.close()


@pytest.mark.parametrize("frame_stack", [1, 2])
def test_features_ignore_slot_order_and_empty_slots(frame_stack):
    batch, layout, space = _grid_from_env(frame_stack)
    th.manual_seed(0)
    extractor = SlotSetExtractor(space, **SlotSetExtractor.spec_of(layout, [32, 16]))
    spec = SlotSetExtractor.spec_of(layout)
    fields, slots = len(spec["fields_per_slot"]), spec["slots"]
    present = spec["fields_per_slot"].index("present")
    grid = batch.reshape(len(batch), frame_stack, slots, fields)
    assert grid[:, :, 1:, present].sum() > 0, "the staged scene has no other vehicles"
    features = extractor(th.as_tensor(batch)).detach().numpy()
    assert features.shape == (len(batch), 32)

    shuffled = grid.copy()  # swap the vehicle slots around (the other-ego slot stays where it is)
    order = 2 + np.random.default_rng(0).permutation(slots - 2)
    shuffled[:, :, 2:, :] = grid[:, :, order, :]
    again = extractor(th.as_tensor(shuffled.reshape(len(batch), -1))).detach().numpy()
    assert again == pytest.approx(features, abs=1e-6)

    junk = grid.copy()  # anything in an empty slot must not matter
    empty = junk[..., present] == 0.0
    assert empty.any(), "the staged scene has no empty slot"
    junk[empty] = 7.0
    junk[..., present][empty] = 0.0
    with_junk = extractor(th.as_tensor(junk.reshape(len(batch), -1))).detach().numpy()
    assert with_junk == pytest.approx(features, abs=1e-6)

    moved = grid.copy()  # but a present vehicle does
    first_vehicle = np.argwhere(grid[0, -1, 2:, present] > 0)[0, 0] + 2
    moved[0, -1, first_vehicle, 1] += 0.5
    changed = extractor(th.as_tensor(moved.reshape(len(batch), -1))).detach().numpy()
    assert not np.allclose(changed[0], features[0])


def test_large_batches_encode_only_present_slots_as_the_dense_form_does():
    """A batch of at least SPARSE_FROM_ROWS runs phi on the present slots alone: the same
    features and gradients as the dense form on every slot, and junk in empty slots is ignored."""
    env = arena.parallel_env(n_egos=2, observation=OBSERVATION)
    rows = []
    try:
        for seed in range(3):
            observations, _ = env.reset(seed=seed)
            while env.agents and len(rows) < 40 * (seed + 1):
                rows += [observations[a] for a in sorted(observations)]
                observations, *_ = env.step({a: 1 for a in env.agents})
        layout, space = env.layout.describe(), env.observation_space("ego_0")
    finally:
        env.close()
    batch = th.as_tensor(np.array(rows, dtype=np.float32))
    assert len(batch) >= SlotSetExtractor.SPARSE_FROM_ROWS
    th.manual_seed(0)
    sparse = SlotSetExtractor(space, **SlotSetExtractor.spec_of(layout, [32, 16]))
    dense = SlotSetExtractor(space, **SlotSetExtractor.spec_of(layout, [32, 16]))
    dense.load_state_dict(sparse.state_dict())
    dense.SPARSE_FROM_ROWS = len(batch) + 1  # this instance keeps the dense form for the batch
    spec = SlotSetExtractor.spec_of(layout)
    present = spec["fields_per_slot"].index("present")
    grid = batch.numpy().reshape(len(batch), spec["slots"], len(spec["fields_per_slot"]))
    assert 0.0 < grid[:, 1:, present].mean() < 1.0, "the batch needs present and empty slots"

    features = sparse(batch)
    reference = dense(batch)
    assert features.detach().numpy() == pytest.approx(reference.detach().numpy(), abs=1e-6)
    (features ** 2).sum().backward()
    (reference ** 2).sum().backward()
    for (name, a), (_, b) in zip(sparse.named_parameters(), dense.named_parameters()):
        assert a.grad.numpy() == pytest.approx(b.grad.numpy(), rel=1e-5, abs=1e-5), name

    junk = grid.copy()
    empty = junk[..., present] == 0.0
    junk[empty] = 7.0
    junk[..., present][empty] = 0.0
    with_junk = sparse(th.as_tensor(junk.reshape(len(batch), -1))).detach().numpy()
    assert with_junk == pytest.approx(features.detach().numpy(), abs=1e-6)


def test_slot_set_needs_the_present_field():
    env = arena.parallel_env(n_egos=1, observation={"frame": "ego"})
    try:
        with pytest.raises(ValueError, match="present"):
            SlotSetExtractor(env.observation_space("ego_0"), **SlotSetExtractor.spec_of(env.layout.describe()))
    finally:
        env.close()


@pytest.mark.parametrize("extractor,shared", [("slot_set", True), ("slot_set", False), ("flat", False)])
def test_encoder_checkpoint_round_trip_gives_identical_actions_and_values(tmp_path, extractor, shared):
    env = arena.parallel_env(n_egos=2, observation=OBSERVATION)
    try:
        model = SharedPPO(env, n_steps=32, batch_size=32, n_epochs=1, seed=0, reward_scale=0.01,
                          policy_kwargs=policy_kwargs([32], extractor, env.layout.describe(), [16, 16], shared=shared))
        model.learn(total_timesteps=64)
        path = save_checkpoint(model.policy, tmp_path / "policy", algorithm="ppo",
                               observation_layout=env.layout.describe(), config={"env": {"observation": OBSERVATION}})
        observations, _ = env.reset(seed=5)
        batch = np.stack([observations[a] for a in sorted(observations)])
        actions, _ = model.policy.predict(batch, deterministic=True)
        policy, meta = load_policy(path)
        assert meta["features_extractor"]["class"] == extractor
        assert isinstance(policy.features_extractor, SlotSetExtractor) is (extractor == "slot_set")
        assert np.array_equal(policy.predict(batch, deterministic=True)[0], actions)
        # a value function with an encoder of its own comes back as one, with its own weights
        assert policy.share_features_extractor is shared and meta["features_extractor"].get("shared", True) is shared
        if not shared:
            assert policy.vf_features_extractor is not policy.pi_features_extractor
        obs_tensor = th.as_tensor(batch)
        assert th.equal(policy.predict_values(obs_tensor), model.policy.predict_values(obs_tensor))
        ego = LearnedEgo(path, env=env)
        assert ego.act({a: observations[a] for a in sorted(observations)}) == \
            {a: int(x) for a, x in zip(sorted(observations), actions)}
    finally:
        env.close()
    # a checkpoint naming an encoder this code does not have is one clear error
    meta_path = path / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["features_extractor"]["class"] = "transformer"
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="no architecture"):
        load_policy(path)
