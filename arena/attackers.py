"""Learned attackers: adversary vehicles that are agents of the env, driven by actions.

The league's active-evident players (``config.attackers``). An attacker is an RL agent with
the role "attacker" (``attacker_0 ...``). It starts with the egos, at the limit, on an arm no
ego uses, and drives a movement drawn from that arm.

* **Observation**: what a V2X participant has, the same layout as an ego's (``arena.observation``):
  its own true (v, x, y, extras), then the egos (its targets; every ego, nearest first), then
  up to ``max_vehicles`` other vehicles, nearest first, all from the CAMs it receives.
  The egos cannot tell an attacker from any other vehicle: in their observation it fills an
  ordinary vehicle slot, so an ego's observation size does not depend on attackers.
* **Action**: the ego's Discrete(3) speed action (0 faster, 1 keep, 2 slower, by
  ``delta_v_mps``), up to ``speed_factor`` times the limit, with SUMO's safety checks off
  (speed mode 38, like an ego: it may run into anything). With ``choose_signal`` the action is
  Discrete(9): ``action // 3`` picks the blinker it shows (0 its real one, 1 right, 2 left;
  SUMO signal bits, so the lie is in its CAMs and on the car), ``action % 3`` the speed.
* **CAMs**: one CAM attack per attacker and episode (``config.attackers.attacks``), implausible
  ones welcome: being detected costs it nothing.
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


def speed_and_signal(action: int, choose_signal: bool) -> tuple[int, int | None]:
    """(speed action, SUMO signal bits or None to leave them) of an attacker action."""
    if choose_signal:
        if not 0 <= action < 9:
            raise ValueError(f"attacker action {action} is not in Discrete(9)")
        return action % 3, SIGNAL_BITS[action // 3]
    if not 0 <= action < 3:
        raise ValueError(f"attacker action {action} is not in Discrete(3)")
    return action, None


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
