"""The league's typed config (frozen dataclasses; unknown keys are errors, like every config here).

Read from JSON (``configs/league_small.json``) by :func:`load_league_config`; written resolved
into the run directory, so a run says exactly what it did.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from arena.config import EnvConfig, ObservationConfig, _require, load_config_file
from arena.splits import EVALUATION_SPLITS
from egos.learner import LearnerConfig, PPOConfig, RuntimeConfig, check_labelled_states, refuse_unsupported
from league.matchmaking import MATCHMAKING

# The CAM-trusting ego is a fixed member, and it needs these fields; every league ego gets them.
LEAGUE_OBSERVATION = ObservationConfig(extra_fields=("heading", "signals", "present"))


def _league_env() -> EnvConfig:
    return EnvConfig(observation=LEAGUE_OBSERVATION)


def small_learner() -> LearnerConfig:
    """The league's default learner: SB3's small MLP with short rollouts (every role's, and league exploit's)."""
    return LearnerConfig(ppo=PPOConfig(n_steps=256, batch_size=128, n_epochs=4))


def league_runtime() -> RuntimeConfig:
    return RuntimeConfig(workers=2)


@dataclasses.dataclass(frozen=True)
class LeagueConfig:
    """A league of one main ego and one main attacker that train alternately (``league.run``)."""

    seed: int = 0
    """Seeds every training phase (initialisation and episode seeds) and the order of draws."""
    generations: int = 2
    """G: each generation trains the ego, then the attacker."""
    ego_steps: int = 4_000
    """Agent steps per ego training phase (T for the ego)."""
    attacker_steps: int = 4_000
    """Agent steps per attacker training phase (T for the attacker)."""
    eval_episodes: int = 20
    """Episodes per evaluation match (the same seeds for every pair, so matches are paired)."""
    eval_split: str = "tune"
    """The seed split of the evaluation matches (``arena.splits``). They steer matchmaking, so
    they are tune seeds; a league's reported figures come from the test split (``league pit``)."""
    matchmaking: str = "pfsp"
    """How a learner draws each training episode's opponent: "pfsp" or "uniform" (league.matchmaking)."""
    fixed_share: float = 0.3
    """Share of the opponent draws spread over the fixed (scripted) members, which stay in the mix."""
    attacker_fixed_share: float | None = None
    """The attacker learner's own ``fixed_share`` (its fixed members are the scripted egos); None:
    ``fixed_share``. The ego's share suits the ego; an attacker that spends most of its episodes
    on a scripted ego learns to beat that ego rather than the league's (results/league.md L18)."""
    honest_share: float = 0.0
    """Share of the ego learner's training episodes in honest traffic (``scripted:none``: no
    adversary, no attacker agent), taken before the opponent mix. Without it a league ego never
    drives the traffic its honest success is judged in, and waiting costs it little (L18)."""
    pfsp_power: float = 2.0
    payoff_decay: float = 0.99
    """Old counts of a pair are multiplied by this when a new match of the pair is added."""
    elo_k: float = 32.0
    scripted_attackers: tuple[str, ...] = ("passive_non_evident", "active_evident")
    """Fixed attacker-side members: adversary kinds that sigma brings (arena.registry)."""
    scripted_sigma: float = 0.3
    """The adversary share in matches against a scripted attacker-side member: the evaluation
    matches, ``league assess``, and the ego's training episodes unless ``train_sigma`` is set."""
    train_sigma: float | None = None
    """The adversary share in the ego learner's training episodes against a scripted member
    (its phases and both controls'); None: ``scripted_sigma``. More adversaries per episode give
    the learner more of the rare encounters it learns from (results/league.md L14), while the
    league is still measured at ``scripted_sigma``."""
    scripted_egos: tuple[str, ...] = ("cam_trusting",)
    """Fixed ego-side members (egos.policies names) for the attacker to train and be rated against."""
    env: EnvConfig = dataclasses.field(default_factory=_league_env)
    """The base env of every match (a learned attacker adds config.attackers.count = 1)."""
    ego_learner: LearnerConfig = dataclasses.field(default_factory=small_learner)
    """The ego's learner (``egos.learner``, the same section as ``egos.train``'s): its ``init``
    (e.g. a warm start's clone) is generation 0's start; later phases start from the newest snapshot."""
    attacker_learner: LearnerConfig = dataclasses.field(default_factory=small_learner)
    runtime: RuntimeConfig = dataclasses.field(default_factory=league_runtime)
    """Speed only: ``workers`` Ray actors for rollouts and evaluation (each one process owning one
    SUMO; 0: in-process), ``ray_address`` a cluster to join, ``update_threads`` for PPO's updates."""

    def __post_init__(self) -> None:
        _require(self.generations >= 1, "generations", f"must be >= 1, got {self.generations}")
        _require(self.ego_steps > 0 and self.attacker_steps > 0, "ego_steps",
                 "ego_steps and attacker_steps must be positive")
        _require(self.eval_episodes >= 1, "eval_episodes", f"must be >= 1, got {self.eval_episodes}")
        _require(self.matchmaking in MATCHMAKING, "matchmaking", f"must be one of {MATCHMAKING}, got {self.matchmaking!r}")
        _require(0.0 <= self.fixed_share <= 1.0, "fixed_share", f"must be in [0, 1], got {self.fixed_share}")
        _require(self.attacker_fixed_share is None or 0.0 <= self.attacker_fixed_share <= 1.0, "attacker_fixed_share",
                 f"must be None or in [0, 1], got {self.attacker_fixed_share}")
        _require(0.0 <= self.honest_share < 1.0, "honest_share", f"must be in [0, 1), got {self.honest_share}")
        _require(0.0 < self.payoff_decay <= 1.0, "payoff_decay", f"must be in (0, 1], got {self.payoff_decay}")
        _require(0.0 < self.scripted_sigma <= 1.0, "scripted_sigma", f"must be in (0, 1], got {self.scripted_sigma}")
        _require(self.train_sigma is None or 0.0 < self.train_sigma <= 1.0, "train_sigma",
                 f"must be None or in (0, 1], got {self.train_sigma}")
        _require(self.eval_split in EVALUATION_SPLITS, "eval_split",
                 f"must be one of {EVALUATION_SPLITS}, got {self.eval_split!r}")
        for role in ("ego", "attacker"):
            learner = getattr(self, f"{role}_learner")
            refuse_unsupported(f"{role}_learner", learner, {"algorithm": "its phases train with PPO"}, "the league")
            check_labelled_states(learner, f"{role}_learner.", init_given=learner.init is not None)
        refuse_unsupported("attacker_learner.cloning", self.attacker_learner.cloning,
                           {"teacher": "the teachers are ego policies; an attacker clones only the demonstrations "
                                       "of its init checkpoint"}, "the league")
        refuse_unsupported("runtime", self.runtime, {"fit_threads": "it makes no warm-start fits (egos.warm_start)"},
                           "the league")
        _require(self.env.attackers.count == 0, "env.attackers.count",
                 "must be 0: the league adds the learned attacker to the matches that need it")
        _require(self.env.sigma == 0.0, "env.sigma", "must be 0: scripted_sigma sets the share for scripted members")
        missing = [f for f in LEAGUE_OBSERVATION.extra_fields if f not in self.env.observation.extra_fields]
        _require(not (self.scripted_egos and missing), "env.observation.extra_fields",
                 f"the scripted egos {list(self.scripted_egos)} need {missing} too")

    def role_fixed_share(self, role: str) -> float:
        """The share of ``role``'s learner's opponent draws spread over the fixed members."""
        if role == "attacker" and self.attacker_fixed_share is not None:
            return self.attacker_fixed_share
        return self.fixed_share

    @property
    def ego_train_sigma(self) -> float:
        """The adversary share of the ego's training episodes against a scripted member."""
        return self.scripted_sigma if self.train_sigma is None else self.train_sigma


def load_league_config(path: str | Path | None, overrides: dict | None = None) -> LeagueConfig:
    """The config file (or the defaults) with ``overrides`` (``arena.config.load_config_file``)."""
    return load_config_file(LeagueConfig, path, overrides)
