"""An attacker's warm start: the interceptor rule cloned into the learned attacker's body.

    python -m league clone-rule --config configs/attacker_warm_start.json [--seed 0] [--out runs | --run-dir DIR]

``scripted:interceptor`` (``adversaries.active.InterceptingAttacker``) is the active-evident rule
driving the learned attacker's own body: with "arrival" actions it always takes the arrival
delay nearest 0 and keeps the lie drawn for its episode. A best response trained from scratch
does not always find it: against league seed 1's ego@g0 a 60,000-step one hit 0.040 of test
drives where the rule hits 0.080 (results/league.md L19). A best response, or a league's
attacker learner, that starts from this clone (``attacker_learner.init``) starts where the rule
is and learns from there, as PSRO's responses extend the strongest known one.

A run drives the rule for ``episodes`` training episodes against the ``against`` ego (the rule's
action depends on no ego: any competent ego gives it the states it meets), labels every attacker
state with the rule's action, fits the actor-critic of ``attacker_learner`` to the labels and
the states' discounted returns (``egos.pretrain.clone``), and measures the greedy clone and the
rule on the same ``tune_episodes`` tune seeds (their attack success, paired). It writes
``OUT/rule-clone-<time>-seed<n>/``: ``checkpoint/`` (safe format, role attacker, its meta
carrying the fit's summary), ``config.json`` and ``summary.json`` (the fit's and the tune
figures).
"""
from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from adversaries.active import InterceptingAttacker
from arena.config import AttackerConfig, _require, config_to_dict, load_config_file
from arena.splits import split_seeds
from arena.stats import paired_difference
from egos.checkpoint import save_checkpoint
from egos.learner import LearnerConfig, make_learner, refuse_unsupported
from egos.pretrain import WarmStartConfig, clone, drive_episodes, episode_seeds
from egos.threads import torch_threads
from egos.train import start_run
from league.config import small_learner
from league.exploit import attack_success_figure
from league.matches import INTERCEPTOR, Opponents, RoleView, check_spec, match_base_env, play_match


@dataclasses.dataclass(frozen=True)
class RuleCloneConfig:
    """One clone of the interceptor rule (see the module docstring)."""

    seed: int = 0
    """Seeds the network's initialisation, the fit's batches and the training episodes' seeds."""
    against: str = "zoo/suspicion_clone"
    """The ego checkpoint (or scripted:NAME) the rule drives against; its observation layout sets
    the match's env, as in ``league exploit``."""
    episodes: int = 150
    """Training episodes of the rule (one attacker each; about 50 labelled states per episode)."""
    epochs: int = 10
    batch_size: int = 256
    learning_rate: float = 1e-3
    value_coef: float = 0.5
    """Weight of the critic's squared error against the returns: a critic that starts near the
    rule's values gives PPO's first advantages meaning."""
    tune_episodes: int = 100
    """Tune-split episodes on which the greedy clone and the rule are measured; 0: none."""
    attackers: AttackerConfig = AttackerConfig()
    """The attacker's body, lies and reward: those of the configs that will start from the clone
    (``egos.learner.start_from`` refuses a clone of another observation layout or action count)."""
    attacker_learner: LearnerConfig = dataclasses.field(default_factory=small_learner)
    """The learner the clone is for: its network, gamma and reward scale."""

    def __post_init__(self) -> None:
        for name in ("episodes", "epochs", "batch_size"):
            _require(getattr(self, name) >= 1, name, f"must be >= 1, got {getattr(self, name)}")
        _require(self.learning_rate > 0, "learning_rate", f"must be positive, got {self.learning_rate}")
        _require(self.value_coef >= 0, "value_coef", f"must be >= 0, got {self.value_coef}")
        _require(self.tune_episodes >= 0, "tune_episodes", f"must be >= 0, got {self.tune_episodes}")
        _require(self.attackers.count == 0, "attackers.count", "must be 0: the match adds the one attacker")
        refuse_unsupported("attacker_learner", self.attacker_learner, {
            "algorithm": "the clone is a PPO actor-critic", "init": "a clone starts from nothing",
            "cloning": "the cloning loss belongs to the learner that fine-tunes the clone"}, "league clone-rule")

    def fit_recipe(self) -> WarmStartConfig:
        """The fit's settings in the form ``egos.pretrain.clone`` takes (its teacher and env unused)."""
        return WarmStartConfig(seed=self.seed, epochs=self.epochs, batch_size=self.batch_size,
                               learning_rate=self.learning_rate, value_coef=self.value_coef, tune_episodes=0)


def load_rule_clone_config(path: str | Path | None, overrides: dict | None = None) -> RuleCloneConfig:
    return load_config_file(RuleCloneConfig, path, overrides)


class _Rule:
    """The interceptor as a teacher of the view's attacker agent (the view rebuilds its env when a
    draw needs other settings, so the rule is bound to the env of each call)."""

    def __init__(self, view: RoleView) -> None:
        self.view = view

    def act(self, observations: dict) -> dict[str, int]:
        return InterceptingAttacker(self.view.match_env).act(observations)


def make_rule_clone(config: RuleCloneConfig, out: str | Path = "runs", *, run_dir: str | Path | None = None) -> Path:
    """Clone the rule per ``config``; returns the clone's checkpoint folder."""
    check_spec(config.against, "ego")
    run_dir, resolved = start_run("rule-clone", config, out, run_dir)
    started = time.time()
    base_env = dataclasses.replace(match_base_env(config.against), attackers=config.attackers)
    learner = config.attacker_learner
    view = RoleView("attacker", Opponents((config.against,), (1.0,)), base_env=base_env, scripted_sigma=0.0,
                    seed=config.seed)
    with torch_threads(1):
        try:
            model = make_learner(learner, view, seed=config.seed, layout=view.layout, role="attacker")
            seeds = episode_seeds(np.random.default_rng([config.seed, 1]), config.episodes)
            demos = drive_episodes(view, _Rule(view), seeds, gamma=learner.gamma,
                                   reward_scale=learner.ppo.reward_scale)
        finally:
            view.close()
        stats = clone(model.policy, demos, config.fit_recipe(), seed=config.seed)
    summary = {"rule": f"scripted:{INTERCEPTOR}", "against": config.against, "episodes": config.episodes,
               "transitions": len(demos.actions), "rule_outcomes": demos.outcomes, **stats,
               "clone_s": round(time.time() - started, 1)}
    checkpoint = run_dir / "checkpoint"
    save_checkpoint(model.policy, checkpoint, algorithm="ppo", observation_layout=view.layout,
                    config={**resolved, "env": config_to_dict(base_env)},
                    extra={"role": "attacker", "name": f"{run_dir.name}/clone", "agent_steps": 0,
                           "rule_clone": summary})
    if config.tune_episodes:
        seeds = split_seeds("tune", config.tune_episodes)
        rows = {spec: sorted(play_match(config.against, spec, seeds, base_env=base_env, scripted_sigma=0.0,
                                        run="rule-clone"), key=lambda r: (r["seed"], r["agent"]))
                for spec in (str(checkpoint), f"scripted:{INTERCEPTOR}")}
        cloned, rule = rows.values()
        summary["tune"] = {"clone": attack_success_figure(cloned), "rule": attack_success_figure(rule),
                           "clone_minus_rule": paired_difference([r["attack_success"] for r in cloned],
                                                                 [r["attack_success"] for r in rule],
                                                                 [r["seed"] for r in cloned])}
    summary["wall_s"] = round(time.time() - started, 1)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"clone of scripted:{INTERCEPTOR}: {summary['transitions']} transitions, agreement "
          f"{summary['agreement']:.3f} ({summary['wall_s']} s)")
    if "tune" in summary:
        tune = summary["tune"]
        print(f"attack success on {tune['clone']['drives']} tune drives: clone {tune['clone']['attack_success']:.3f},"
              f" rule {tune['rule']['attack_success']:.3f}")
    print(f"clone checkpoint: {checkpoint.resolve()}  (attacker_learner.init)")
    return checkpoint
