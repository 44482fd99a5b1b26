"""Passive-non-evident adversary (Sec. III-B): drives like an honest car, lies plausibly.

Its rule is fixed when it spawns and never looks at an ego: the route it was given and a
constant speed plan (the speed factor SUMO draws for the honest type at insertion, at most 1,
so it never exceeds the limit; or one drawn in [min_speed_factor, 1]).
It drives as SUMO's own safe driver (the "honest" type), so it keeps the limit, yields where it
must and never runs into the car ahead: its driving gives nothing away. Where it has the right of
way it insists on it, even against a vehicle that entered the junction against that right of way
(deniable: it broke no rule). Its harm is in its CAMs:
an attack whose claims stay on the road, under the limit and consistent from message to
message (``plausible`` attacks only; the default mix is ``stale``, a smoothly growing time lag
that makes it look further back than it is, and ``fake_turn_signal``, a claimed blinker for a
turn it does not take; both tell a trusting ego it has time or room to cross).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from arena.registry import AdversaryBehaviour

# SUMO's default safe driver (31: safe speed, accel and decel limits, right of way, red lights)
# plus bit 5: it does not yield to a foe that entered the junction against its right of way.
SPEED_MODE_INSISTING = 63


class PassiveNonEvident(AdversaryBehaviour):
    vtype = "honest"
    plausible_attacks_only = True
    default_attacks = {"stale": 1.0, "fake_turn_signal": 1.0}

    @dataclasses.dataclass(frozen=True)
    class Params:
        min_speed_factor: float | None = None
        """The speed plan: a constant factor of the limit drawn in [min_speed_factor, 1]; None keeps
        the factor SUMO draws for the honest type (so, lies aside, it drives exactly as the honest
        car it replaces, which is what makes paired comparisons with honest traffic sharp)."""
        insist_on_right_of_way: bool = True
        """Keep its right of way even against a vehicle that entered the junction against it
        (SUMO speed mode 63); False: give way to it like SUMO's default driver (mode 31)."""

        def __post_init__(self):
            if self.min_speed_factor is not None and not 0.0 < self.min_speed_factor <= 1.0:
                raise ValueError(f"min_speed_factor: must be in (0, 1], got {self.min_speed_factor}")

    def __init__(self, spec, attack, params: Params, rng: np.random.Generator) -> None:
        super().__init__(spec.vehicle_id, attack)
        self.speed_factor = (None if params.min_speed_factor is None
                             else float(rng.uniform(params.min_speed_factor, 1.0)))
        self.insist_on_right_of_way = params.insist_on_right_of_way

    def on_insert(self, env) -> None:
        vehicle = env.sim.sumo.vehicle
        if self.speed_factor is not None:
            vehicle.setSpeedFactor(self.vehicle_id, self.speed_factor)
        if self.insist_on_right_of_way:
            vehicle.setSpeedMode(self.vehicle_id, SPEED_MODE_INSISTING)
