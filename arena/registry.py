"""The world's seams for adversaries: interfaces and a registry of them by name.

The arena knows nothing of particular adversaries. It defines

* a *CAM attack*: a factory ``make(params: Mapping, rng) -> CamAttack``, where a CamAttack is a
  hook for :meth:`arena.cam.CamChannel.set_hook` (``attack(true_cam, rng) -> claimed_cam``) that
  also says whether its claims stay plausible (``attack.plausible``: on the road, under the
  limit, consistent from message to message);
* an *adversary kind*: a factory ``make(spec, attack, params: Mapping, rng) -> AdversaryBehaviour``;

and finds them through entry points, group ``arena.cam_attacks`` and ``arena.adversaries``,
declared by any installed package (this project's ``adversaries`` package declares its own in
``setup.cfg``), so a third party can add an attack without touching the world.
"""
from __future__ import annotations

import functools
import importlib.metadata
from typing import Any, Callable, Mapping, Protocol

import numpy as np

from arena.config import ConfigError

ATTACK_GROUP = "arena.cam_attacks"
ADVERSARY_GROUP = "arena.adversaries"


class CamAttack(Protocol):
    """A CAM hook: ``__call__(true_cam, rng) -> claimed_cam``. An attack that needs to know the
    junction may also define ``bind(centre_xy, stop_line_m)``: the env calls it once per episode,
    before the first CAM, for every sender whose hook it is (scripted adversary or learned attacker)."""

    plausible: bool

    def __call__(self, cam: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...


class AdversaryBehaviour:
    """How one adversary vehicle drives and lies. Subclasses override what they need.

    Attributes:
        vehicle_id: its SUMO id.
        vtype: the SUMO vehicle type it is inserted with ("honest" drives as SUMO's safe driver,
            "adversary" is the red type for drivers that break rules).
        attack: the CAM hook its messages pass through (None: it tells the truth).
    """

    vtype = "honest"

    def __init__(self, vehicle_id: str, attack: CamAttack | None) -> None:
        self.vehicle_id = vehicle_id
        self.attack = attack

    def on_insert(self, env) -> None:
        """Called once, in the SUMO step the vehicle enters the network."""

    def control(self, env) -> None:
        """Called at every decision instant (every ``decision_interval_s``) while it is on the road."""

    def on_step(self, env) -> None:
        """Called every SUMO step while it is on the road; only if a subclass overrides it (it costs)."""

    @property
    def acts_every_step(self) -> bool:
        return type(self).on_step is not AdversaryBehaviour.on_step


@functools.lru_cache(maxsize=None)
def _group(group: str) -> dict[str, Any]:
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=group)}


def attack_names() -> list[str]:
    return sorted(_group(ATTACK_GROUP))


def adversary_kinds() -> list[str]:
    return sorted(_group(ADVERSARY_GROUP))


def _load(group: str, name: str, what: str) -> Callable:
    entry = _group(group).get(name)
    if entry is None:
        known = sorted(_group(group))
        raise ValueError(f"unknown {what} {name!r}; known: {known or 'none installed (pip install the adversaries package)'}")
    return entry.load()


def _params(factory, params: Mapping[str, Any], path: str):
    """The factory's typed ``Params`` from plain data (unknown keys and bad values are errors)."""
    from arena.config import config_from_dict

    return config_from_dict(factory.Params, dict(params), path=path)


def make_attack(name: str, params: Mapping[str, Any], rng: np.random.Generator) -> CamAttack:
    """A fresh CAM attack (with its own history) by registered name."""
    factory = _load(ATTACK_GROUP, name, "CAM attack")
    return factory(_params(factory, params, f"adversaries.attack_params.{name}."), rng)


def make_adversary(kind: str, spec, attack: CamAttack | None, params: Mapping[str, Any],
                   rng: np.random.Generator) -> AdversaryBehaviour:
    """A fresh adversary behaviour by registered kind."""
    factory = _load(ADVERSARY_GROUP, kind, "adversary kind")
    return factory(spec, attack, _params(factory, params, f"adversaries.kind_params.{kind}."), rng)


def validate(config) -> None:
    """Check an AdversaryConfig against the registry: names known, parameters valid, and each
    kind's attacks allowed for it (a kind may refuse implausible attacks)."""
    check_names(config.mix, config.attacks, config.attack_params, config.kind_params)
    for name, params in config.attack_params.items():
        _params(_load(ATTACK_GROUP, name, "CAM attack"), params, f"adversaries.attack_params.{name}.")
    for kind in config.mix:
        factory = _load(ADVERSARY_GROUP, kind, "adversary kind")
        _params(factory, config.kind_params.get(kind, {}), f"adversaries.kind_params.{kind}.")
        for attack in attack_mix(config, kind):
            attack_factory = _load(ATTACK_GROUP, attack, "CAM attack")
            attack_params = _params(attack_factory, config.attack_params.get(attack, {}),
                                    f"adversaries.attack_params.{attack}.")
            if getattr(factory, "plausible_attacks_only", False) and not attack_factory.is_plausible(attack_params):
                raise ConfigError(f"adversaries.attacks.{kind}: {attack!r} with {attack_params} makes implausible "
                                  f"claims, and {kind} adversaries lie only plausibly")


def attack_changes(name: str) -> frozenset[str]:
    """The CAM fields an attack's claims may change (its factory's ``changes``; every field of
    ``arena.cam.CAM_FIELDS`` for an attack that does not say)."""
    from arena.cam import CAM_FIELDS

    return frozenset(getattr(_load(ATTACK_GROUP, name, "CAM attack"), "changes", CAM_FIELDS))


def require_visible_attacks(config) -> None:
    """ConfigError if an env config (``arena.config.EnvConfig``) lets a scripted adversary send
    a lie that changes no CAM field its egos observe (``arena.observation.observed_cam_fields``),
    e.g. ``fake_turn_signal`` for an observation without "signals": such a lie is no lie to that
    policy, and a robustness figure that counts it measures nothing. Checked by the evaluation
    and the sweep before they drive; the env itself allows it (a test may want it)."""
    from arena.config import ConfigError
    from arena.observation import observed_cam_fields

    if config.sigma == 0.0:
        return
    seen = observed_cam_fields(config.observation)
    adversaries = config.adversaries
    for kind, weight in adversaries.mix.items():
        if weight <= 0:
            continue
        for attack, share in attack_mix(adversaries, kind).items():
            changes = attack_changes(attack)
            if share > 0 and not changes & seen:
                raise ConfigError(
                    f"adversaries.attacks.{kind}: {attack!r} changes only {sorted(changes)} of a CAM, and the "
                    f"policy's observation reads {sorted(seen)}: the lie cannot reach it. Add the field to "
                    f"observation.extra_fields, or give {kind} attacks the policy can see")


def attack_mix(config, kind: str) -> Mapping[str, float]:
    """The CAM attacks (name -> weight) that ``kind``'s adversaries draw from under an
    AdversaryConfig: its entry in ``config.attacks`` (``{}``: they tell the truth), else the kind's own."""
    return config.attacks[kind] if kind in config.attacks else default_attacks(kind)


def default_attacks(kind: str) -> Mapping[str, float]:
    """A kind's own attack mix (its factory's ``default_attacks``)."""
    return getattr(_load(ADVERSARY_GROUP, kind, "adversary kind"), "default_attacks", {})


def check_names(mix: Mapping[str, float], attacks: Mapping[str, Mapping[str, float]],
                attack_params: Mapping[str, Any], kind_params: Mapping[str, Any]) -> None:
    """Raise ConfigError naming the config field of the first unknown kind or attack."""
    for field, names, known, what in (
        ("adversaries.mix", list(mix), adversary_kinds(), "adversary kind"),
        ("adversaries.attacks", list(attacks), adversary_kinds(), "adversary kind"),
        ("adversaries.kind_params", list(kind_params), adversary_kinds(), "adversary kind"),
        ("adversaries.attack_params", list(attack_params), attack_names(), "CAM attack"),
        ("adversaries.attacks", [a for table in attacks.values() for a in table], attack_names(), "CAM attack"),
    ):
        for name in names:
            if name not in known:
                raise ConfigError(f"{field}: unknown {what} {name!r}; known: {known}")
