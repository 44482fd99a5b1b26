"""The attacker's warm start (league.rule_clone): the clone drives as the interceptor rule on
seeds it never saw, a best response and league pit take it, and bad input is a named error."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from adversaries.active import InterceptingAttacker
from arena.attackers import decode_action
from arena.config import ConfigError
from arena.splits import split_seeds
from egos.checkpoint import CheckpointError
from league.__main__ import main as league_main
from league.matches import match_base_env, match_env
from league.rule_clone import load_rule_clone_config

ROOT = Path(__file__).resolve().parents[1]
EGO = str(ROOT / "zoo" / "suspicion_clone")
TINY_PPO = {"n_steps": 64, "batch_size": 64, "n_epochs": 1}
BODY = {"choose_attack": True}  # the league's and the best responses' body: arrival times and a lie to choose


@pytest.fixture(scope="module")
def rule_clone(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rule_clone")
    config = folder / "clone.json"
    config.write_text(json.dumps({"against": EGO, "episodes": 24, "epochs": 20, "batch_size": 64,
                                  "tune_episodes": 2, "attackers": BODY}))
    league_main(["clone-rule", "--config", str(config), "--run-dir", str(folder / "run")])
    return folder / "run"


def test_the_clone_takes_the_rules_action_on_seeds_it_never_saw(rule_clone):
    """Drive the greedy clone against the ego on tune seeds and ask the rule, on the same env and
    observation, what it would do: the arrival delay nearest 0 and the episode's lie."""
    summary = json.loads((rule_clone / "summary.json").read_text())
    assert summary["agreement"] > 0.99 and summary["transitions"] > 24 * 10
    assert summary["tune"]["clone"]["drives"] == summary["tune"]["rule"]["drives"] == 4
    meta = json.loads((rule_clone / "checkpoint" / "meta.json").read_text())
    assert meta["role"] == "attacker" and meta["rule_clone"]["against"] == EGO
    checkpoint = str(rule_clone / "checkpoint")
    base_env = match_base_env(EGO, checkpoint)
    same = total = 0
    with match_env(EGO, checkpoint, base_env=base_env, scripted_sigma=0.0) as (env, policy):
        rule = InterceptingAttacker(env)
        for seed in split_seeds("tune", 3, offset=50):
            observations, _ = env.reset(seed=seed)
            first = True
            while env.agents:
                actions = policy.act(observations)
                mine = {a: o for a, o in observations.items() if env.roles[a] == "attacker"}
                for agent, action in rule.act(mine).items():
                    # what the env acts on: the arrival choice, and the lie of the first action only
                    clone_says, rule_says = (decode_action(a, env.config.attackers) for a in (actions[agent], action))
                    agrees = clone_says.speed == rule_says.speed and (not first or clone_says.lie == rule_says.lie)
                    same, total, first = same + agrees, total + 1, False
                observations, *_ = env.step(actions)
    assert total > 20 and same / total > 0.95


def test_a_best_response_and_league_pit_start_from_the_clone(rule_clone, tmp_path):
    config = tmp_path / "exploit.json"
    config.write_text(json.dumps({"attacker_learner": {"init": str(rule_clone / "checkpoint"), "ppo": TINY_PPO},
                                  "attackers": BODY, "runtime": {"workers": 0}, "baselines": []}))
    league_main(["exploit", "--ego", EGO, "--config", str(config), "--steps", "64", "--episodes", "1",
                 "--split", "tune", "--run-dir", str(tmp_path / "exploit")])
    assert json.loads((tmp_path / "exploit" / "attacker" / "meta.json").read_text())["agent_steps"] >= 64
    league_main(["pit", "--ego", EGO, "--attacker", str(rule_clone / "checkpoint"), "--episodes", "1",
                 "--split", "tune", "--results", str(tmp_path / "pit")])
    # a body with another action space (no lie to choose) cannot start from this clone
    config.write_text(json.dumps({"attacker_learner": {"init": str(rule_clone / "checkpoint"), "ppo": TINY_PPO},
                                  "attackers": {"choose_attack": False}, "attacker_steps": 64,
                                  "runtime": {"workers": 0}, "baselines": []}))
    with pytest.raises(CheckpointError, match="actions"):
        from league.exploit import exploitability, load_exploit_config

        exploitability(EGO, load_exploit_config(config), tmp_path / "refused")


def test_rule_clone_config_names_bad_fields(tmp_path, capsys):
    for overrides, message in (({"episodes": 0}, "episodes"), ({"learning_rate": 0}, "learning_rate"),
                               ({"attackers.count": 1}, "attackers.count"),
                               ({"attacker_learner.init": "zoo/x"}, "attacker_learner.init"),
                               ({"tune_episodes": -1}, "tune_episodes")):
        with pytest.raises(ConfigError, match=message):
            load_rule_clone_config(None, overrides)
    with pytest.raises(ConfigError, match="no_such_field"):
        load_rule_clone_config(None, {"no_such_field": 1})
    config = tmp_path / "clone.json"
    config.write_text(json.dumps({"against": "zoo/no_such_ego"}))
    with pytest.raises(SystemExit):
        league_main(["clone-rule", "--config", str(config), "--run-dir", str(tmp_path / "run")])
    assert "not a checkpoint folder" in capsys.readouterr().err and not (tmp_path / "run").exists()
