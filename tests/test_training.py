"""Learned egos: the shared-policy adapter, training, and checkpoints that cannot execute code."""
from __future__ import annotations

import dataclasses
import json
import time
import pickle
from pathlib import Path

import numpy as np
import pytest
import torch as th

import arena
from arena.splits import draw_training_seed
from egos.checkpoint import CheckpointError, LearnedEgo, load_policy, save_checkpoint
from egos.marl import SharedPPO
from arena.config import config_from_dict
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
    config = load_config(None, {"budget": 256, "checkpoint_every": 128, "learner.ppo.n_steps": 64, "learner.ppo.batch_size": 64,
                                "learner.ppo.n_epochs": 1})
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


SAVE_AGAIN = """
import sys
from egos.checkpoint import load_policy, save_checkpoint
policy, meta = load_policy(sys.argv[1])
save_checkpoint(policy, sys.argv[2], algorithm="ppo", observation_layout=meta["observation"]["layout"], config={})
"""


def test_the_same_weights_are_the_same_file_in_separate_processes(tmp_path):
    # A slot-set policy names its actor's extractor twice (features_extractor and
    # pi_features_extractor), and safetensors' metadata order changes from process to process
    import subprocess
    import sys

    from egos.checkpoint import stored_tensors

    zoo = Path(__file__).parent.parent / "zoo" / "warm_start_s0"
    policy, _ = load_policy(zoo)
    assert stored_tensors(policy)[1]  # the case with aliased tensors
    for name in ("a", "b"):
        result = subprocess.run([sys.executable, "-c", SAVE_AGAIN, str(zoo), str(tmp_path / name)],
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
    first, second = ((tmp_path / n / "weights.safetensors").read_bytes() for n in ("a", "b"))
    assert first == second
    again, _ = load_policy(tmp_path / "a")
    saved, loaded = policy.state_dict(), again.state_dict()
    assert saved.keys() == loaded.keys() and all(th.equal(saved[k], loaded[k]) for k in saved)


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
    with pytest.raises(arena.ConfigError, match="learner.algorithm: must be one of"):
        load_config(None, {"learner.algorithm": "a2c"})
    with pytest.raises(arena.ConfigError, match="ppo: unknown config key"):  # the old flat section
        config_from_dict(TrainConfig, {"ppo": {"n_steps": 64}})
    with pytest.raises(arena.ConfigError, match="runtime.ray_address: egos.train cannot use it"):
        load_config(None, {"runtime.ray_address": "auto"})
    with pytest.raises(arena.ConfigError, match="wall_budget_s: must be positive"):
        load_config(None, {"wall_budget_s": 0})
    cloning_without_states = load_config(None, {"learner.cloning.weight": 0.1})
    with pytest.raises(arena.ConfigError, match="cloning.weight: no labelled states: there is no init checkpoint"):
        train(cloning_without_states, tmp_path / "run")
    assert not list(tmp_path.rglob("*.safetensors"))


def test_a_wall_budget_stops_learning_early_and_saves_where_it_stopped(tmp_path):
    """wall_budget_s ends the run long before its agent-step budget; the last checkpoint is saved
    at the step it stopped on and says how long the run took."""
    config = load_config(None, {"budget": 1_000_000, "checkpoint_every": 1_000_000, "wall_budget_s": 3,
                                "learner.ppo.n_steps": 64, "learner.ppo.batch_size": 64, "learner.ppo.n_epochs": 1})
    started = time.time()
    run_dir = train(config, tmp_path)
    assert time.time() - started < 60
    latest = json.loads((run_dir / "checkpoints" / "latest.json").read_text())
    assert 0 < latest["agent_steps"] < 1_000_000
    meta = json.loads((run_dir / "checkpoints" / latest["checkpoint"] / "meta.json").read_text())
    assert meta["agent_steps"] == latest["agent_steps"] and meta["wall_s"] >= 3


def test_a_run_folder_of_another_config_is_refused_and_keeps_its_run(tmp_path):
    """--run-dir into a folder that holds another config's run would mix the two runs' checkpoints
    under the first one's config.json: refused, naming the fields, before anything is written; the
    same config (its runtime aside) runs there again."""
    config = load_config(None, {"budget": 64, "checkpoint_every": 64, "learner.ppo.n_steps": 32,
                                "learner.ppo.batch_size": 32, "learner.ppo.n_epochs": 1})
    run_dir = train(config, run_dir=tmp_path / "run")
    kept = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    other = dataclasses.replace(config, seed=1, learner=dataclasses.replace(
        config.learner, ppo=dataclasses.replace(config.learner.ppo, learning_rate=1e-5)))
    with pytest.raises(arena.ConfigError, match=r"^learner.ppo.learning_rate, seed: differs from the config that made "):
        train(other, run_dir=run_dir)
    assert {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()} == kept
    train(dataclasses.replace(config, runtime=dataclasses.replace(config.runtime, update_threads=2)), run_dir=run_dir)


def test_tiny_dqn_run_gives_a_checkpoint_that_loads(tmp_path):
    config = load_config(None, {"learner.algorithm": "dqn", "budget": 300, "checkpoint_every": 300,
                                "learner.dqn.learning_starts": 100, "learner.dqn.buffer_size": 1000})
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
        for seed, dt in enumerate(dts):  # one drive per episode: no clustering
            outcome = "collision" if dt == 0 else "near_miss" if dt < 1 else "success"
            rows.append({"policy": policy, "sigma_train": sigma_train, "sigma": 0.3, "seed": seed,
                         "adversary_mix": "active_evident:1", "dt": dt, "outcome": outcome})
    records = pd.DataFrame(rows)
    tables = sigma_tables(records)
    means, halves = tables["mean_dt"]
    assert means.loc["ppo (sigma_train 0)", "active_evident 0.3"] == pytest.approx(0.625)
    # four singleton clusters: the cluster-robust variance is the sample variance over n
    expected_half = 1.959964 * np.std([1.0, 0.0, 1.0, 0.5], ddof=1) / 2.0
    low, high = halves.loc["ppo (sigma_train 0)", "active_evident 0.3"]
    assert (high - low) / 2 == pytest.approx(expected_half, rel=1e-5)
    assert tables["collision_rate"][0].loc["ppo (sigma_train 0)", "active_evident 0.3"] == pytest.approx(0.25)
    assert tables["near_miss_rate"][0].loc["cam_trusting", "active_evident 0.3"] == 0.0
    low, high = tables["near_miss_rate"][1].loc["cam_trusting", "active_evident 0.3"]
    assert low == 0.0 < high  # Wilson: no +-0 at a rate of 0
    markdown = write_tables(records, tmp_path).read_text()
    assert "0.625 [" in markdown and (tmp_path / "mean_dt.png").stat().st_size > 1000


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
    rng = np.random.default_rng(3)
    seeds = [draw_training_seed(rng) for _ in range(2)]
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
    rng = np.random.default_rng(4)
    for seed in [draw_training_seed(rng) for _ in range(3)]:
        obs, _ = env.reset(seed=int(seed))
        while env.agents:
            observations += [obs[a] for a in env.agents]
            obs, *_ = env.step(driver.act({a: obs[a] for a in env.agents}))
    # the same states as keep_speed's own drives (per ego, not in step order), labelled by the teacher
    assert sorted(map(bytes, demos.observations)) == sorted(bytes(np.float32(o)) for o in observations)
    assert list(demos.actions) == [teacher.act({"a": o})["a"] for o in demos.observations]
    assert set(demos.actions) != {1}, "keep_speed's own action everywhere: the labels are not the teacher's"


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




def test_evaluate_attack_gives_every_adversary_one_lie_or_none(tmp_path):
    """--attack replaces the kinds' attack mix: with 'none' the passive adversaries tell the
    truth (the env builds no CAM hook for them), with 'stale' every one of them sends stale CAMs;
    the config records it, and an attack the kind refuses is one clear error."""
    import arena
    from egos.evaluate import main as evaluate_main

    common = ["--policy", "cam_trusting", "--sigma", "0.3", "--kinds", "passive_non_evident", "--episodes", "1"]
    for attack, hooks in (("none", set()), ("stale", {"Stale"})):
        run_dir = evaluate_main(common + ["--attack", attack, "--out", str(tmp_path / attack)])
        cell = json.loads((run_dir / "config.json").read_text())["cells"][0]
        assert cell["settings"]["adversaries"]["attacks"] == {"passive_non_evident": {} if attack == "none" else {"stale": 1.0}}
        env = arena.parallel_env(**{k: v for k, v in cell["settings"].items()})
        env.reset(seed=0)
        assert {type(h).__name__ for h in env.channel._hooks.values()} == hooks
        env.close()
    with pytest.raises(SystemExit):
        evaluate_main(common + ["--attack", "eventual_stop", "--out", str(tmp_path / "bad")])


def test_a_checkpoint_that_observes_suspicion_is_driven_with_its_misbehaviour_checks(tmp_path):
    """The suspicion field exists only with the misbehaviour checks: egos.evaluate and a league
    match build the env with the checks the checkpoint was trained with (their tolerances
    included), so such a policy can be evaluated, pitted and attacked at all."""
    from arena.config import config_to_dict
    from arena.records import read_records
    from egos.evaluate import evaluate
    from egos.policies import env_settings
    from league.matches import match_base_env

    checks = {"defence": "suspicion", "speed_tolerance": 0.1}
    env_config = arena.make_config(misbehaviour=checks, observation={"extra_fields": ["suspicion"]})
    env = arena.parallel_env(config=env_config)
    try:
        model = SharedPPO(env, n_steps=16, batch_size=16, n_epochs=1, seed=0)
        path = save_checkpoint(model.policy, tmp_path / "suspicious", algorithm="ppo",
                               observation_layout=env.layout.describe(), config={"env": config_to_dict(env_config)})
    finally:
        env.close()
    needs = env_settings(str(path))
    assert needs["misbehaviour"]["defence"] == "suspicion" and needs["misbehaviour"]["speed_tolerance"] == 0.1
    assert match_base_env(str(path)).misbehaviour == env_config.misbehaviour
    plan = evaluate([str(path)], [0.3], ["active_evident"], [0], records_dir=tmp_path / "records", run="suspicion")
    assert plan[0]["settings"]["misbehaviour"] == needs["misbehaviour"]
    assert len(read_records(tmp_path / "records")) == 2  # one episode, two egos
    plain = arena.make_config(observation={"extra_fields": ["signals"]})  # without the field: no checks implied
    plain_path = tmp_path / "plain"
    env = arena.parallel_env(config=plain)
    try:
        save_checkpoint(SharedPPO(env, n_steps=16, batch_size=16, seed=0).policy, plain_path, algorithm="ppo",
                        observation_layout=env.layout.describe(), config={"env": config_to_dict(plain)})
    finally:
        env.close()
    assert set(env_settings(str(plain_path))) == {"observation"}
