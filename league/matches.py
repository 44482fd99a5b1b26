"""Matches between an ego player and an attacker player: the env each needs, the policies, the drives.

A pair decides the env:

* against a **scripted** attacker-side member (an adversary kind), sigma = ``scripted_sigma``
  of that kind, no attacker agent; its attack succeeds on a drive when the ego collides with
  an adversary;
* against a **learned** attacker, one attacker agent (``config.attackers.count = 1``) driven by
  its checkpoint; its attack succeeds on a drive when the ego collides with the attacker;
* against ``scripted:interceptor``, the same attacker agent driven by the active-evident kind's
  rule (``adversaries.active.InterceptingAttacker``): what the learned attacker's body and
  action space achieve with that rule, the yardstick of a learned attacker.

Both facts come from SUMO's collision report (the env's ground truth). Everything here is plain
functions of specs and settings, so a Ray actor (``league.rollouts``) runs exactly the same
code as the in-process loop.
"""
from __future__ import annotations

import contextlib
import dataclasses
import re
from pathlib import Path
from typing import Callable

import numpy as np
from pettingzoo import ParallelEnv

import arena
from adversaries.active import InterceptingAttacker
from arena import registry
from arena.config import EnvConfig, config_from_dict, config_to_dict
from egos.checkpoint import CheckpointError, LearnedEgo, checkpoint_role, observation_env, read_meta
from egos.policies import check_policy, make_policy
from egos.evaluate import run_drive_tests
from league.config import LEAGUE_OBSERVATION
from league.players import scripted_name

LEAGUE_COLUMNS = ("attacker", "attack_success", "phase")  # record columns a match adds
INTERCEPTOR = "interceptor"  # the scripted player that drives an attacker agent (see the module docstring)


def part_name(*pieces: str) -> str:
    """A records part name (``arena.records.write_records``) from player names and labels,
    joined by "-", with anything but letters, digits, "_", "." and "-" replaced by "_"."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", "-".join(pieces))


def drives_attacker_agent(spec: str) -> bool:
    """True if ``spec``'s player is an attacker agent (a checkpoint or the interceptor), False for
    an adversary kind that sigma brings (or none)."""
    return scripted_name(spec) in (None, INTERCEPTOR)


def match_settings(base_env: EnvConfig, attacker_spec: str, scripted_sigma: float) -> dict:
    """Plain env settings for a match against ``attacker_spec`` (see the module docstring)."""
    settings = config_to_dict(base_env)
    kind = scripted_name(attacker_spec)
    if drives_attacker_agent(attacker_spec):
        settings["attackers"] = {**settings["attackers"], "count": 1}
    elif kind != "none":
        settings["sigma"] = scripted_sigma
        settings["adversaries"] = {**settings["adversaries"], "mix": {kind: 1.0}}
    return settings


def match_base_env(*specs: str) -> EnvConfig:
    """The base env of a match outside a league (``league pit``, ``league exploit``): the
    observation layout of the first checkpoint among ``specs`` (with the misbehaviour checks behind
    a suspicion field, ``egos.checkpoint.observation_env``), or the league's for scripted ones;
    with an attacker checkpoint among them, that attacker's body (``attackers``, the count aside:
    it acts in the action space it trained in)."""
    metas = {spec: read_meta(spec) for spec in specs if scripted_name(spec) is None}
    base = (config_from_dict(EnvConfig, observation_env(next(iter(metas.values())))) if metas
            else EnvConfig(observation=LEAGUE_OBSERVATION))
    for meta in metas.values():
        trained_in = meta.get("config", {}).get("env")
        if checkpoint_role(meta) == "attacker" and trained_in is not None:
            body = config_from_dict(EnvConfig, trained_in).attackers
            return dataclasses.replace(base, attackers=dataclasses.replace(body, count=0))
    return base


def check_spec(spec: str, role: str, root: str | Path = ".") -> None:
    """A clear error for a spec that names no player of ``role``."""
    name = scripted_name(spec)
    if name is not None and role == "ego":
        try:
            check_policy(name)  # a name, a variant or a preset such as cam_trusting@D
        except ValueError as exc:
            raise ValueError(f"ego: unknown scripted player {spec!r} ({exc})") from None
        return
    if name is not None:
        known = registry.adversary_kinds() + ["none", INTERCEPTOR]
        if name not in known:
            raise ValueError(f"{role}: unknown scripted player {spec!r}; known: {[f'scripted:{k}' for k in known]}")
        return
    path = Path(root) / spec
    if not (path / "meta.json").is_file():
        raise CheckpointError(f"{role}: {path} is not a checkpoint folder (no meta.json) and not scripted:NAME")


def ego_policy(spec: str, env, root: str | Path = "."):
    name = scripted_name(spec)
    if name is not None:
        return make_policy(name, env, np.random.default_rng(0))
    return LearnedEgo(Path(root) / spec, env=env, role="ego")


def attacker_policy(spec: str, env, root: str | Path = "."):
    """The attacker agent's policy, or None for an adversary kind (it drives itself)."""
    if scripted_name(spec) == INTERCEPTOR:
        return InterceptingAttacker(env)
    if scripted_name(spec) is not None:
        return None
    return LearnedEgo(Path(root) / spec, env=env, role="attacker")


class JointPolicy:
    """Dispatches each agent's observation to the policy of its role; ``name`` is the ego's."""

    def __init__(self, env, policies: dict[str, object]) -> None:
        self.roles = env.roles
        self.policies = {role: p for role, p in policies.items() if p is not None}
        self.name = policies["ego"].name

    def act(self, observations: dict[str, np.ndarray]) -> dict[str, int]:
        actions = {}
        for role, policy in self.policies.items():
            mine = {a: o for a, o in observations.items() if self.roles[a] == role}
            if mine:
                actions.update(policy.act(mine))
        return actions


@contextlib.contextmanager
def match_env(ego_spec: str, attacker_spec: str, *, base_env: EnvConfig, scripted_sigma: float,
              root: str | Path = "."):
    """The pair's env and its joint policy, as ``with match_env(...) as (env, policy)``; the env
    (and so its SUMO) is closed on leaving, so a caller reads what it needs inside."""
    settings = match_settings(base_env, attacker_spec, scripted_sigma)
    env = arena.parallel_env(config=arena.make_config(**settings))
    try:
        ego = ego_policy(ego_spec, env, root)
        yield env, JointPolicy(env, {"ego": ego, "attacker": attacker_policy(attacker_spec, env, root)})
    finally:
        env.close()


def play_match(ego_spec: str, attacker_spec: str, seeds: list[int], *, base_env: EnvConfig, scripted_sigma: float,
               root: str | Path = ".", ego_name: str | None = None, attacker_name: str | None = None,
               run: str = "league") -> list[dict]:
    """Drive ``seeds`` episodes of the pair; one record per ego drive (``arena.records`` columns plus
    ``attacker`` and ``attack_success``)."""
    with match_env(ego_spec, attacker_spec, base_env=base_env, scripted_sigma=scripted_sigma, root=root) as (env, policy):
        rows = run_drive_tests(env, policy, seeds, run=run)
    side = "attacker" if drives_attacker_agent(attacker_spec) else "adversary"
    for row in rows:
        row["policy"] = ego_name or ego_spec
        row["attacker"] = attacker_name or attacker_spec
        row["attack_success"] = attack_succeeded(row, side)
    return rows


def attack_succeeded(row: dict, side: str) -> bool:
    """True if the ego drive ``row`` (an ``arena.records`` row) ended in a collision, by SUMO's
    report, with a vehicle of ``side``: "attacker" (an attacker agent) or "adversary" (one that
    sigma brought)."""
    return bool(row["outcome"] == "collision" and row["collision_partner_kind"] == side)


@dataclasses.dataclass(frozen=True)
class Opponents:
    """What a learner trains against: opponent specs and their probabilities (one draw per episode)."""

    specs: tuple[str, ...]
    probabilities: tuple[float, ...]


class RoleView(ParallelEnv):
    """The env as one role's learner sees it: only that role's agents, the others driven by an
    opponent drawn per episode (``Opponents``), the env rebuilt when a draw needs other settings
    (a scripted member's sigma, or an attacker agent). An episode ends for the learner when its
    last agent is done, whatever the opponents still do."""

    metadata = {"name": "league_role_view", "render_modes": []}

    def __init__(self, role: str, opponents: Opponents, *, base_env: EnvConfig, scripted_sigma: float,
                 root: str | Path = ".", seed: int = 0) -> None:
        self.role, self.opponents = role, opponents
        self.base_env, self.scripted_sigma, self.root = base_env, scripted_sigma, root
        self._rng = np.random.default_rng(seed)
        self._env = None
        self._settings = None
        self._policies: dict[str, Callable] = {}
        # the learner's agents are the same in every match: egos always, and attacker_0 in every
        # match an attacker learner plays (its opponents are egos)
        probe = match_settings(base_env, "learned" if role == "attacker" else opponents.specs[0], scripted_sigma)
        probe_env = arena.parallel_env(config=arena.make_config(**probe))
        self.possible_agents = [a for a in probe_env.possible_agents if probe_env.roles[a] == role]
        self._spaces = {a: (probe_env.observation_space(a), probe_env.action_space(a)) for a in self.possible_agents}
        self.layout = probe_env.layouts[role].describe()
        probe_env.close()
        self.agents: list[str] = []
        self.opponent: str | None = None

    @property
    def match_env(self):
        """The arena env of the current episode (None before the first reset)."""
        return self._env

    def observation_space(self, agent):
        return self._spaces[agent][0]

    def action_space(self, agent):
        return self._spaces[agent][1]

    def _opponent_policy(self, spec: str):
        key = (spec, id(self._env))
        if key not in self._policies:
            self._policies = {k: v for k, v in self._policies.items() if k[1] == id(self._env)}
            other = "attacker" if self.role == "ego" else "ego"
            self._policies[key] = (attacker_policy(spec, self._env, self.root) if other == "attacker"
                                   else ego_policy(spec, self._env, self.root))
        return self._policies[key]

    def reset(self, seed=None, options=None):
        self.opponent = self.opponents.specs[int(self._rng.choice(len(self.opponents.specs),
                                                                  p=np.asarray(self.opponents.probabilities)))]
        attacker = self.opponent if self.role == "ego" else "learned"
        settings = match_settings(self.base_env, attacker, self.scripted_sigma)
        if settings != self._settings:
            if self._env is not None:
                self._env.close()
            self._env = arena.parallel_env(config=arena.make_config(**settings))
            self._settings = settings
        observations, infos = self._env.reset(seed=seed)
        self._opponent = self._opponent_policy(self.opponent)
        self._last = observations
        self.agents = [a for a in self._env.agents if a in self._spaces]
        return ({a: observations[a] for a in self.agents}, {a: infos[a] for a in self.agents})

    def step(self, actions):
        others = {a: o for a, o in self._last.items() if a in self._env.agents and a not in self._spaces}
        full = dict(actions)
        if others and self._opponent is not None:
            full.update(self._opponent.act(others))
        observations, rewards, terminations, truncations, infos = self._env.step(full)
        self._last = observations
        mine = [a for a in observations if a in self._spaces]
        self.agents = [a for a in self._env.agents if a in self._spaces]
        pick = lambda d: {a: d[a] for a in mine}  # noqa: E731
        return pick(observations), pick(rewards), pick(terminations), pick(truncations), pick(infos)

    def close(self):
        if self._env is not None:
            self._env.close()
        self._env, self._settings, self._policies = None, None, {}
