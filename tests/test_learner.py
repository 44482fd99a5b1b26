"""The one learner: the same section everywhere, warm starts as checkpoints, the cloning loss and
the critic warm-up inside the learner's own update, runtime apart from algorithm, presets."""
from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch as th

from arena.config import ConfigError, config_from_dict, load_config_file
from egos.checkpoint import CheckpointError, load_policy, save_checkpoint
from egos.learner import (CloningConfig, CloningLoss, LearnerConfig, RuntimeConfig, load_demonstrations,
                          make_learner, weighted_cross_entropy)
from egos.pretrain import Demonstrations, WarmStartConfig, clone, collect_demonstrations, fit_to_teacher
from egos.train import TrainConfig, load_config, train
from egos.warm_start import make_warm_start

OBSERVATION = {"extra_fields": ["heading", "signals", "present"]}
# every PPO field away from its default, so a field an entry point dropped would show
LEARNER = {"ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 2, "learning_rate": 1e-3, "gamma": 0.98,
                   "gae_lambda": 0.9, "ent_coef": 0.02, "vf_coef": 0.7, "clip_range": 0.15, "max_grad_norm": 0.4,
                   "net_arch": [16], "extractor": "slot_set", "extractor_hidden": [8],
                   "share_features_extractor": False, "critic_warmup_steps": 10, "reward_scale": 0.5},
           "cloning": {"weight": 0.5, "batch_size": 16, "teacher": "cam_trusting@D", "action_weights": [1, 1, 2]}}


def final_checkpoint(run_dir):
    checkpoints = run_dir / "checkpoints"
    return checkpoints / json.loads((checkpoints / "latest.json").read_text())["checkpoint"]


def hyper_parameters(model) -> dict:
    return {"class": type(model).__name__,
            "n_steps": model.n_steps, "batch_size": model.batch_size, "n_epochs": model.n_epochs,
            "learning_rate": model.learning_rate, "gamma": model.gamma, "gae_lambda": model.gae_lambda,
            "ent_coef": model.ent_coef, "vf_coef": model.vf_coef, "clip_range": model.clip_range(1.0),
            "max_grad_norm": model.max_grad_norm, "reward_scale": model.reward_scale,
            "critic_warmup_steps": model.critic_warmup_steps, "update_threads": model.update_threads,
            "share_features_extractor": model.policy.share_features_extractor,
            "cloning": None if model.cloning is None else dataclasses.asdict(model.cloning.config),
            "architecture": {k: tuple(v.shape) for k, v in model.policy.state_dict().items()}}


def first_update(model, weights: dict) -> dict:
    """The weights after one update from ``weights`` on a fixed synthetic rollout, every random
    draw of the update (minibatch order, the cloning batches) seeded alike."""
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))
    model.policy.load_state_dict(weights)
    th.manual_seed(0)  # the rollout's sampled actions
    buffer = model.rollout_buffer
    buffer.reset()
    rng = np.random.default_rng(0)
    shape = model.observation_space.shape
    for _ in range(model.n_steps):
        obs = rng.uniform(-1, 1, (buffer.n_envs, *shape)).astype(np.float32)
        obs[:, 7::8] = 1.0  # every slot present (the slot-set encoder pools over present slots)
        with th.no_grad():
            actions, values, log_probs = model.policy(th.as_tensor(obs))
        buffer.add(obs, actions.numpy().reshape(-1, 1), rng.normal(size=buffer.n_envs).astype(np.float32),
                   np.zeros(buffer.n_envs, np.float32), values, log_probs)
    buffer.compute_returns_and_advantage(last_values=th.zeros(buffer.n_envs), dones=np.zeros(buffer.n_envs))
    model.num_timesteps = 64  # past the critic warm-up (10), so the update has every term
    model.cloning.generator.manual_seed(0)
    np.random.seed(0)
    th.manual_seed(0)
    model.train()
    return {k: v.clone() for k, v in model.policy.state_dict().items()}


def test_the_same_learner_section_gives_the_same_learner_in_egos_train_and_in_the_league(tmp_path, monkeypatch):
    """One section through egos.train and through a one-phase league (ego phase, in-process): the
    same hyper-parameters, architecture and first update (from the same weights on the same data)."""
    from egos import train as train_module
    from league import run as run_module
    from league.config import load_league_config
    from league.run import League

    built = {}

    def recording(where, factory):
        def make(*args, **kwargs):
            model = factory(*args, **kwargs)
            model.learn = lambda *a, **k: model  # built, not driven: only the learner is compared
            built[where] = model
            return model
        return make

    monkeypatch.setattr(train_module, "make_learner", recording("train", train_module.make_learner))
    monkeypatch.setattr(run_module, "make_learner", recording("league", run_module.make_learner))
    train(config_from_dict(TrainConfig, {"budget": 64, "env": {"observation": OBSERVATION}, "learner": LEARNER}),
          tmp_path)
    league = League(tmp_path / "league", load_league_config(None, {
        "generations": 1, "ego_steps": 64, "attacker_steps": 64, "eval_episodes": 1, "runtime": {"workers": 0},
        "env": {"observation": OBSERVATION}, "ego_learner": LEARNER}))
    try:
        league.train("ego", league.opponents("ego"), 64, 0, run_module.snapshot("ego", 0, "checkpoints/ego@g0"))
    finally:
        league.close()
    solo, in_league = built["train"], built["league"]
    assert hyper_parameters(solo) == hyper_parameters(in_league)
    assert hyper_parameters(solo)["cloning"]["teacher"] == "cam_trusting@D"
    start = {k: v.clone() for k, v in solo.policy.state_dict().items()}
    after_solo, after_league = first_update(solo, start), first_update(in_league, start)
    assert all(th.equal(after_solo[k], after_league[k]) for k in start)
    assert any(not th.equal(after_solo[k], start[k]) for k in start)


def test_a_cloning_teacher_is_checked_when_the_config_is_made():
    """A teacher name that names no policy, or sumo_driver (whose actions are SUMO's), is refused
    at load time with the field's full name, in a league's learner and a training run's alike,
    not when the first phase builds the teacher."""
    from egos.train import TrainConfig
    from league.config import load_league_config

    cloning = {"weight": 1.0, "teacher": "no_such_policy"}
    with pytest.raises(ConfigError, match="ego_learner.cloning.teacher: policy: unknown ego policy 'no_such_policy'"):
        load_league_config(None, {"ego_learner": {"cloning": cloning}})
    with pytest.raises(ConfigError, match="learner.cloning.teacher: sumo_driver drives itself"):
        load_config_file(TrainConfig, None, {"learner": {"cloning": {**cloning, "teacher": "sumo_driver"}}})
    assert load_league_config(None, {"ego_learner": {"cloning": {**cloning, "teacher": "cam_trusting@D"}}})


def test_the_league_refuses_a_learner_field_it_cannot_use():
    from league.config import load_league_config

    with pytest.raises(ConfigError, match="ego_learner.algorithm: the league cannot use it"):
        load_league_config(None, {"ego_learner": {"algorithm": "dqn"}})
    with pytest.raises(ConfigError, match="attacker_learner.cloning.teacher: the league cannot use it"):
        load_league_config(None, {"attacker_learner": {"cloning": {"weight": 1.0, "teacher": "cam_trusting@D"}}})
    with pytest.raises(ConfigError, match="runtime.fit_threads: the league cannot use it"):
        load_league_config(None, {"runtime": {"fit_threads": 2}})
    with pytest.raises(ConfigError, match="ego_learner.ppo.n_stepz: unknown config key; did you mean 'n_steps'"):
        load_league_config(None, {"ego_learner": {"ppo": {"n_stepz": 64}}})
    with pytest.raises(ConfigError, match="cloning.weight: needs labelled states"):
        load_league_config(None, {"ego_learner": {"cloning": {"weight": 1.0}}})


@pytest.fixture(scope="module")
def warm_start(tmp_path_factory):
    """A tiny warm start made by the command's own function: 8 teacher episodes, one DAgger round."""
    config = config_from_dict(WarmStartConfig, {
        "teacher": "cam_trusting", "episodes": 8, "epochs": 20, "dagger_rounds": 1, "dagger_episodes": 2,
        "tune_episodes": 2, "env": {"observation": OBSERVATION}, "learner": {"ppo": {"reward_scale": 0.01}}})
    return make_warm_start(config, run_dir=tmp_path_factory.mktemp("warm") / "ws")


def test_a_warm_start_is_a_checkpoint_with_its_own_metadata_and_demonstrations(warm_start):
    policy, meta = load_policy(warm_start)
    summary = meta["warm_start"]
    assert summary["teacher"] == "cam_trusting" and summary["transitions"] > 300
    assert summary["agreement"] > 0.8  # an untrained policy agrees on about a third
    (dagger_round,) = summary["dagger"]
    assert sum(dagger_round["clone_outcomes"].values()) == 2 * 2  # 2 episodes of the clone, 2 egos each
    for who in ("teacher", "clone"):  # both driven on the tune split's first seeds
        outcome = summary["tune"][who]
        assert outcome["split"] == "tune" and outcome["seeds"] == [100_000, 100_001] and outcome["drives"] == 4
        assert sum(outcome[f"{o}_rate"] for o in ("collision", "near_miss", "success", "timeout")) == pytest.approx(1)
    observations, actions = load_demonstrations(warm_start)
    assert len(actions) == summary["transitions"] == meta["demonstrations"]["transitions"]
    assert observations.shape == (len(actions), meta["observation"]["size"])
    assert json.loads((warm_start.parent / "config.json").read_text())["teacher"] == "cam_trusting"


def test_tampered_demonstrations_are_refused(warm_start, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(warm_start, copy)
    data = (copy / "demonstrations.npz").read_bytes()
    (copy / "demonstrations.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="SHA-256 does not match"):
        load_demonstrations(copy)


def test_a_learner_starts_from_the_warm_start_and_refuses_one_that_does_not_fit(warm_start, tmp_path, make_env):
    learner = {"init": str(warm_start), "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1, "reward_scale": 0.01}}
    run_dir = train(config_from_dict(TrainConfig, {"budget": 64, "checkpoint_every": 64,
                                                   "env": {"observation": OBSERVATION}, "learner": learner}), tmp_path)
    start, _ = load_policy(run_dir / "checkpoints" / "step-000000000")
    cloned, _ = load_policy(warm_start)
    assert all(th.equal(start.state_dict()[k], v) for k, v in cloned.state_dict().items())
    env = make_env(observation={"extra_fields": ["heading", "present"]})  # no blinkers: another layout
    with pytest.raises(CheckpointError, match="another observation layout.*fields_per_slot"):
        make_learner(config_from_dict(LearnerConfig, learner), env, seed=0, layout=env.layout.describe())
    env.close()
    env = make_env(observation=OBSERVATION)
    wider = {**learner, "ppo": {**learner["ppo"], "net_arch": [128]}}
    with pytest.raises(CheckpointError, match="is not the one learner.ppo describes"):
        make_learner(config_from_dict(LearnerConfig, wider), env, seed=0, layout=env.layout.describe())
    with pytest.raises(CheckpointError, match="checkpoint of an ego policy, this learner is the attacker's"):
        make_learner(config_from_dict(LearnerConfig, learner), env, seed=0, layout=env.layout.describe(),
                     role="attacker")


def test_an_attacker_checkpoint_with_another_action_count_is_refused(make_env, tmp_path):
    from egos.marl import SharedPPO

    env = make_env(observation=OBSERVATION)
    policy = SharedPPO(env, n_steps=32, batch_size=32, n_epochs=1, seed=0).policy
    path = save_checkpoint(policy, tmp_path / "three", algorithm="ppo", observation_layout=env.layout.describe(),
                           config={}, extra={"role": "ego"})
    meta = json.loads((path / "meta.json").read_text())
    meta["action_space"]["n"] = 9
    (path / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="has 9 actions, the env's ego has 3"):
        make_learner(LearnerConfig(init=str(path)), env, seed=0, layout=env.layout.describe())


@pytest.mark.parametrize("shared", [True, False])
def test_critic_warmup_moves_only_the_value_function_until_it_ends(tmp_path, make_env, shared):
    """The learner's first phase: updates with only the value loss, so every part of the actor
    stays as it started; after the phase the actor moves too."""
    learner = {"ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 2, "reward_scale": 0.01,
                       "share_features_extractor": shared, "extractor": "slot_set", "extractor_hidden": [16],
                       "net_arch": [16]}}
    env = make_env(observation=OBSERVATION)
    start = make_learner(config_from_dict(LearnerConfig, learner), env, seed=0, layout=env.layout.describe())
    init = save_checkpoint(start.policy, tmp_path / "init", algorithm="ppo", observation_layout=env.layout.describe(),
                           config={})
    env.close()
    learner["init"] = str(init)

    def changed(warmup: int):
        config = config_from_dict(TrainConfig, {"budget": 128, "checkpoint_every": 128, "env": {"observation": OBSERVATION},
                                                "learner": {**learner, "ppo": {**learner["ppo"],
                                                                               "critic_warmup_steps": warmup}}})
        final = load_policy(final_checkpoint(train(config, tmp_path / f"warmup{warmup}")))[0].state_dict()
        begun = load_policy(init)[0].state_dict()
        parts = {"action_net": "action_net.", "policy_mlp": "mlp_extractor.policy_net.",
                 "value_net": "value_net.", "value_mlp": "mlp_extractor.value_net."}
        if not shared:  # (a shared encoder learns from the value loss either way)
            parts.update(policy_encoder="pi_features_extractor.", value_encoder="vf_features_extractor.")
        return {part: any(not th.equal(begun[k], final[k]) for k in begun if k.startswith(prefix))
                for part, prefix in parts.items()}

    during = changed(128)
    assert during.pop("value_net") and during.pop("value_mlp")
    assert during.pop("value_encoder", True)
    assert not any(during.values()), during  # every actor part as it started
    after = changed(64)
    assert after["action_net"] and after["policy_mlp"] and after.get("policy_encoder", True)
    with pytest.raises(ConfigError, match="learner.ppo.critic_warmup_steps"):
        load_config(None, {"learner.ppo.critic_warmup_steps": -1})


def test_the_cloning_loss_holds_the_policy_to_its_teacher_while_ppo_pulls_it_away(warm_start, tmp_path, make_env):
    """With a learning rate that makes PPO wander off, a run with the cloning loss ends closer to
    its teacher (agreement on fresh teacher states) than the same run without it."""
    from egos.policies import make_policy
    from egos.pretrain import agreement

    env = make_env(observation=OBSERVATION)
    teacher = make_policy("cam_trusting", env, np.random.default_rng(0))
    states = collect_demonstrations(env, teacher, 4, rng=np.random.default_rng(123), gamma=0.99)
    env.close()  # libsumo: one simulation per process, and each run below starts its own
    learner = {"init": str(warm_start), "ppo": {"n_steps": 32, "batch_size": 64, "n_epochs": 4, "learning_rate": 1e-2,
                                                "ent_coef": 0.2, "reward_scale": 0.01}}

    def agreement_after(cloning: dict, name: str) -> float:
        config = config_from_dict(TrainConfig, {"budget": 512, "checkpoint_every": 512, "env": {"observation": OBSERVATION},
                                                "learner": {**learner, "cloning": cloning}})
        return agreement(load_policy(final_checkpoint(train(config, tmp_path / name)))[0], states)

    plain = agreement_after({}, "plain")
    held = agreement_after({"weight": 1.0, "batch_size": 128}, "held")  # the clone's demonstrations
    relabelled = agreement_after({"weight": 1.0, "batch_size": 128, "teacher": "cam_trusting"}, "relabelled")
    assert held > plain + 0.1 and relabelled > plain + 0.1, (held, relabelled, plain)  # measured: 0.71, 0.73, 0.60


def test_the_cloning_loss_labels_every_rollout_state_with_the_teachers_action(make_env):
    from egos.policies import make_policy

    env = make_env(observation=OBSERVATION)
    teacher = make_policy("cam_trusting@D", env, np.random.default_rng(0))
    config = config_from_dict(LearnerConfig, {"ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1,
                                                       "critic_warmup_steps": 10_000},
                                               "cloning": {"weight": 1.0, "teacher": "cam_trusting@D"}})
    model = make_learner(config, env, seed=0, layout=env.layout.describe(), teacher=teacher)
    model.learn(total_timesteps=128)
    rollouts = model.num_timesteps // (32 * len(env.possible_agents))
    assert rollouts == 2 and model.cloning.labelled == rollouts * 32 * len(env.possible_agents)
    last = model.rollout_buffer.observations.reshape(-1, model.rollout_buffer.observations.shape[-1])
    states, labels = (t[-len(last):] for t in model.cloning.labelled_states())
    states = states.numpy()
    assert np.array_equal(np.unique(states, axis=0), np.unique(last, axis=0)) and len(states) == len(last)
    expected = teacher.act(dict(enumerate(states)))
    assert labels.tolist() == [expected[i] for i in range(len(states))]
    assert len(set(labels.tolist())) > 1


def test_the_cloning_pool_keeps_every_labelled_state_in_order_as_it_grows():
    """The demonstrations, then each rollout's states, in order, whatever the pool's storage does."""
    rng = np.random.default_rng(0)
    demos = (rng.normal(size=(10, 3)).astype(np.float32), rng.integers(0, 3, 10))
    loss = CloningLoss(CloningConfig(weight=1.0, batch_size=8), demos, teacher=object())
    parts = [demos]
    for n in (4, 7, 20, 1):
        states = rng.normal(size=(n, 1, 3)).astype(np.float32)  # (steps, columns, obs), as a rollout buffer holds them
        labels = rng.integers(0, 3, (n, 1))
        loss.add_rollout(states, labels=labels)  # labels made elsewhere (rollout workers)
        parts.append((states.reshape(-1, 3), labels.reshape(-1)))
        got_states, got_labels = loss.labelled_states()
        assert np.array_equal(got_states.numpy(), np.concatenate([p[0] for p in parts]))
        assert got_labels.tolist() == np.concatenate([p[1] for p in parts]).tolist()
    assert loss.labelled == 42


def test_the_cloning_weight_follows_its_schedule_and_the_loss_is_a_weighted_mean():
    demos = (np.zeros((4, 2), np.float32), np.zeros(4, np.int64))
    constant = CloningLoss(CloningConfig(weight=2.0), demos)
    assert [constant.weight_at(s) for s in (0, 10**6)] == [2.0, 2.0]
    decaying = CloningLoss(CloningConfig(weight=2.0, decay_steps=100), demos)
    assert [decaying.weight_at(s) for s in (0, 25, 100, 200)] == [2.0, 1.5, 0.0, 0.0]
    log_prob, labels = th.log(th.tensor([0.5, 0.25, 0.125])), th.tensor([0, 1, 2])
    loss = weighted_cross_entropy(log_prob, labels, th.tensor([1.0, 2.0, 5.0]))
    assert th.isclose(loss, -(log_prob * th.tensor([1.0, 2.0, 5.0])).sum() / 8.0)
    assert th.isclose(weighted_cross_entropy(log_prob, labels, None), -log_prob.mean())
    for bad in ([1.0, 2.0], [1.0, 0.0, 1.0]):
        with pytest.raises(ConfigError, match="learner.cloning.action_weights: must be three positive"):
            load_config(None, {"learner.cloning.action_weights": bad})
    # focal weighting: a state whose label the policy already gives p = 0.5 weighs (1 - 0.5)^2,
    # one at p = 0.125 weighs (0.875)^2; the weights multiply the action weights, in a weighted mean
    focal = th.tensor([1.0, 2.0, 5.0]) * (1 - log_prob.exp()) ** 2
    assert th.isclose(weighted_cross_entropy(log_prob, labels, th.tensor([1.0, 2.0, 5.0]), 2.0),
                      -(log_prob * focal).sum() / focal.sum())
    # the focal weights are constants: the gradient is the weighted mean's, nothing through (1 - p)
    logits = th.zeros(3, 3, requires_grad=True)
    chosen = th.log_softmax(logits, dim=1).gather(1, labels[:, None]).squeeze(1)
    weighted_cross_entropy(chosen, labels, None, 2.0).backward()
    assert th.allclose(logits.grad.sum(), th.tensor(0.0), atol=1e-6)
    assert th.allclose(logits.grad[0, 0], th.tensor(-(1 - 1 / 3) / 3))   # -(1 - p) / n at equal weights
    with pytest.raises(ConfigError, match="learner.cloning.focal_gamma: must be >= 0"):
        load_config(None, {"learner.cloning.focal_gamma": -1.0})


def test_runtime_is_its_own_section_and_threads_are_scoped(make_env, monkeypatch, tmp_path):
    """update_threads apply to the update only; the driving stays on the caller's one thread,
    and egos.train gives the caller's count back."""
    from stable_baselines3.common.callbacks import BaseCallback

    seen = {"step": set(), "update": set()}

    class Record(BaseCallback):
        def _on_step(self):
            seen["step"].add(th.get_num_threads())
            return True

    env = make_env()
    config = config_from_dict(LearnerConfig, {"ppo": {"n_steps": 16, "batch_size": 32, "n_epochs": 1}})
    model = make_learner(config, env, seed=0, layout=env.layout.describe(), runtime=RuntimeConfig(update_threads=2))
    evaluate = model.policy.evaluate_actions
    monkeypatch.setattr(model.policy, "evaluate_actions",
                        lambda *a: (seen["update"].add(th.get_num_threads()), evaluate(*a))[1])
    before = th.get_num_threads()
    th.set_num_threads(1)
    try:
        model.learn(total_timesteps=64, callback=Record())
        assert seen == {"step": {1}, "update": {2}} and th.get_num_threads() == 1
    finally:
        th.set_num_threads(before)
    env.close()
    th.set_num_threads(2)
    try:
        train(load_config(None, {"budget": 32, "learner.ppo.n_steps": 16, "learner.ppo.batch_size": 16}), tmp_path)
        assert th.get_num_threads() == 2  # egos.train drove on one thread and gave the caller's two back
    finally:
        th.set_num_threads(before)
    with pytest.raises(ConfigError, match="runtime.update_threads"):
        load_config(None, {"runtime.update_threads": 0})


# -- the warm start's fits ------------------------------------------------------------------------------

def toy_demonstrations(n: int):
    """``n`` synthetic demonstrations of 4 features whose teacher picks the largest of the first 3."""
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


def fit_config(**fields) -> WarmStartConfig:
    runtime = fields.pop("runtime", {})
    return config_from_dict(WarmStartConfig, {**fields, "runtime": runtime})


def test_cloning_learning_rate_falls_geometrically_to_its_end(monkeypatch):
    from egos import pretrain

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
        clone(policy, demos, fit_config(epochs=3, batch_size=32, learning_rate=1e-3, **settings), seed=0)
        return policy.state_dict(), list(seen)

    constant, rates = fit()
    assert rates == [1e-3] * 6  # 3 epochs of 2 batches
    same, _ = fit(learning_rate_end=1e-3)
    assert all(th.equal(constant[k], same[k]) for k in constant)
    _, rates = fit(learning_rate_end=1e-5)
    assert rates[:2] == [1e-3] * 2 and rates[2:4] == pytest.approx([1e-4] * 2) and rates[4:] == pytest.approx([1e-5] * 2)
    with pytest.raises(ConfigError, match="learning_rate_end"):
        fit_config(learning_rate_end=1e-2)


def test_the_fit_runs_on_fit_threads_and_restores_the_thread_count(monkeypatch):
    demos, policy = toy_demonstrations(32), toy_policy([8])
    seen = []
    evaluate = policy.evaluate_actions
    monkeypatch.setattr(policy, "evaluate_actions", lambda *a: (seen.append(th.get_num_threads()), evaluate(*a))[1])
    before = th.get_num_threads()
    th.set_num_threads(1)
    try:
        clone(policy, demos, fit_config(epochs=1, batch_size=16, runtime={"fit_threads": 2}), seed=0)
        assert seen == [2, 2] and th.get_num_threads() == 1
    finally:
        th.set_num_threads(before)


def test_a_fit_without_the_value_term_leaves_the_value_function_as_it_was():
    demos, policy = toy_demonstrations(256), toy_policy([16], share_features_extractor=False)
    before = {k: v.clone() for k, v in policy.state_dict().items()}
    stats = clone(policy, demos, fit_config(epochs=30, batch_size=64, learning_rate=1e-2, value_coef=0.0), seed=0)
    after = policy.state_dict()
    assert "value_loss" not in stats and stats["agreement"] > 0.9
    assert all(th.equal(before[k], after[k]) for k in before if k.startswith(("value_net.", "mlp_extractor.value_net.")))
    assert not th.equal(before["action_net.weight"], after["action_net.weight"])


def test_action_weights_move_an_ambiguous_state_towards_the_heavier_label():
    """One state labelled "speed up" and "slow down" equally often: a plain fit learns 1/2 each;
    slow-down labels weighing 3 times as much make the weighted loss's minimum p(slow down) = 3/4."""
    def fitted_probabilities(action_weights):
        n = 256
        demos = Demonstrations(np.ones((n, 4), np.float32), np.tile([0, 2], n // 2), np.zeros(n, np.float32), {})
        policy = toy_policy([8])
        clone(policy, demos, fit_config(epochs=40, batch_size=64, learning_rate=1e-2, value_coef=0.0,
                                        action_weights=action_weights), seed=0)
        with th.no_grad():
            return policy.get_distribution(th.ones(1, 4)).distribution.probs[0].numpy()

    plain, weighted = fitted_probabilities(None), fitted_probabilities([1.0, 1.0, 3.0])
    assert abs(plain[2] - 0.5) < 0.02 and abs(plain[0] - 0.5) < 0.02, plain
    assert abs(weighted[2] - 0.75) < 0.02 and abs(weighted[0] - 0.25) < 0.02, weighted
    for bad in ([1.0, 2.0], [1.0, 0.0, 1.0]):
        with pytest.raises(ConfigError, match="action_weights"):
            fit_config(action_weights=bad)


def test_the_warm_start_refuses_what_it_cannot_use():
    for fields, message in (({"learner": {"init": "x"}}, "learner.init: egos.warm_start cannot use it"),
                            ({"learner": {"cloning": {"weight": 1.0, "teacher": "cam_trusting"}}},
                             "learner.cloning: egos.warm_start cannot use it"),
                            ({"runtime": {"update_threads": 2}}, "runtime.update_threads: egos.warm_start cannot"),
                            ({"teacher": "cam_trusting@Z"}, "teacher: .*no preset 'Z'"),
                            ({"teacher": "sumo_driver"}, "teacher: sumo_driver drives itself")):
        with pytest.raises(ConfigError, match=message):
            config_from_dict(WarmStartConfig, fields)


def test_episode_workers_give_the_warm_start_this_process_gives(make_env):
    """runtime.workers 2: the teacher's episodes and a DAgger round's clone-driven ones, driven
    in two spawned processes, give the demonstrations, outcomes and fitted weights of driving
    them here, bit for bit (two encoders here, which SB3's constructor recipe leaves out)."""
    from egos.marl import SharedPPO
    from egos.policies import make_policy

    env = make_env(observation=OBSERVATION)
    teacher = make_policy("cam_trusting", env, np.random.default_rng(0))
    results = []
    for workers in (0, 2):
        policy = SharedPPO(env, episode_seed=0, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                           policy_kwargs={"share_features_extractor": False}).policy
        config = fit_config(teacher="cam_trusting", episodes=3, epochs=10, learning_rate=0.03, dagger_rounds=1,
                            dagger_episodes=3, dagger_epochs=1, runtime={"fit_threads": 1, "workers": workers})
        stats, demos = fit_to_teacher(policy, env, teacher, config, seed=4, gamma=0.99, reward_scale=0.01,
                                      tune_seeds=[100_000, 100_001])
        assert stats.pop("clone_s") > 0  # wall time: the one figure that may differ
        results.append((stats, demos, {k: v.clone() for k, v in policy.state_dict().items()}))
    (serial, serial_demos, serial_weights), (parallel, parallel_demos, parallel_weights) = results
    assert serial == parallel and serial["dagger"][0]["clone_outcomes"] and serial["tune"]["clone"]["drives"] == 4
    for field in ("observations", "actions", "returns"):
        assert np.array_equal(getattr(serial_demos, field), getattr(parallel_demos, field)), field
    assert all(th.equal(serial_weights[k], parallel_weights[k]) for k in serial_weights)


# -- named teachers ---------------------------------------------------------------------------------------

def test_teacher_presets_and_variants_by_name(make_env):
    from egos.policies import env_settings, make_policy
    from egos.rule_based import REQUIRED_OBSERVATION, TEACHER_PRESETS, params_from

    env = make_env(n_egos=1, observation=dict(REQUIRED_OBSERVATION))
    d = make_policy("cam_trusting@D", env, np.random.default_rng(0))
    assert d.params == params_from(TEACHER_PRESETS["D"]) and d.name == "cam_trusting@D"
    assert d.params.margin_s == 2.0 and d.params.follow_past_line
    wider = make_policy("cam_trusting@D:margin_s=3", env, np.random.default_rng(0))
    assert wider.params == dataclasses.replace(d.params, margin_s=3.0)
    for preset in TEACHER_PRESETS:  # every documented preset builds
        make_policy(f"cam_trusting@{preset}", env, np.random.default_rng(0))
    careful = make_policy("cam_trusting", env, np.random.default_rng(0), {"margin_s": 3.5})
    assert careful.params.margin_s == 3.5 and careful.params.headway_s == 1.2
    named = make_policy("cam_trusting:margin_s=3.5:right_of_way=true", env, np.random.default_rng(0))
    assert named.params == dataclasses.replace(careful.params, right_of_way=True)
    for bad, message in (("cam_trusting@E", "no preset 'E'"), ("cam_trusting:margin=3", "no parameter 'margin'"),
                         ("cam_trusting:margin_s", "field=value"), ("cam_trusting:margin_s=wide", "number or true/false"),
                         ("cam_trusting:right_of_way=2", "expected true or false"),
                         ("cam_trusting:margin_s=3:margin_s=2", "margin_s is given twice")):
        with pytest.raises(ValueError, match=message):
            env_settings(bad)
    with pytest.raises(ValueError, match="keep_speed takes no parameters"):
        make_policy("keep_speed", env, np.random.default_rng(0), {"margin_s": 3.5})


@pytest.mark.parametrize("path", sorted((Path(__file__).parent.parent / "configs").glob("*.json")), ids=lambda p: p.name)
def test_every_committed_config_loads(path):
    """The configs the README names parse with their own loader (unknown keys would be errors)."""
    from egos.sweep import SweepConfig
    from egos.warm_start import load_warm_start_config
    from league.config import load_league_config
    from league.exploit import load_exploit_config

    if path.name.startswith("league_"):
        load_league_config(path)
    elif path.name.startswith("exploit"):
        load_exploit_config(path)
    elif path.name.startswith("fig2_"):
        from egos.sweep import check_visible_attacks

        check_visible_attacks(config_from_dict(SweepConfig, json.loads(path.read_text())))  # every lie reaches the policy
    elif path.name.startswith("warm_start"):
        load_warm_start_config(path)
    elif path.name.startswith("attacker_warm_start"):
        from league.rule_clone import load_rule_clone_config

        load_rule_clone_config(path)
    else:
        load_config(path, {})


def test_the_committed_warm_start_and_fine_tune_recipe_trains(tmp_path):
    """configs/warm_start.json then configs/fine_tune.json (R21's recipe in today's shape), each
    cut to a few episodes and steps: the clone starts the fine-tune, whose cloning loss draws on
    the clone's demonstrations and teacher D's labels, through and past the critic warm-up."""
    from egos.warm_start import load_warm_start_config

    configs = Path(__file__).parent.parent / "configs"
    checkpoint = make_warm_start(load_warm_start_config(configs / "warm_start.json", {
        "episodes": 3, "epochs": 2, "dagger_rounds": 1, "dagger_episodes": 2, "tune_episodes": 1,
        "runtime": {"workers": 0}}), run_dir=tmp_path / "warm")
    config = load_config(configs / "fine_tune.json", {
        "learner.init": str(checkpoint), "budget": 512, "checkpoint_every": 512, "learner.ppo.n_steps": 64,
        "learner.ppo.batch_size": 64, "learner.ppo.n_epochs": 2, "learner.ppo.critic_warmup_steps": 128})
    assert config.learner.cloning.teacher == "cam_trusting@D" and config.learner.cloning.weight == 1.0
    run_dir = train(config, tmp_path)
    start, final = (load_policy(run_dir / "checkpoints" / "step-000000000")[0].state_dict(),
                    load_policy(final_checkpoint(run_dir))[0].state_dict())
    assert any(not th.equal(start[k], final[k]) for k in start if k.startswith("action_net."))
    logs = list((run_dir / "tensorboard").rglob("events.out.tfevents.*"))
    assert logs
