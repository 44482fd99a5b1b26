"""Learned attackers: adversary vehicles that are agents of the env, driven by actions.

The league's active-evident players (``config.attackers``). An attacker is an RL agent with
the role "attacker" (``attacker_0 ...``). It starts with the egos, at the limit, on an arm no
ego uses, and drives a movement drawn from that arm.

* **Observation**: what a V2X participant has, the same layout as an ego's (``arena.observation``):
  its own true (v, x, y, extras), then the egos (its targets; every ego, nearest first), then
  up to ``max_vehicles`` other vehicles, nearest first, all from the CAMs it receives; with
  ``choose_attack`` it ends in the lie it sends (one-hot over :func:`attack_menu`) and a flag
  that it has chosen, so its critic tells the lies apart after the first decision (without
  them the best response hit 0.113 of tune drives, with them 0.163: results/league.md L18).
  The egos cannot tell an attacker from any other vehicle: in their observation it fills an
  ordinary vehicle slot, so an ego's observation size does not depend on attackers.
* **Action** (``config.attackers.action``), up to ``speed_factor`` times the limit, with SUMO's
  safety checks off (speed mode 38, like an ego: it may run into anything):

  - "speed_steps": the ego's Discrete(3) speed action (0 faster, 1 keep, 2 slower, by
    ``delta_v_mps``);
  - "arrival": Discrete(len(arrival_delays_s)), an arrival time: action k sets the speed that
    brings it to the point where its path crosses an ego's ``arrival_delays_s[k]`` seconds after
    that ego gets there (negative: before), by :func:`intercept` (the ego it can best match,
    its distance over the time left; the limit when no driving ego's path can be met). The
    conflict point is geometry, not something to learn from positions: the speed steps need
    sub-m/s decisions that depend on it, which PPO and cloning did not find (results/league.md).

  With ``choose_signal`` the action also picks the blinker it shows (0 its real one, 1 right,
  2 left; SUMO signal bits, so the lie is in its CAMs and on the car); with ``choose_attack``
  its first action of the episode also picks the lie its CAMs carry for the rest of it
  (:func:`attack_menu`, sorted by name; the lie part of later actions is ignored: a lie such as
  eventual_stop works only if kept, and a choice made anew each step, tried on tune seeds, mixed
  lies and hit less, results/league.md L18). An action is
  ``speed + n * (blinker + b * lie)``, n the speed choices above, b the blinker choices (3, or
  1 without ``choose_signal``), each missing choice counting as 0 (:func:`decode_action`).
* **CAMs**: one CAM attack per attacker and episode, drawn from ``config.attackers.attacks``
  (implausible ones welcome: being detected costs it nothing); with ``choose_attack``, every lie
  of the menu runs on each of its true CAMs from the start (:class:`AttackChoice`, so a lie that
  looks back has its history) and the one its first action chose is sent (the drawn one before
  it). Its final info's ``attack`` is the lie it sent.
* **Reward** per decision step: ``hit_reward`` for a collision with an ego (SUMO's collision
  report, the ground truth), ``other_collision_reward`` for a collision with anything else,
  otherwise ``step_reward`` plus ``approach_reward_per_m`` times the metres by which the true
  distance to the nearest driving ego shrank (potential-based shaping, counted only while that
  nearest ego stays the same one).
* **Done**: a collision (terminated), no ego left driving or leaving the zone after entering it
  (terminated, "missed"), the episode's time limit (truncated, "timeout"). Its final info has
  ``outcome`` ("hit_ego", "collision", "missed", "timeout"), ``target`` (the ego it hit) and
  ``min_distance_m`` (its closest approach to an ego, front to front).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from arena import registry
from arena.junction import movement_edges

MIN_APPROACH_SPEED_MPS = 2.0  # an interceptor creeps rather than stops while it waits for its target
SIGNAL_BITS = (-1, 1, 2)  # blinker choice -> SUMO signals (-1: give the car back its own signals)


@dataclasses.dataclass
class AttackerTrack:
    """What the env knows of one attacker (ground truth)."""

    agent: str
    route_id: str
    attack: str | None
    inserted_at_s: float | None = None
    entered_zone: bool = False
    outcome: str | None = None
    finished_at_s: float | None = None
    partner: str | None = None
    last_row: np.ndarray | None = None
    nearest: tuple[str, float] | None = None  # (ego, distance [m]) at the last decision
    min_distance: float = math.inf

    @property
    def active(self) -> bool:
        return self.inserted_at_s is not None and self.outcome is None


def speed_choices(config) -> int:
    """How many speed choices an attacker of ``config`` (an AttackerConfig) has."""
    return len(config.arrival_delays_s) if config.action == "arrival" else 3


def attack_mix(config) -> dict[str, float]:
    """CAM attack -> weight of an attacker of ``config``: its ``attacks``, or the active-evident
    kind's defaults when empty."""
    return dict(config.attacks) or dict(registry.default_attacks("active_evident"))


def attack_menu(config) -> tuple[str, ...]:
    """The lies an attacker of ``config`` chooses among: with ``choose_attack``, the attacks of its
    mix with weight > 0, sorted by name; () without the choice."""
    if not config.choose_attack:
        return ()
    return tuple(sorted(name for name, weight in attack_mix(config).items() if weight > 0))


def _sizes(config) -> tuple[int, int, int]:
    return speed_choices(config), len(SIGNAL_BITS) if config.choose_signal else 1, max(len(attack_menu(config)), 1)


def action_count(config) -> int:
    """The size of an attacker's Discrete action space (see the module docstring)."""
    n, blinkers, lies = _sizes(config)
    return n * blinkers * lies


@dataclasses.dataclass(frozen=True)
class AttackerAction:
    """One decoded attacker action."""

    speed: int
    """The speed choice (an index into ``arrival_delays_s``, or faster / keep / slower)."""
    signals: int | None
    """SUMO signal bits to show, or None to leave them (no ``choose_signal``)."""
    lie: int | None
    """Index into :func:`attack_menu`, or None (no ``choose_attack``)."""


def decode_action(action: int, config) -> AttackerAction:
    """The choices of attacker action ``action`` (see the module docstring)."""
    n, blinkers, lies = _sizes(config)
    if not 0 <= action < n * blinkers * lies:
        raise ValueError(f"attacker action {action} is not in Discrete({n * blinkers * lies})")
    blinker, lie = (action // n) % blinkers, action // (n * blinkers)
    return AttackerAction(action % n, SIGNAL_BITS[blinker] if config.choose_signal else None,
                          lie if config.choose_attack else None)


def encode_action(config, speed: int, blinker: int = 0, lie: int = 0) -> int:
    """The attacker action of these choices (the inverse of :func:`decode_action`; ``blinker``
    indexes SIGNAL_BITS)."""
    n, blinkers, _ = _sizes(config)
    return speed + n * (blinker + blinkers * lie)


class AttackChoice:
    """The CAM hook of an attacker that chooses its lie (``choose_attack``): one attack per lie of
    its menu, each fed every true CAM (a lie that looks back, such as a replay, has its history
    whichever is chosen), and the claim of ``chosen`` sent: the episode's drawn lie until the
    attacker's first action picks one, which then stays."""

    def __init__(self, attacks: list, chosen: int = 0) -> None:
        self.attacks = attacks
        self.chosen = chosen
        self.locked = False

    def choose(self, lie: int) -> bool:
        """Send lie ``lie`` from now on if no lie was chosen yet; True if it was taken."""
        if self.locked:
            return False
        self.chosen, self.locked = lie, True
        return True

    def bind(self, centre_xy, stop_line_distance) -> None:
        for attack in self.attacks:
            if hasattr(attack, "bind"):
                attack.bind(centre_xy, stop_line_distance)

    def __call__(self, cam: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        claims = [attack(cam.copy(), rng) for attack in self.attacks]
        return claims[self.chosen]


def intercept(env, me: np.ndarray, movement, top_speed_mps: float,
              delay_s: float = 0.0) -> tuple[str, float] | None:
    """(target ego, speed [m/s]) for a vehicle at true state ``me`` on ``movement`` to reach a
    conflict point ``delay_s`` [s] after an ego does (negative: before it): among the driving
    egos (``env.active_egos()``) whose movement meets its own ahead of both, the one whose
    arrival it can best match, and the speed that matches it (its distance to the point over
    the ego's time to it plus ``delay_s``, within [MIN_APPROACH_SPEED_MPS, ``top_speed_mps``]).
    None when no ego's path can be met. The rule of the scripted active-evident kind
    (``adversaries.active``, ``delay_s`` 0) and of the "arrival" action space."""
    best = None
    for agent, route_id, ego in env.active_egos():
        if ego is None:
            continue
        point = env.geometry.conflict_point(movement, movement_edges(route_id))
        if point is None or not _ahead(me, point) or not _ahead(ego, point):
            continue
        my_time = math.hypot(point[0] - ego[0], point[1] - ego[1]) / max(ego[2], 0.1) + delay_s
        my_distance = math.hypot(point[0] - me[0], point[1] - me[1])
        speed = my_distance / max(my_time, 1e-3)
        mismatch = abs(speed - min(max(speed, MIN_APPROACH_SPEED_MPS), top_speed_mps))
        if best is None or mismatch < best[0]:
            best = (mismatch, agent, speed)
    if best is None:
        return None
    return best[1], min(max(best[2], MIN_APPROACH_SPEED_MPS), top_speed_mps)


def _ahead(row: np.ndarray, point: tuple[float, float]) -> bool:
    """True if ``point`` lies ahead of a vehicle's front along its heading."""
    rad = math.radians(row[3])
    return (point[0] - row[0]) * math.sin(rad) + (point[1] - row[1]) * math.cos(rad) > 0.0


def nearest_ego(row: np.ndarray, egos: list[tuple[str, np.ndarray]]) -> tuple[str, float] | None:
    """(id, true front-to-front distance [m]) of the nearest driving ego, or None."""
    best = None
    for agent, ego_row in egos:
        d = math.hypot(ego_row[0] - row[0], ego_row[1] - row[1])
        if best is None or d < best[1]:
            best = (agent, d)
    return best


def step_reward(track: AttackerTrack, nearest: tuple[str, float] | None, config) -> float:
    """The attacker's reward for the step that just ended (see the module docstring)."""
    if track.outcome == "hit_ego":
        return config.hit_reward
    if track.outcome == "collision":
        return config.other_collision_reward
    reward = config.step_reward
    if nearest is not None and track.nearest is not None and nearest[0] == track.nearest[0]:
        reward += config.approach_reward_per_m * (track.nearest[1] - nearest[1])
    return reward


def final_info(track: AttackerTrack) -> dict:
    return {"role": "attacker", "outcome": track.outcome, "target": track.partner if track.outcome == "hit_ego" else None,
            "collision_partner": track.partner, "min_distance_m": track.min_distance, "route": track.route_id,
            "attack": track.attack, "end_time_s": track.finished_at_s}
