"""Learned egos: the shared-policy adapter, training, and checkpoints that cannot execute code."""
from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
import torch as th

import arena
from egos.checkpoint import CheckpointError, LearnedEgo, load_policy, save_checkpoint
from egos.marl import SharedPPO
from egos.train import TrainConfig, load_config, train


class RecordingEnv:
    """Wraps a ParallelEnv and records, per agent, the observation each step acted on, and its reward and done."""

    def __init__(self, env):
        self.env = env
        self.log: dict[str, list] = {a: [] for a in env.possible_agents}
        self._obs = None

    def __getattr__(self, name):
        return getattr(self.env, name)

    def reset(self, **kwargs):
        self._obs, infos = self.env.reset(**kwargs)
        self._episode_start = {a: True for a in self._obs}
        return self._obs, infos

    def step(self, actions):
        observations, rewards, terminations, truncations, infos = self.env.step(actions)
        for agent in actions:
            self.log[agent].append((self._obs[agent].copy(), rewards[agent], terminations[agent] or truncations[agent],
                                    self._episode_start[agent], truncations[agent]))
            self._episode_start[agent] = False
        self._obs = observations
        return observations, rewards, terminations, truncations, infos


def test_every_ego_transition_reaches_its_own_column_and_finished_egos_add_none(make_env):
    env = RecordingEnv(make_env())
    model = SharedPPO(env, episode_seed=1, n_steps=80, batch_size=40, n_epochs=1, seed=0)
    model._setup_learn(total_timesteps=160, callback=None)
    model.collect_rollouts(model.env, model._init_callback(None), model.rollout_buffer, n_rollout_steps=80)
    buffer = model.rollout_buffer
    for k, agent in enumerate(env.possible_agents):
        recorded = env.log[agent][:80]
        assert len(recorded) == 80
        for pos, (obs, reward, done, start, truncated) in enumerate(recorded):
            assert np.array_equal(buffer.observations[pos, k], obs)
            assert bool(buffer.episode_starts[pos, k]) == start
            if not truncated:  # a truncated step's reward carries the bootstrap
                assert buffer.rewards[pos, k] == pytest.approx(reward)
    # no fake transitions: every recorded transition is one the agent really took (its done
    # transitions are followed in its column by a fresh episode start, never by filler)
    for k, agent in enumerate(env.possible_agents):
        for pos in range(79):
            if env.log[agent][pos][2]:
                assert buffer.episode_starts[pos + 1, k] == 1.0


def test_tiny_training_run_gives_a_checkpoint_that_loads_and_drives(tmp_path):
    config = load_config(None, {"budget": 256, "checkpoint_every": 128, "ppo.n_steps": 64, "ppo.batch_size": 64,
                                "ppo.n_epochs": 1})
    run_dir = train(config, tmp_path)
    latest = json.loads((run_dir / "checkpoints" / "latest.json").read_text())
    assert latest["agent_steps"] >= 256
    checkpoints = sorted((run_dir / "checkpoints").glob("step-*"))
    assert len(checkpoints) >= 2  # every 128 steps and at the end
    assert json.loads((run_dir / "config.json").read_text())["budget"] == 256
    assert list((run_dir / "tensorboard").rglob("events.out.tfevents.*"))
    env = arena.parallel_env()
    try:
        ego = LearnedEgo(run_dir / "checkpoints" / latest["checkpoint"], env=env)
        observations, _ = env.reset(seed=0)
        while env.agents:
            observations, *_ = env.step(ego.act(observations))
    finally:
        env.close()


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    env = arena.parallel_env()
    try:
        model = SharedPPO(env, n_steps=32, batch_size=32, n_epochs=1, seed=0)
        model.learn(total_timesteps=64)
        path = save_checkpoint(model.policy, tmp_path_factory.mktemp("ck") / "policy", algorithm="ppo",
                               observation_layout=env.layout.describe(), config={"env": {"observation": {}}})
        observations, _ = env.reset(seed=5)
        batch = np.stack([observations[a] for a in sorted(observations)])
        actions, _ = model.policy.predict(batch, deterministic=True)
    finally:
        env.close()
    return path, batch, actions


def test_save_load_round_trip_gives_identical_actions(checkpoint):
    path, batch, actions = checkpoint
    policy, meta = load_policy(path)
    again, _ = policy.predict(batch, deterministic=True)
    assert np.array_equal(again, actions)
    assert meta["algorithm"] == "ppo" and meta["observation"]["size"] == batch.shape[1]
    assert len(meta["weights_sha256"]) == 64 and "torch" in meta["versions"]


def copy_of(path, tmp_path):
    import shutil

    target = tmp_path / "copy"
    shutil.copytree(path, target)
    return target


def test_a_code_executing_payload_runs_nothing(checkpoint, tmp_path):
    path, _, _ = checkpoint
    target = copy_of(path, tmp_path)
    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    (target / "weights.safetensors").write_bytes(pickle.dumps(Payload()))
    meta = json.loads((target / "meta.json").read_text())
    import hashlib
    meta["weights_sha256"] = hashlib.sha256((target / "weights.safetensors").read_bytes()).hexdigest()
    (target / "meta.json").write_text(json.dumps(meta))  # even with a matching hash
    with pytest.raises(CheckpointError, match="not a safetensors file"):
        load_policy(target)
    assert not marker.exists()


def test_tampered_and_truncated_weights_are_one_clear_error(checkpoint, tmp_path):
    path, _, _ = checkpoint
    target = copy_of(path, tmp_path)
    data = (target / "weights.safetensors").read_bytes()
    (target / "weights.safetensors").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="SHA-256 does not match"):
        load_policy(target)
    (target / "weights.safetensors").write_bytes(data[:-1] + bytes([data[-1] ^ 1]))
    with pytest.raises(CheckpointError, match="SHA-256 does not match"):
        load_policy(target)


def test_observation_size_mismatch_names_both_sizes(checkpoint, make_env):
    path, batch, _ = checkpoint
    env = make_env(observation={"max_vehicles": 4})
    with pytest.raises(CheckpointError, match=f"size {batch.shape[1]}, the env gives {env.layout.size}"):
        LearnedEgo(path, env=env)


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="not a checkpoint"):
        load_policy(tmp_path / "nothing")


def test_train_config_rejects_unknown_keys_and_bad_values(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"budgett": 10}))
    with pytest.raises(arena.ConfigError, match="budgett: unknown config key; did you mean 'budget'"):
        load_config(bad, {})
    with pytest.raises(arena.ConfigError, match="sigma"):
        load_config(None, {"env.sigma": 1.5})
    with pytest.raises(arena.ConfigError, match="algorithm: must be one of"):
        load_config(None, {"algorithm": "a2c"})


def test_tiny_dqn_run_gives_a_checkpoint_that_loads(tmp_path):
    config = load_config(None, {"algorithm": "dqn", "budget": 300, "checkpoint_every": 300,
                                "dqn.learning_starts": 100, "dqn.buffer_size": 1000})
    run_dir = train(config, tmp_path)
    latest = json.loads((run_dir / "checkpoints" / "latest.json").read_text())
    policy, meta = load_policy(run_dir / "checkpoints" / latest["checkpoint"])
    assert meta["algorithm"] == "dqn"
    env = arena.parallel_env()
    try:
        ego = LearnedEgo(run_dir / "checkpoints" / latest["checkpoint"], env=env)
        observations, _ = env.reset(seed=0)
        actions = ego.act(observations)
        assert set(actions) == set(observations) and all(a in (0, 1, 2) for a in actions.values())
    finally:
        env.close()


def test_sigma_tables_on_synthetic_records(tmp_path):
    import pandas as pd

    from egos.tables import sigma_tables, write_tables

    rows = []
    for policy, sigma_train, dts in (("ppo", 0.0, [1.0, 0.0, 1.0, 0.5]), ("cam_trusting", float("nan"), [1.0, 1.0])):
        for dt in dts:
            outcome = "collision" if dt == 0 else "near_miss" if dt < 1 else "success"
            rows.append({"policy": policy, "sigma_train": sigma_train, "sigma": 0.3,
                         "adversary_mix": "active_evident:1", "dt": dt, "outcome": outcome})
    records = pd.DataFrame(rows)
    tables = sigma_tables(records)
    means, halves = tables["mean_dt"]
    assert means.loc["ppo (sigma_train 0)", "active_evident 0.3"] == pytest.approx(0.625)
    expected_half = 1.96 * np.std([1.0, 0.0, 1.0, 0.5], ddof=1) / 2.0
    assert halves.loc["ppo (sigma_train 0)", "active_evident 0.3"] == pytest.approx(expected_half)
    assert tables["collision_rate"][0].loc["ppo (sigma_train 0)", "active_evident 0.3"] == pytest.approx(0.25)
    assert tables["near_miss_rate"][0].loc["cam_trusting", "active_evident 0.3"] == 0.0
    markdown = write_tables(records, tmp_path).read_text()
    assert "0.625 ± " in markdown and (tmp_path / "mean_dt.png").stat().st_size > 1000


def test_sumo_driver_baseline_never_crashes_in_honest_traffic(make_env):
    from egos.policies import env_settings, make_policy

    env = make_env(**env_settings("sumo_driver"))
    policy = make_policy("sumo_driver", env, np.random.default_rng(0))
    for seed in range(10):
        observations, _ = env.reset(seed=seed)
        while env.agents:
            observations, _, terminations, _, infos = env.step(policy.act(observations))
            assert not any(infos[a].get("outcome") == "collision" for a in infos if terminations[a])


def test_demonstrations_carry_the_teachers_actions_and_discounted_returns(make_env):
    from egos.pretrain import collect_demonstrations
    from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo

    env = make_env(n_egos=1, observation=dict(REQUIRED_OBSERVATION))
    teacher = CamTrustingEgo(env)
    demos = collect_demonstrations(env, teacher, 2, rng=np.random.default_rng(3), gamma=0.9, reward_scale=0.01)
    assert sum(demos.outcomes.values()) == 2
    # replay the same two episodes: the same seeds give the same drives, action for action
    seeds = np.random.default_rng(3).integers(0, 2**31 - 1, size=2)
    expected_obs, expected_actions, expected_returns = [], [], []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        drive = []
        while env.agents:
            action = teacher.act(obs)
            next_obs, rewards, *_ = env.step(action)
            drive.append((obs["ego_0"], action["ego_0"], rewards["ego_0"] * 0.01))
            obs = next_obs
        tail = 0.0
        for o, a, r in reversed(drive):
            tail = r + 0.9 * tail
            expected_obs.append(o)
            expected_actions.append(a)
            expected_returns.append(tail)
    assert np.array_equal(demos.observations, np.array(expected_obs, dtype=np.float32))
    assert list(demos.actions) == expected_actions
    assert demos.returns == pytest.approx(expected_returns, abs=1e-6)
    assert set(demos.actions) >= {0, 2}, "the teacher never braked: a weak demonstration"


def test_dagger_demonstrations_are_the_drivers_drives_with_the_teachers_labels(make_env):
    from egos.pretrain import collect_demonstrations
    from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo
    from egos.scripted import KeepSpeedEgo

    env = make_env(n_egos=2, observation=dict(REQUIRED_OBSERVATION))
    teacher, driver = CamTrustingEgo(env), KeepSpeedEgo()
    demos = collect_demonstrations(env, teacher, 3, rng=np.random.default_rng(4), gamma=0.9, driver=driver)
    observations = []
    for seed in np.random.default_rng(4).integers(0, 2**31 - 1, size=3):
        obs, _ = env.reset(seed=int(seed))
        while env.agents:
            observations += [obs[a] for a in env.agents]
            obs, *_ = env.step(driver.act({a: obs[a] for a in env.agents}))
    # the same states as keep_speed's own drives (per ego, not in step order), labelled by the teacher
    assert sorted(map(bytes, demos.observations)) == sorted(bytes(np.float32(o)) for o in observations)
    assert list(demos.actions) == [teacher.act({"a": o})["a"] for o in demos.observations]
    assert set(demos.actions) != {1}, "keep_speed's own action everywhere: the labels are not the teacher's"


def test_behaviour_cloning_makes_the_policy_agree_with_its_teacher(tmp_path):
    config = load_config(None, {"budget": 64, "checkpoint_every": 64, "ppo.n_steps": 32, "ppo.batch_size": 32,
                                "ppo.n_epochs": 1, "ppo.reward_scale": 0.01, "pretrain.teacher": "cam_trusting",
                                "pretrain.episodes": 6, "pretrain.epochs": 20, "pretrain.dagger_rounds": 1,
                                "pretrain.dagger_episodes": 2,
                                "env.observation": {"extra_fields": ["heading", "signals", "present"]}})
    run_dir = train(config, tmp_path)
    summary = json.loads((run_dir / "pretrain.json").read_text())
    assert summary["teacher"] == "cam_trusting" and summary["transitions"] > 300
    assert summary["agreement"] > 0.8  # an untrained policy agrees on about a third
    (dagger_round,) = summary["dagger"]
    assert sum(dagger_round["clone_outcomes"].values()) == 2 * 2  # 2 episodes of the clone, 2 egos each
    assert 0.0 <= dagger_round["agreement_before"] <= 1.0
    clone, meta = load_policy(run_dir / "checkpoints" / "step-000000000")  # saved before PPO's first update
    assert meta["agent_steps"] == 0 and meta["wall_s"] > 0
    final, _ = load_policy(run_dir / "checkpoints" / json.loads((run_dir / "checkpoints" / "latest.json").read_text())["checkpoint"])
    assert any(not th.equal(a, b) for a, b in zip(clone.state_dict().values(), final.state_dict().values()))

    with pytest.raises(arena.ConfigError, match="pretrain.teacher"):  # the teacher must be able to drive this env
        train(load_config(None, {"budget": 64, "pretrain.teacher": "cam_trusting", "pretrain.episodes": 1}), tmp_path)
    with pytest.raises(arena.ConfigError, match="pretrain.teacher"):
        load_config(None, {"algorithm": "dqn", "pretrain.teacher": "cam_trusting"})


@pytest.mark.parametrize("shared", [True, False])
def test_critic_warmup_moves_only_the_value_function_until_it_ends(tmp_path, shared):
    settings = {"checkpoint_every": 64, "ppo.n_steps": 32, "ppo.batch_size": 32, "ppo.n_epochs": 2,
                "ppo.reward_scale": 0.01, "ppo.share_features_extractor": shared, "ppo.extractor": "slot_set",
                "ppo.extractor_hidden": [16], "ppo.net_arch": [16], "pretrain.teacher": "cam_trusting",
                "pretrain.episodes": 1, "pretrain.epochs": 1,
                "env.observation": {"extra_fields": ["heading", "signals", "present"]}}

    def changed(run_dir):
        """Per part of the policy: did PPO move it from the clone (step 0) to the end?"""
        checkpoints = run_dir / "checkpoints"
        clone = load_policy(checkpoints / "step-000000000")[0].state_dict()
        final = load_policy(checkpoints / json.loads((checkpoints / "latest.json").read_text())["checkpoint"])[0].state_dict()
        parts = {"action_net": "action_net.", "policy_mlp": "mlp_extractor.policy_net.",
                 "value_net": "value_net.", "value_mlp": "mlp_extractor.value_net."}
        if not shared:  # (a shared encoder learns from the value loss either way)
            parts.update(policy_encoder="pi_features_extractor.", value_encoder="vf_features_extractor.")
        return {part: any(not th.equal(clone[k], final[k]) for k in clone if k.startswith(prefix))
                for part, prefix in parts.items()}

    during = changed(train(load_config(None, {**settings, "budget": 128, "ppo.critic_warmup_steps": 128}),
                           tmp_path / "during"))
    assert during.pop("value_net") and during.pop("value_mlp")
    assert during.pop("value_encoder", True)
    assert not any(during.values()), during  # every actor part as cloned
    after = changed(train(load_config(None, {**settings, "budget": 128, "ppo.critic_warmup_steps": 64}),
                          tmp_path / "after"))
    assert after["action_net"] and after["policy_mlp"] and after.get("policy_encoder", True)
    with pytest.raises(arena.ConfigError, match="ppo.critic_warmup_steps"):
        load_config(None, {"ppo.critic_warmup_steps": -1})


def test_teacher_params_reach_the_teacher_and_bad_ones_are_refused(make_env):
    import dataclasses

    from egos.policies import env_settings, make_policy
    from egos.rule_based import REQUIRED_OBSERVATION

    env = make_env(n_egos=1, observation=dict(REQUIRED_OBSERVATION))
    careful = make_policy("cam_trusting", env, np.random.default_rng(0), {"margin_s": 3.5})
    assert careful.params.margin_s == 3.5 and careful.params.headway_s == 1.2
    with pytest.raises(ValueError, match="no parameter 'margin'"):
        make_policy("cam_trusting", env, np.random.default_rng(0), {"margin": 3.5})
    with pytest.raises(ValueError, match="keep_speed takes no parameters"):
        make_policy("keep_speed", env, np.random.default_rng(0), {"margin_s": 3.5})
    # the same variant by name alone (how egos.evaluate takes it); its records carry the name
    named = make_policy("cam_trusting:margin_s=3.5:right_of_way=true", env, np.random.default_rng(0))
    assert named.params == dataclasses.replace(careful.params, right_of_way=True)
    assert named.name == "cam_trusting:margin_s=3.5:right_of_way=true"
    for bad, message in (("cam_trusting:margin=3", "no parameter 'margin'"), ("cam_trusting:margin_s", "field=value"),
                         ("cam_trusting:margin_s=wide", "number or true/false"),
                         ("cam_trusting:right_of_way=2", "expected true or false"),
                         ("cam_trusting:margin_s=3:margin_s=2", "margin_s is given twice")):
        with pytest.raises(ValueError, match=message):
            env_settings(bad)

    config = load_config(None, {"pretrain.teacher": "cam_trusting", "pretrain.teacher_params": {"margin_s": 3.0}})
    assert dict(config.pretrain.teacher_params) == {"margin_s": 3.0}
    with pytest.raises(arena.ConfigError, match="pretrain.teacher_params: cam_trusting has no parameter 'margin'"):
        load_config(None, {"pretrain.teacher": "cam_trusting", "pretrain.teacher_params": {"margin": 3.0}})
    # a switch takes true or false, a number a number: each mix-up names the parameter
    config = load_config(None, {"pretrain.teacher": "cam_trusting", "pretrain.teacher_params": {"right_of_way": True}})
    assert make_policy("cam_trusting", env, np.random.default_rng(0), config.pretrain.teacher_params).params.right_of_way
    with pytest.raises(arena.ConfigError, match="'right_of_way': expected true or false, got 1"):
        load_config(None, {"pretrain.teacher": "cam_trusting", "pretrain.teacher_params": {"right_of_way": 1}})
    with pytest.raises(ValueError, match="'margin_s': expected a number, got True"):
        make_policy("cam_trusting", env, np.random.default_rng(0), {"margin_s": True})
    with pytest.raises(arena.ConfigError, match="pretrain.teacher_params: only the cam_trusting teacher"):
        load_config(None, {"pretrain.teacher": "keep_speed", "pretrain.teacher_params": {"margin_s": 3.0}})


def test_learners_without_tensorboard_and_closed_sims_leave_nothing_in_the_temp_folder(make_env, tmp_path, monkeypatch):
    import tempfile

    from egos.marl import SharedDQN

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    env = make_env(n_egos=2)
    SharedPPO(env, n_steps=16, batch_size=16, n_epochs=1, verbose=0).learn(32)
    SharedDQN(env, learning_starts=8, buffer_size=64, verbose=0).learn(16)
    assert list(tmp_path.glob("arena-sumo-*.log")), "the running SUMO should have its error log here"
    env.close()
    left = sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(("SB3-", "arena-sumo-")))
    assert left == []  # no SB3-<time> folders, no SUMO log


def toy_demonstrations(n: int):
    """``n`` synthetic demonstrations of 4 features whose teacher picks the largest of the first 3."""
    from egos.pretrain import Demonstrations

    rng = np.random.default_rng(0)
    observations = rng.normal(size=(n, 4)).astype(np.float32)
    return Demonstrations(observations, observations[:, :3].argmax(1), rng.normal(size=n).astype(np.float32), {})


def toy_policy(net_arch, **kwargs):
    """A small SB3 actor-critic for :func:`toy_demonstrations`, seeded."""
    import gymnasium
    from stable_baselines3.common.policies import ActorCriticPolicy

    th.manual_seed(0)
    return ActorCriticPolicy(gymnasium.spaces.Box(-np.inf, np.inf, (4,), np.float32), gymnasium.spaces.Discrete(3),
                             lr_schedule=lambda _: 0.0, net_arch=net_arch, **kwargs)


def test_cloning_learning_rate_falls_geometrically_to_its_end(monkeypatch):
    from egos import pretrain
    from egos.pretrain import PretrainConfig, clone

    seen = []

    class RecordingAdam(th.optim.Adam):
        def step(self, *args, **kwargs):
            seen.append(self.param_groups[0]["lr"])
            return super().step(*args, **kwargs)

    monkeypatch.setattr(pretrain.th.optim, "Adam", RecordingAdam)
    demos = toy_demonstrations(64)

    def fit(**settings):
        seen.clear()
        policy = toy_policy([8])
        clone(policy, demos, PretrainConfig(epochs=3, batch_size=32, learning_rate=1e-3, **settings), seed=0)
        return policy.state_dict(), list(seen)

    constant, rates = fit()
    assert rates == [1e-3] * 6  # 3 epochs of 2 batches
    same, _ = fit(learning_rate_end=1e-3)
    assert all(th.equal(constant[k], same[k]) for k in constant)  # the default path is unchanged
    _, rates = fit(learning_rate_end=1e-5)
    assert rates[:2] == [1e-3] * 2 and rates[2:4] == pytest.approx([1e-4] * 2) and rates[4:] == pytest.approx([1e-5] * 2)
    with pytest.raises(arena.ConfigError, match="pretrain.learning_rate_end"):
        load_config(None, {"pretrain.learning_rate_end": 1e-2})


@pytest.mark.parametrize("path", sorted((Path(__file__).parent.parent / "configs").glob("*.json")), ids=lambda p: p.name)
def test_every_committed_config_loads(path):
    """The configs the README names parse with their own loader (unknown keys would be errors)."""
    from arena.config import config_from_dict
    from egos.sweep import SweepConfig
    from league.config import load_league_config

    if path.name.startswith("league_"):
        load_league_config(path)
    elif path.name.startswith("fig2_"):
        config_from_dict(SweepConfig, json.loads(path.read_text()))
    else:
        load_config(path, {})


def test_cloning_term_holds_the_policy_to_its_teacher_while_ppo_pulls_it_away(tmp_path, make_env):
    """With a learning rate that makes PPO wander off, a run with the cloning term ends closer
    to its teacher (agreement on fresh teacher states) than the same run without it; during a
    critic warm-up the term leaves the actor as cloned."""
    from egos.policies import make_policy
    from egos.pretrain import agreement, collect_demonstrations

    observation = {"extra_fields": ["heading", "signals", "present"]}
    settings = {"budget": 512, "checkpoint_every": 512, "ppo.n_steps": 32, "ppo.batch_size": 64, "ppo.n_epochs": 4,
                "ppo.learning_rate": 1e-2, "ppo.ent_coef": 0.05, "ppo.reward_scale": 0.01,
                "pretrain.teacher": "cam_trusting", "pretrain.episodes": 8, "pretrain.epochs": 20,
                "env.observation": observation}

    def final_policy(run_dir):
        checkpoints = run_dir / "checkpoints"
        return load_policy(checkpoints / json.loads((checkpoints / "latest.json").read_text())["checkpoint"])[0]

    env = make_env(observation=observation)
    teacher = make_policy("cam_trusting", env, np.random.default_rng(0))
    states = collect_demonstrations(env, teacher, 4, rng=np.random.default_rng(123), gamma=0.99)
    env.close()  # libsumo: one simulation per process, and each run below starts its own
    plain = agreement(final_policy(train(load_config(None, settings), tmp_path / "plain")), states)
    held = agreement(final_policy(train(load_config(None, {**settings, "pretrain.cloning_term_steps": 30}),
                                        tmp_path / "held")), states)
    assert held > plain + 0.1, (held, plain)  # measured: 0.67 against 0.50 (the clone: 0.64)

    frozen_dir = train(load_config(None, {**settings, "budget": 128, "ppo.critic_warmup_steps": 128,
                                          "pretrain.cloning_term_steps": 30}), tmp_path / "frozen")
    clone = load_policy(frozen_dir / "checkpoints" / "step-000000000")[0].state_dict()
    final = final_policy(frozen_dir).state_dict()
    assert all(th.equal(clone[k], final[k]) for k in clone if k.startswith("action_net."))
    with pytest.raises(arena.ConfigError, match="pretrain.cloning_term_steps"):
        load_config(None, {"pretrain.cloning_term_steps": 5})  # nothing to clone without a teacher


def test_cloning_term_relabel_adds_every_rollout_state_with_the_teachers_label(make_env):
    """With a teacher, the cloning term takes each rollout's observations (every one a real
    transition of some ego) with the teacher's action for each, also during a critic warm-up."""
    from egos.marl import SharedPPO
    from egos.policies import make_policy
    from egos.pretrain import CloningTerm, collect_demonstrations

    observation = {"extra_fields": ["heading", "signals", "present"]}
    env = make_env(observation=observation)
    teacher = make_policy("cam_trusting", env, np.random.default_rng(0))
    demos = collect_demonstrations(env, teacher, 1, rng=np.random.default_rng(5), gamma=0.99)
    model = SharedPPO(env, episode_seed=3, n_steps=32, batch_size=32, n_epochs=1, seed=0)
    model.policy.action_net.requires_grad_(False)  # as in a critic warm-up: labels, no cloning steps
    term = CloningTerm(demos, steps=3, batch_size=16, seed=0, teacher=teacher)
    model.learn(total_timesteps=128, callback=term)
    rollouts = model.num_timesteps // (32 * len(env.possible_agents))
    assert rollouts == 2 and term.labelled == len(demos.actions) + rollouts * 32 * len(env.possible_agents)
    # the last rollout's states (the PPO update reordered the buffer, so compared as sorted rows)
    last = model.rollout_buffer.observations.reshape(-1, model.rollout_buffer.observations.shape[-1])
    states, labels = th.cat(term.observations)[-len(last):].numpy(), th.cat(term.actions)[-len(last):]
    assert np.array_equal(np.unique(states, axis=0), np.unique(last, axis=0)) and len(states) == len(last)
    expected = teacher.act(dict(enumerate(states)))
    assert labels.tolist() == [expected[i] for i in range(len(states))]
    assert len(set(labels.tolist())) > 1  # the teacher did more than one thing on these states
    with pytest.raises(arena.ConfigError, match="pretrain.cloning_term_relabel"):
        load_config(None, {"pretrain.teacher": "cam_trusting", "pretrain.cloning_term_relabel": True})
    with pytest.raises(arena.ConfigError, match="pretrain.fit_threads"):
        load_config(None, {"pretrain.fit_threads": 0})


def test_the_fit_runs_on_fit_threads_and_restores_the_thread_count(monkeypatch):
    """PPO's one thread is back after a fit that ran on fit_threads."""
    from egos.pretrain import PretrainConfig, clone

    demos, policy = toy_demonstrations(32), toy_policy([8])
    seen = []
    evaluate = policy.evaluate_actions
    monkeypatch.setattr(policy, "evaluate_actions", lambda *a: (seen.append(th.get_num_threads()), evaluate(*a))[1])
    before = th.get_num_threads()
    th.set_num_threads(1)
    try:
        clone(policy, demos, PretrainConfig(epochs=1, batch_size=16, fit_threads=2), seed=0)
        assert seen == [2, 2] and th.get_num_threads() == 1
    finally:
        th.set_num_threads(before)


def test_update_threads_apply_between_rollouts_only(make_env, monkeypatch):
    """SharedPPO(update_threads=2): the rollout-end callbacks and PPO's update run on 2 torch
    threads, the driving on the process's 1."""
    from stable_baselines3.common.callbacks import BaseCallback

    seen = {"step": set(), "rollout_end": set(), "update": set()}

    class Record(BaseCallback):
        def _on_step(self):
            seen["step"].add(th.get_num_threads())
            return True

        def _on_rollout_end(self):
            seen["rollout_end"].add(th.get_num_threads())

    model = SharedPPO(make_env(), episode_seed=0, n_steps=16, batch_size=32, n_epochs=1, seed=0, update_threads=2)
    evaluate = model.policy.evaluate_actions
    monkeypatch.setattr(model.policy, "evaluate_actions",
                        lambda *a: (seen["update"].add(th.get_num_threads()), evaluate(*a))[1])
    before = th.get_num_threads()
    th.set_num_threads(1)
    try:
        model.learn(total_timesteps=64, callback=Record())
        assert seen == {"step": {1}, "rollout_end": {2}, "update": {2}} and th.get_num_threads() == 1
    finally:
        th.set_num_threads(before)
    with pytest.raises(arena.ConfigError, match="ppo.update_threads"):
        load_config(None, {"ppo.update_threads": 0})


def test_a_fit_without_the_value_term_leaves_the_value_function_as_it_was():
    """value_coef 0: the actor learns its teacher, the value function is not touched."""
    from egos.pretrain import PretrainConfig, clone

    demos, policy = toy_demonstrations(256), toy_policy([16], share_features_extractor=False)
    before = {k: v.clone() for k, v in policy.state_dict().items()}
    stats = clone(policy, demos, PretrainConfig(epochs=30, batch_size=64, learning_rate=1e-2, value_coef=0.0), seed=0)
    after = policy.state_dict()
    assert "value_loss" not in stats and stats["agreement"] > 0.9
    assert all(th.equal(before[k], after[k]) for k in before if k.startswith(("value_net.", "mlp_extractor.value_net.")))
    assert not th.equal(before["action_net.weight"], after["action_net.weight"])


def test_action_weights_move_an_ambiguous_state_towards_the_heavier_label():
    """Cost-sensitive cloning: one state the teacher labelled "speed up" and "slow down" equally
    often. A plain fit learns 1/2 each; slow-down labels weighing 3 times as much make the
    weighted cross-entropy's minimum p(slow down) = 3/4."""
    from egos.pretrain import Demonstrations, PretrainConfig, clone, weighted_cross_entropy

    def fitted_probabilities(action_weights):
        n = 256
        demos = Demonstrations(np.ones((n, 4), np.float32), np.tile([0, 2], n // 2), np.zeros(n, np.float32), {})
        policy = toy_policy([8])
        clone(policy, demos, PretrainConfig(epochs=40, batch_size=64, learning_rate=1e-2, value_coef=0.0,
                                            action_weights=action_weights), seed=0)
        with th.no_grad():
            return policy.get_distribution(th.ones(1, 4)).distribution.probs[0].numpy()

    plain, weighted = fitted_probabilities(None), fitted_probabilities((1.0, 1.0, 3.0))
    assert abs(plain[2] - 0.5) < 0.02 and abs(plain[0] - 0.5) < 0.02, plain
    assert abs(weighted[2] - 0.75) < 0.02 and abs(weighted[0] - 0.25) < 0.02, weighted
    # the loss itself: a weighted mean of minus the labels' log-probabilities
    log_prob, labels = th.log(th.tensor([0.5, 0.25, 0.125])), th.tensor([0, 1, 2])
    loss = weighted_cross_entropy(log_prob, labels, th.tensor([1.0, 2.0, 5.0]))
    assert th.isclose(loss, -(log_prob * th.tensor([1.0, 2.0, 5.0])).sum() / 8.0)
    assert th.isclose(weighted_cross_entropy(log_prob, labels, None), -log_prob.mean())
    for bad in ([1.0, 2.0], [1.0, 0.0, 1.0]):
        with pytest.raises(arena.ConfigError, match="pretrain.action_weights"):
            load_config(None, {"pretrain.action_weights": bad})


def test_evaluate_max_episode_s_replaces_the_time_limit(tmp_path):
    """The same seeds driven with the drive test's 60 s and with a 10 s limit: every drive that
    needed longer than 10 s times out under the short limit, and the run's config records it."""
    from arena.records import read_records
    from egos.evaluate import main as evaluate_main

    common = ["--policy", "cam_trusting", "--sigma", "0", "--episodes", "2"]
    full = read_records(evaluate_main(common + ["--out", str(tmp_path / "full")]) / "records")
    short_dir = evaluate_main(common + ["--max-episode-s", "10", "--out", str(tmp_path / "short")])
    short = read_records(short_dir / "records")
    assert (full["outcome"] == "success").any()
    assert (short["outcome"] == "timeout").all()  # 200 m of approach alone take 14 s at the limit
    cells = json.loads((short_dir / "config.json").read_text())["cells"]
    assert all(cell["settings"]["max_episode_s"] == 10.0 for cell in cells)


def test_evaluate_refuses_two_policies_that_would_share_a_record_name(checkpoint, tmp_path):
    """Records are grouped by policy name, so two checkpoints whose run folder and step read the
    same (runs started in the same second under two output folders) would be pooled into one
    row: refused before any driving, naming both."""
    import shutil

    from egos.evaluate import evaluate

    path = checkpoint[0]
    twin = tmp_path / "elsewhere" / Path(path).name
    shutil.copytree(path, twin)
    with pytest.raises(ValueError, match="would both be recorded as"):
        evaluate([str(path), str(twin)], [0.0], ["honest"], [0], records_dir=tmp_path / "records", run="twins")
    with pytest.raises(ValueError, match="would both be recorded as 'cam_trusting'"):
        evaluate(["cam_trusting", "cam_trusting"], [0.0], ["honest"], [0], records_dir=tmp_path / "records", run="twins")
    assert not (tmp_path / "records").exists()


def test_evaluate_drives_on_one_thread_and_gives_the_callers_count_back(tmp_path, monkeypatch):
    """Drive tests run on one torch thread (a learned ego's forward pass is tiny), and a caller
    that trains next (a sweep) finds its own thread count again."""
    from egos import evaluate as evaluate_module

    seen = []
    drive = evaluate_module.run_drive_tests
    monkeypatch.setattr(evaluate_module, "run_drive_tests",
                        lambda *a, **k: (seen.append(th.get_num_threads()), drive(*a, **k))[1])
    before = th.get_num_threads()
    th.set_num_threads(2)
    try:
        evaluate_module.evaluate(["keep_speed"], [0.0], ["honest"], [0], records_dir=tmp_path / "records", run="threads")
        assert seen == [1] and th.get_num_threads() == 2
    finally:
        th.set_num_threads(before)


def test_episode_workers_give_the_warm_start_this_process_gives(make_env):
    """pretrain.workers 2: the teacher's episodes and a DAgger round's clone-driven ones, driven
    in two spawned processes, give the demonstrations, outcomes and fitted weights of driving
    them here, bit for bit: the clone's weights reach the workers before each round, into a
    policy of the same build (two encoders here, which SB3's constructor recipe leaves out)."""
    from egos.marl import SharedPPO
    from egos.policies import make_policy
    from egos.pretrain import PretrainConfig, fit_to_teacher

    env = make_env(observation={"extra_fields": ["heading", "signals", "present"]})
    teacher = make_policy("cam_trusting", env, np.random.default_rng(0))
    results = []
    for workers in (1, 2):
        policy = SharedPPO(env, episode_seed=0, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                           policy_kwargs={"share_features_extractor": False}).policy
        config = PretrainConfig(teacher="cam_trusting", episodes=3, epochs=10, learning_rate=0.03, dagger_rounds=1, dagger_episodes=3,
                                dagger_epochs=1, fit_threads=1, workers=workers)
        stats, demos = fit_to_teacher(policy, env, teacher, config, seed=4, gamma=0.99, reward_scale=0.01)
        results.append((stats, demos, {k: v.clone() for k, v in policy.state_dict().items()}))
    (serial, serial_demos, serial_weights), (parallel, parallel_demos, parallel_weights) = results
    assert serial == parallel and serial["dagger"][0]["clone_outcomes"]
    for field in ("observations", "actions", "returns"):
        assert np.array_equal(getattr(serial_demos, field), getattr(parallel_demos, field)), field
    assert all(th.equal(serial_weights[k], parallel_weights[k]) for k in serial_weights)
    with pytest.raises(arena.ConfigError, match="pretrain.workers"):
        load_config(None, {"pretrain.workers": 0})
