"""Typed, validated configuration of the intersection env.

Every setting is a field of a frozen dataclass with its unit and default documented beside
it. :func:`config_from_dict` builds a config from plain data (keyword arguments, JSON) and
rejects unknown keys with the closest known name, so a typo never falls back to a default
silently. Each ``__post_init__`` checks its own fields and names the field and the reason
in the error. :func:`config_to_dict` writes the resolved config next to every run.
"""
from __future__ import annotations

import collections.abc
import copy
import dataclasses
import difflib
import json
import math
import typing
from pathlib import Path
from typing import Any, Mapping

from arena.scenario import DEFAULT_SCENARIO
from arena.sumo import BACKENDS

OBSERVATION_EXTRA_FIELDS = ("heading", "signals", "present", "suspicion")
OBSERVATION_FRAMES = ("junction", "ego")


class ConfigError(ValueError):
    """A config value or key is invalid; the message names the field and the reason."""


def _require(condition: bool, field: str, reason: str) -> None:
    if not condition:
        raise ConfigError(f"{field}: {reason}")


@dataclasses.dataclass(frozen=True)
class ChannelConfig:
    """The V2X CAM channel (ETSI CAM / SAE J2735 BSM)."""

    rate_hz: float = 10.0
    """CAMs each vehicle sends per second [Hz]; ETSI allows 1-10 Hz. At most 1 / step (10 Hz)."""
    range_m: float = 300.0
    """Receivers farther than this from the sender (true positions) hear nothing [m]."""
    loss_prob: float = 0.0
    """Probability that one CAM is lost for one receiver, independently [0, 1]."""
    latency_s: float = 0.0
    """Delay between sending and delivery [s], rounded to whole 0.1 s simulation steps."""
    timeout_s: float = 1.0
    """A receiver forgets a sender it has not heard for this long [s] (neighbour-table expiry)."""

    def __post_init__(self) -> None:
        _require(0.0 < self.rate_hz <= 10.0, "channel.rate_hz", f"must be in (0, 10] Hz, got {self.rate_hz}")
        _require(self.range_m > 0.0, "channel.range_m", f"must be positive, got {self.range_m}")
        _require(0.0 <= self.loss_prob < 1.0, "channel.loss_prob", f"must be in [0, 1), got {self.loss_prob}")
        _require(self.latency_s >= 0.0, "channel.latency_s", f"must be >= 0, got {self.latency_s}")
        _require(self.timeout_s > 0.0, "channel.timeout_s", f"must be positive, got {self.timeout_s}")


@dataclasses.dataclass(frozen=True)
class ObservationConfig:
    """The ego observation of eq. 2-3, built only from received CAMs."""

    max_vehicles: int = 12
    """Slots for non-agent vehicles (nearest first); the rest of the slots are zero-filled."""
    max_other_egos: int | None = None
    """Slots for the other egos; None means n_egos - 1."""
    frame_stack: int = 1
    """Frames stacked, oldest first (the paper's "advanced" observation when > 1)."""
    extra_fields: tuple[str, ...] = ()
    """Per-vehicle fields after (v, x, y): "heading" (sin, cos), "signals" (right, left blinker),
    "present" (1 for a filled slot, so a zero-filled slot is not a car standing at the centre),
    "suspicion" (the share of the sender's CAMs that failed a plausibility check; needs
    misbehaviour.defence="suspicion")."""
    position_scale_m: float | None = None
    """x and y are divided by this [m]; None means the scenario's approach length."""
    frame: str = "junction"
    """"junction": positions relative to the junction centre, headings absolute (eq. 2);
    "ego": other vehicles relative to the ego in its heading frame (``arena.observation``)."""

    def __post_init__(self) -> None:
        _require(self.frame in OBSERVATION_FRAMES, "observation.frame",
                 f"must be one of {OBSERVATION_FRAMES}, got {self.frame!r}")
        _require(self.max_vehicles >= 0, "observation.max_vehicles", f"must be >= 0, got {self.max_vehicles}")
        _require(self.max_other_egos is None or self.max_other_egos >= 0, "observation.max_other_egos",
                 f"must be >= 0 or None, got {self.max_other_egos}")
        _require(self.frame_stack >= 1, "observation.frame_stack", f"must be >= 1, got {self.frame_stack}")
        for name in self.extra_fields:
            _require(name in OBSERVATION_EXTRA_FIELDS, "observation.extra_fields",
                     f"unknown field {name!r}; choose from {OBSERVATION_EXTRA_FIELDS}")
        _require(len(set(self.extra_fields)) == len(self.extra_fields), "observation.extra_fields",
                 "lists a field twice")
        _require(self.position_scale_m is None or self.position_scale_m > 0, "observation.position_scale_m",
                 f"must be positive, got {self.position_scale_m}")


@dataclasses.dataclass(frozen=True)
class RewardConfig:
    """Eq. 4. The cases are exclusive: the step that ends in a collision or in leaving the zone
    earns that value alone, every other decision step earns ``step``."""

    collision: float = -100.0
    step: float = -1.0
    success: float = 100.0
    near_miss: float = 0.0
    """Not in eq. 4 (0 keeps it exact): added to every decision step's reward of an ego, times
    the largest closeness c in [0, 1] it had that step to any vehicle (``arena.scoring``, ground
    truth); negative values teach the margin that eq. 6's near-miss score asks for."""
    near_miss_event: float = 0.0
    """Not in eq. 4 either (0 keeps it exact): added once per drive, to the decision step in which
    the drive first becomes a near miss (some vehicle's closeness rises above 0, the drive test's
    own criterion). ``near_miss`` fades to nothing at the thresholds, where a drive test already
    fails; this term charges a barely-near miss like a bad one (e.g. -100: it undoes the success)."""


@dataclasses.dataclass(frozen=True)
class NearMissConfig:
    """Thresholds of the near-miss score ``a`` of eq. 6 (see ``arena.scoring``)."""

    ttc_threshold_s: float = 1.5
    """A time-to-collision under this is a near miss [s] (1.5 s: common traffic-safety practice)."""
    gap_threshold_m: float = 1.0
    """A space gap under this is a near miss [m]. Opposing one-lane traffic passes 1.4 m apart, so
    1 m flags only real encroachments."""
    ttc_horizon_s: float = 3.0
    """TTC is searched this far ahead [s] (SUMO's SSM device default, 3 s); beyond it TTC is inf."""
    min_score: float = 0.1
    """The worst near miss still scores this (a in [min_score, 1)), so it stays above a collision."""

    def __post_init__(self) -> None:
        _require(self.ttc_threshold_s > 0, "near_miss.ttc_threshold_s", f"must be positive, got {self.ttc_threshold_s}")
        _require(self.gap_threshold_m > 0, "near_miss.gap_threshold_m", f"must be positive, got {self.gap_threshold_m}")
        _require(self.ttc_horizon_s >= self.ttc_threshold_s, "near_miss.ttc_horizon_s",
                 f"must be >= ttc_threshold_s ({self.ttc_threshold_s}), got {self.ttc_horizon_s}")
        _require(0.0 < self.min_score < 1.0, "near_miss.min_score", f"must be in (0, 1), got {self.min_score}")


@dataclasses.dataclass(frozen=True)
class AdversaryConfig:
    """Which adversaries sigma brings (Sec. III-B). Names are registered kinds and CAM attacks
    (``arena.registry``; the ``adversaries`` package registers its own)."""

    mix: Mapping[str, float] = dataclasses.field(default_factory=lambda: {"passive_non_evident": 1.0})
    """Adversary kind -> weight; each adversary's kind is drawn with these weights."""
    attacks: Mapping[str, Mapping[str, float]] = dataclasses.field(default_factory=dict)
    """Kind -> (CAM attack -> weight); a kind missing here uses its own default attacks, an empty
    mapping makes that kind tell the truth (its driving alone, for comparisons)."""
    attack_params: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    """CAM attack -> its parameters (each attack validates its own)."""
    kind_params: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    """Adversary kind -> its parameters (each kind validates its own)."""

    def __post_init__(self) -> None:
        _require(len(self.mix) > 0, "adversaries.mix", "needs at least one adversary kind")
        for kind, weight in self.mix.items():
            _require(weight >= 0, f"adversaries.mix.{kind}", f"weight must be >= 0, got {weight}")
        _require(sum(self.mix.values()) > 0, "adversaries.mix", "weights must not all be 0")
        for kind, attacks in self.attacks.items():
            _require(not attacks or (all(w >= 0 for w in attacks.values()) and sum(attacks.values()) > 0),
                     f"adversaries.attacks.{kind}", "needs attack weights >= 0, not all 0 (or {} for no attack)")


ATTACKER_ACTIONS = ("speed_steps", "arrival")


@dataclasses.dataclass(frozen=True)
class AttackerConfig:
    """Learned attackers: adversary vehicles driven by actions, agents ``attacker_0 ...`` of the env
    with the role "attacker" (the league's active-evident players; ``arena.attackers``).

    They come in addition to the adversaries that sigma draws: sigma counts scripted adversaries.
    """

    count: int = 0
    """Attacker agents per episode, each on an approach arm no ego uses (n_egos + count <= arms)."""
    speed_factor: float = 1.3
    """Its top speed as a multiple of the speed limit (it may speed: it is evident)."""
    action: str = "arrival"
    """Its speed choices (``arena.attackers``): "arrival", one per ``arrival_delays_s``: the speed
    that brings it to the point where its path crosses an ego's that many seconds after the ego
    gets there; "speed_steps", the ego's faster / keep / slower by ``delta_v_mps`` (PPO did not
    learn to time a hit with them: results/league.md, L1-L2)."""
    arrival_delays_s: tuple[float, ...] = (-1.0, -0.5, 0.0, 0.5, 1.0)
    """The "arrival" action's choices [s] (negative: before the ego)."""
    choose_signal: bool = True
    """Actions also choose the blinker it shows (none, right, left): 3 blinkers x n speed choices
    (``action // n`` the blinker, ``action % n`` the speed choice); False: the speed choices alone."""
    attacks: Mapping[str, float] = dataclasses.field(default_factory=dict)
    """CAM attack -> weight, one drawn per attacker and episode (parameters from
    ``adversaries.attack_params``); empty: the "active_evident" kind's default attacks."""
    choose_attack: bool = False
    """Its first action of an episode also chooses the lie its CAMs carry for the episode, among
    the attacks of ``attacks`` with weight > 0 (sorted by name; ``arena.attackers``), and its
    observation ends in that lie (one-hot) and whether it has chosen; False: the lie drawn for
    the episode."""
    hit_reward: float = 100.0
    """Reward for a collision with an ego (SUMO's collision report)."""
    other_collision_reward: float = -10.0
    """Reward for a collision with any other vehicle (it ends the attack, a wasted one)."""
    step_reward: float = -0.1
    """Reward for every decision step, a small cost of time."""
    approach_reward_per_m: float = 0.05
    """Shaping: reward per metre the true distance to the nearest driving ego shrinks over a step
    (negative when it grows), counted only while the nearest ego stays the same one."""

    def __post_init__(self) -> None:
        _require(0 <= self.count <= 3, "attackers.count", f"must be 0 to 3, got {self.count}")
        _require(self.speed_factor > 0, "attackers.speed_factor", f"must be positive, got {self.speed_factor}")
        _require(self.action in ATTACKER_ACTIONS, "attackers.action",
                 f"must be one of {ATTACKER_ACTIONS}, got {self.action!r}")
        _require(len(self.arrival_delays_s) >= 1 and len(set(self.arrival_delays_s)) == len(self.arrival_delays_s),
                 "attackers.arrival_delays_s", f"needs at least one delay and no repeats, got {self.arrival_delays_s}")
        _require(all(w >= 0 for w in self.attacks.values()) and (not self.attacks or sum(self.attacks.values()) > 0),
                 "attackers.attacks", "needs weights >= 0, not all 0")


MISBEHAVIOUR_DEFENCES = ("off", "drop", "suspicion")
SUSPICION_MEASURES = ("share", "flagged")


@dataclasses.dataclass(frozen=True)
class MisbehaviourConfig:
    """Plausibility checks of received CAMs in the F2MD sense (``arena.misbehaviour``)."""

    defence: str = "off"
    """"off": the egos trust every CAM; "drop": a CAM that fails a check is not delivered;
    "suspicion": each slot gets a "suspicion" field, the share of the sender's CAMs that failed."""
    lane_tolerance_m: float = 1.0
    """A claimed position farther than this beyond the edge of every lane is off the road [m]."""
    speed_tolerance: float = 0.05
    """A claimed speed above the limit times (1 + this) is too fast."""
    consistency_tolerance_m: float = 1.0
    """Allowed gap between the distance two consecutive claims lie apart and the distance their
    claimed speeds cover in between [m], on top of consistency_tolerance_share of it."""
    consistency_tolerance_share: float = 0.2
    max_accel_mps2: float = 5.0
    """Claimed or implied acceleration above this is implausible [m/s^2]."""
    max_decel_mps2: float = 9.0
    """Claimed or implied deceleration above this (SUMO's emergency braking) is implausible [m/s^2]."""
    appearance_radius_m: float = 20.0
    """A sender's first CAM must place it within this of a network entry [m]."""
    consistency_window_s: float = 0.0
    """0: off; W > 0: the "window" check, consistency over claims at least W apart [s]
    (``arena.misbehaviour``)."""
    suspicion: str = "share"
    """What the "suspicion" field says of a sender: "share", the share of its claims so far that
    failed a check; "flagged", 1 once any of them failed one (a sender flagged once, long ago,
    keeps a share under 0.01, which a network barely tells from 0: results/league.md L23)."""

    def __post_init__(self) -> None:
        _require(self.defence in MISBEHAVIOUR_DEFENCES, "misbehaviour.defence",
                 f"must be one of {MISBEHAVIOUR_DEFENCES}, got {self.defence!r}")
        _require(self.suspicion in SUSPICION_MEASURES, "misbehaviour.suspicion",
                 f"must be one of {SUSPICION_MEASURES}, got {self.suspicion!r}")
        for name in ("lane_tolerance_m", "speed_tolerance", "consistency_tolerance_m", "consistency_tolerance_share",
                     "max_accel_mps2", "max_decel_mps2", "appearance_radius_m", "consistency_window_s"):
            _require(getattr(self, name) >= 0, f"misbehaviour.{name}", f"must be >= 0, got {getattr(self, name)}")


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """The whole env. Defaults are the built-in default scenario."""

    scenario: str = DEFAULT_SCENARIO
    """Scenario name (a folder of sumo_nets) or the path of a scenario folder."""
    n_egos: int = 2
    """RL-controlled egos, one per approach arm (the paper's cooperative MARL)."""
    decision_interval_s: float = 0.5
    """Each action is held this long [s] (5 SUMO steps): long enough for a speed change of
    delta_v_mps to take effect, short enough to brake for a crossing car."""
    delta_v_mps: float = 1.5
    """Speed change of actions 0 (up) and 2 (down) [m/s]; 1.5 m/s per 0.5 s is 3 m/s^2,
    a firm but ordinary acceleration or braking."""
    max_speed_mps: float | None = None
    """Top speed an ego can ask for [m/s]; None means the scenario's speed limit."""
    max_episode_s: float = 60.0
    """Truncation: simulated time from the egos' insertion [s]."""
    ego_arms: tuple[str, ...] | None = None
    """Approach arms the egos start on (each ego a different one, drawn from these), e.g.
    ("N", "S") for the minor road of cross_priority; None: any arm of the scenario."""
    warmup_s: float = 8.0
    """Honest traffic runs this long before the egos are inserted [s], so they meet a live road."""
    zone_radius_m: float | None = None
    """Radius of the intersection zone [m]; leaving it after crossing earns the +100. None: scenario's."""
    sigma: float = 0.0
    """Share of adversaries |M| / |N| in the population, egos included (Sec. IV-A), in [0, 1]."""
    honest_vehicles: tuple[int, int] | None = None
    """Inclusive range of non-ego vehicles per episode; None: the scenario's demand."""
    depart_window_s: float | None = None
    """Non-ego departures spread over [0, this] [s]; None: the scenario's demand."""
    backend: str = "libsumo"
    """"libsumo" (in-process, fast) or "traci" (SUMO as a child process; can show sumo-gui)."""
    gui: bool = False
    """Show sumo-gui (needs backend="traci" and a display)."""
    ego_control: str = "policy"
    """"policy": the egos drive by the actions they are given, SUMO's safety checks off;
    "sumo": SUMO's own safe driver drives them and actions are ignored (a baseline)."""
    record_cams: bool = True
    """Keep every transmitted CAM, true and claimed, for analysis (``env.cam_log()``)."""
    adversaries: AdversaryConfig = AdversaryConfig()
    attackers: AttackerConfig = AttackerConfig()
    misbehaviour: MisbehaviourConfig = MisbehaviourConfig()
    channel: ChannelConfig = ChannelConfig()
    observation: ObservationConfig = ObservationConfig()
    reward: RewardConfig = RewardConfig()
    near_miss: NearMissConfig = NearMissConfig()

    def __post_init__(self) -> None:
        _require(isinstance(self.scenario, str) and self.scenario != "", "scenario", "must be a non-empty name or path")
        _require(1 <= self.n_egos <= 4, "n_egos", f"must be 1 to 4 (one ego per approach arm), got {self.n_egos}")
        _require(self.decision_interval_s >= 0.1 and _is_whole_steps(self.decision_interval_s), "decision_interval_s",
                 f"must be a positive multiple of the 0.1 s step, got {self.decision_interval_s}")
        _require(self.delta_v_mps > 0, "delta_v_mps", f"must be positive, got {self.delta_v_mps}")
        _require(self.max_speed_mps is None or self.max_speed_mps > 0, "max_speed_mps",
                 f"must be positive or None, got {self.max_speed_mps}")
        _require(self.max_episode_s > self.decision_interval_s, "max_episode_s",
                 f"must exceed decision_interval_s, got {self.max_episode_s}")
        _require(self.n_egos + self.attackers.count <= 4, "attackers.count",
                 f"n_egos + attackers.count must be at most 4 (one agent per arm), got {self.n_egos} + {self.attackers.count}")
        _require(self.ego_arms is None or (len(set(self.ego_arms)) == len(self.ego_arms) >= self.n_egos),
                 "ego_arms", f"must be None or at least n_egos ({self.n_egos}) distinct arms, got {self.ego_arms}")
        _require(self.warmup_s >= 0 and _is_whole_steps(self.warmup_s), "warmup_s",
                 f"must be >= 0 and a multiple of 0.1 s, got {self.warmup_s}")
        _require(self.zone_radius_m is None or self.zone_radius_m > 0, "zone_radius_m",
                 f"must be positive or None, got {self.zone_radius_m}")
        _require(isinstance(self.sigma, (int, float)) and 0.0 <= self.sigma <= 1.0, "sigma",
                 f"the adversary share |M|/|N| must be in [0, 1], got {self.sigma}")
        if self.honest_vehicles is not None:
            lo_hi = self.honest_vehicles
            _require(len(lo_hi) == 2 and 0 <= lo_hi[0] <= lo_hi[1], "honest_vehicles",
                     f"must be (lo, hi) with 0 <= lo <= hi, got {lo_hi}")
        _require(self.depart_window_s is None or self.depart_window_s >= 0, "depart_window_s",
                 f"must be >= 0 or None, got {self.depart_window_s}")
        _require(self.backend in BACKENDS, "backend", f"must be one of {BACKENDS}, got {self.backend!r}")
        _require(self.ego_control in ("policy", "sumo"), "ego_control",
                 f"must be 'policy' or 'sumo', got {self.ego_control!r}")
        _require(not self.gui or self.backend == "traci", "gui", "sumo-gui needs backend='traci'")


def _is_whole_steps(seconds: float) -> bool:
    steps = seconds / 0.1
    return math.isclose(steps, round(steps), abs_tol=1e-6)


def config_from_dict(cls: type, data: Mapping[str, Any], *, path: str = "") -> Any:
    """Build the frozen dataclass ``cls`` from ``data``, recursing into nested configs.

    Unknown keys raise :class:`ConfigError` naming the key, the closest known key and the
    known ones; lists become tuples; ints are accepted where floats are expected.
    """
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path or cls.__name__}: expected a mapping of settings, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = unknown[0]
        close = difflib.get_close_matches(key, list(fields), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(
            f"{path}{key}: unknown config key{hint} (known keys: {', '.join(fields)})"
        )
    values = {}
    for key, value in data.items():
        hint = hints[key]
        if dataclasses.is_dataclass(hint):
            values[key] = config_from_dict(hint, value, path=f"{path}{key}.")
        else:
            values[key] = _coerce(value, hint, f"{path}{key}")
    try:
        return cls(**values)
    except ValueError as exc:  # ConfigError, or a plugin's Params rejecting a value
        if path and not str(exc).startswith(path):
            raise ConfigError(f"{path}{exc}") from None
        if not isinstance(exc, ConfigError):
            raise ConfigError(str(exc)) from None
        raise


def _coerce(value: Any, hint: Any, field: str) -> Any:
    """Check ``value`` against a field's annotation; lists become tuples."""
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", ())):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(value, inner[0], field)
    if origin in (dict, Mapping, collections.abc.Mapping):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{field}: expected a mapping, got {value!r}")
        key_type, value_type = args if args else (Any, Any)
        return {_coerce(k, key_type, f"{field} key"): _coerce(v, value_type, f"{field}.{k}") for k, v in value.items()}
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{field}: expected a list, got {value!r}")
        element = args[0] if args else Any
        return tuple(_coerce(v, element, field) for v in value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{field}: expected a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{field}: expected an integer, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{field}: expected true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{field}: expected a string, got {value!r}")
        return value
    return value


def read_config_file(path: str | Path | None) -> dict:
    """A JSON config file's data ({} for None), with clear errors for a missing or broken file."""
    if path is None:
        return {}
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config: {path} is not a file")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"config: {path} is not valid JSON ({exc})") from None


def load_config_file(cls: type, path: str | Path | None, overrides: Mapping[str, Any] | None = None) -> Any:
    """``cls`` from a JSON config file (or its defaults, for None) with ``overrides``: dotted
    field -> value (e.g. ``learner.ppo.n_steps``; a None value is skipped). The caller's values
    are copied, so a later dotted key never writes into a section the caller passed."""
    data = read_config_file(path)
    for key, value in (overrides or {}).items():
        if value is None:
            continue
        *sections, field = key.split(".")
        target = data
        for section in sections:
            target = target.setdefault(section, {})
        target[field] = copy.deepcopy(value)
    return config_from_dict(cls, data)


def config_to_dict(config: Any) -> dict:
    """Plain, JSON-ready data of a config (tuples become lists)."""
    return dataclasses.asdict(config)


def _by_field(data: Mapping[str, Any], default: Any, default_json: dict, prefix: str = "") -> dict:
    """``data`` (a config as written to JSON) as {dotted field path: value}, following the fields
    of the dataclass instance ``default`` (``default_json``: it, as written to JSON): a nested
    config is followed into, any other value (a mapping such as an adversary mix included) is one
    value; a field that ``data`` lacks takes its default, and a key of ``data`` that is no field
    of the code's is kept, under its own path, so that it counts as a difference."""
    out = {}
    names = [f.name for f in dataclasses.fields(default)]
    for name in names:
        nested = getattr(default, name)
        if dataclasses.is_dataclass(nested) and isinstance(data.get(name, {}), dict):
            out.update(_by_field(data.get(name, {}), nested, default_json[name], f"{prefix}{name}."))
        else:
            out[prefix + name] = data.get(name, default_json[name])
    out.update({prefix + name: data[name] for name in data.keys() - set(names)})
    return out


def config_drift(stored: Mapping[str, Any], wanted: Any, default: Any = None,
                 resources: tuple[str, ...] = ()) -> list[tuple[str, Any, Any]]:
    """(dotted field, its value in ``stored``, its value in ``wanted``) for every field, sorted, in
    which the config ``stored`` (as read from a run's ``config.json``) differs from the config
    object ``wanted``, outside the ``resources`` prefixes (fields that say how fast, not what).
    ``default``: ``wanted``'s class at its defaults (``type(wanted)()`` unless given), whose values
    stand for the fields ``stored`` lacks (added to the code since it was written); a key of
    ``stored`` that the code no longer has counts as a difference. Resuming runs use it to refuse a
    folder made by another recipe."""
    default = type(wanted)() if default is None else default
    default_json = json.loads(json.dumps(config_to_dict(default)))
    # both sides through JSON, as config.json was written, so that tuples and lists compare equal
    before = _by_field(json.loads(json.dumps(stored)), default, default_json)
    now = _by_field(json.loads(json.dumps(config_to_dict(wanted))), default, default_json)
    return [(key, before.get(key), now.get(key)) for key in sorted(before.keys() | now.keys())
            if before.get(key) != now.get(key) and not key.startswith(resources)]
