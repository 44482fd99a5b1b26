"""Who drives in an episode: the egos and the non-agent vehicles, their routes and departures.

The population N = N^AC u M u O (Sec. IV-A) is drawn per episode from the env's seeded
generator, so the same seed gives the same traffic. Egos take distinct approach arms (the
paper's cooperative egos meet at the junction rather than queue behind each other) and a
uniformly drawn movement from their arm; they are inserted together once the warm-up ends.
Honest vehicles take uniformly drawn movements and departure times over the demand window;
none departs from an ego's arm within ``EGO_INSERTION_CLEARANCE_S`` of the egos' insertion,
so an ego enters an empty stretch of road at the speed limit instead of waiting to be inserted.

A test or an analysis can stage an exact episode by passing its own :class:`Population` to
``env.reset(options={"population": ...})``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from arena.scenario import Scenario

ROLES = ("ego", "honest", "adversary", "attacker")
EGO_INSERTION_CLEARANCE_S = 3.0


@dataclasses.dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of an episode.

    vehicle_id: SUMO id (for an ego, its agent name).
    role: "ego", "honest", "adversary" (scripted, drawn by sigma) or "attacker" (a learned
        attacker agent, driven by actions).
    route_id: a movement of the scenario (``FROM_TO``).
    depart_s: departure time [s] from the start of the simulation.
    depart_speed_mps: speed at insertion [m/s]; None lets SUMO pick its desired speed.
    """

    vehicle_id: str
    role: str
    route_id: str
    depart_s: float
    depart_speed_mps: float | None = None
    kind: str | None = None    # an adversary's kind (registered name)
    attack: str | None = None  # an adversary's or attacker's CAM attack (registered name), None: the truth

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"role: {self.role!r} is not one of {ROLES}")
        if self.depart_s < 0:
            raise ValueError(f"depart_s: must be >= 0, got {self.depart_s}")
        if (self.role == "adversary") != (self.kind is not None):
            raise ValueError(f"kind: an adversary needs a kind and only an adversary has one ({self.vehicle_id})")


@dataclasses.dataclass(frozen=True)
class Population:
    vehicles: tuple[VehicleSpec, ...]

    @property
    def egos(self) -> tuple[VehicleSpec, ...]:
        return tuple(v for v in self.vehicles if v.role == "ego")

    @property
    def attackers(self) -> tuple[VehicleSpec, ...]:
        return tuple(v for v in self.vehicles if v.role == "attacker")

    @property
    def agents(self) -> tuple[VehicleSpec, ...]:
        return tuple(v for v in self.vehicles if v.role in ("ego", "attacker"))

    def role_of(self) -> dict[str, str]:
        return {v.vehicle_id: v.role for v in self.vehicles}


def adversary_count(sigma: float, n_total: int, n_non_ego: int) -> int:
    """|M| for share ``sigma`` of ``n_total`` vehicles: round half up, capped at ``n_non_ego``.

    sigma = |M| / |N| with N every vehicle of the episode, egos included (Sec. IV-A), so
    |M| = sigma * |N| rounded half up (0.5 -> 1): the count whose share is nearest to sigma,
    ties towards more adversaries. Only non-ego vehicles can be adversaries, so a sigma that
    asks for more (sigma > |non-egos| / |N|) gets every non-ego vehicle."""
    if not 0.0 <= sigma <= 1.0:
        raise ValueError(f"sigma: the adversary share |M|/|N| must be in [0, 1], got {sigma}")
    return min(int(math.floor(sigma * n_total + 0.5)), n_non_ego)


def ego_ids(n_egos: int) -> list[str]:
    return [f"ego_{i}" for i in range(n_egos)]


def attacker_ids(n_attackers: int) -> list[str]:
    return [f"attacker_{i}" for i in range(n_attackers)]


def sample_population(
    scenario: Scenario,
    rng: np.random.Generator,
    *,
    n_egos: int,
    ego_depart_s: float,
    honest_range: tuple[int, int],
    depart_window_s: float,
    ego_speed_mps: float,
    ego_arm_choices: tuple[str, ...] | None = None,
    n_attackers: int = 0,
    attacker_attacks: dict[str, float] | None = None,
) -> Population:
    """Draw one episode's population (see the module docstring); the egos start on distinct arms
    drawn from ``ego_arm_choices`` (default: every arm of the scenario). ``n_attackers`` learned
    attackers start with the egos, at the limit, each on an arm no other agent uses, with a
    movement drawn from that arm and a CAM attack drawn from ``attacker_attacks`` (attack ->
    weight). With no attackers nothing more is drawn, so such episodes stay as they were."""
    choices = tuple(scenario.arms) if ego_arm_choices is None else tuple(ego_arm_choices)
    arms = list(rng.choice(len(choices), size=n_egos, replace=False))
    vehicles: list[VehicleSpec] = []
    ego_arms = set()
    for name, arm_index in zip(ego_ids(n_egos), arms):
        arm = choices[int(arm_index)]
        ego_arms.add(arm)
        options = scenario.movements_from(arm)
        movement = options[int(rng.integers(len(options)))]
        vehicles.append(VehicleSpec(name, "ego", movement.route_id, ego_depart_s, ego_speed_mps))
    if n_attackers:
        free = [a for a in scenario.arms if a not in ego_arms]
        if n_attackers > len(free):
            raise ValueError(f"attackers.count: {n_attackers} attackers need as many arms free of egos, "
                             f"scenario {scenario.name!r} leaves {len(free)}")
        names = sorted(attacker_attacks or {})
        weights = np.array([attacker_attacks[a] for a in names], dtype=float)
        for name, arm_index in zip(attacker_ids(n_attackers), rng.choice(len(free), size=n_attackers, replace=False)):
            arm = free[int(arm_index)]
            ego_arms.add(arm)  # keeps honest departures clear of its insertion too
            options = scenario.movements_from(arm)
            movement = options[int(rng.integers(len(options)))]
            attack = names[int(rng.choice(len(names), p=weights / weights.sum()))] if names else None
            vehicles.append(VehicleSpec(name, "attacker", movement.route_id, ego_depart_s, ego_speed_mps,
                                        attack=attack))
    lo, hi = honest_range
    n_honest = int(rng.integers(lo, hi + 1))
    honest = []
    for i in range(n_honest):
        movement = scenario.movements[int(rng.integers(len(scenario.movements)))]
        depart = float(rng.uniform(0.0, depart_window_s))
        for _ in range(100):  # bounded: a window inside the clearance has no admissible time
            if movement.from_arm not in ego_arms or abs(depart - ego_depart_s) >= EGO_INSERTION_CLEARANCE_S:
                break
            depart = float(rng.uniform(0.0, depart_window_s))
        honest.append((round(depart, 1), movement.route_id))
    honest.sort()
    vehicles += [VehicleSpec(f"veh_{i}", "honest", route, depart) for i, (depart, route) in enumerate(honest)]
    return Population(tuple(vehicles))


def assign_adversaries(
    population: Population,
    rng: np.random.Generator,
    *,
    sigma: float,
    mix: dict[str, float],
    attack_mixes: dict[str, dict[str, float]],
) -> Population:
    """Turn ``adversary_count`` of the non-ego vehicles into adversaries, chosen with ``rng``.

    Each adversary's kind is drawn from ``mix`` (kind -> weight) and its CAM attack from
    ``attack_mixes[kind]`` (attack -> weight; an empty mix means it tells the truth). Draws
    nothing from ``rng`` when the count is 0, so sigma = 0 leaves the honest episode as it was.
    """
    others = [i for i, v in enumerate(population.vehicles) if v.role == "honest"]
    n_adv = adversary_count(sigma, len(population.vehicles), len(others))
    if n_adv == 0:
        return population
    chosen = sorted(int(i) for i in rng.choice(others, size=n_adv, replace=False))
    kinds = sorted(mix)
    weights = np.array([mix[k] for k in kinds], dtype=float)
    vehicles = list(population.vehicles)
    for index in chosen:
        kind = kinds[int(rng.choice(len(kinds), p=weights / weights.sum()))]
        attack_mix = attack_mixes.get(kind) or {}
        attack = None
        if attack_mix:
            names = sorted(attack_mix)
            attack_weights = np.array([attack_mix[a] for a in names], dtype=float)
            attack = names[int(rng.choice(len(names), p=attack_weights / attack_weights.sum()))]
        vehicles[index] = dataclasses.replace(vehicles[index], role="adversary", kind=kind, attack=attack)
    return Population(tuple(vehicles))
