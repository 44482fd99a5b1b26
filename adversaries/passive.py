"""Passive-non-evident adversary (Sec. III-B): drives like an honest car, lies plausibly.

Its rule is fixed when it spawns and never looks at an ego: the route it was given and a
constant speed plan (a speed factor drawn once, at most 1, so it never exceeds the limit).
It drives as SUMO's own safe driver (the "honest" type, SUMO's default speed mode), so it
keeps the limit and right of way and its driving gives nothing away. Its harm is in its CAMs:
an attack whose claims stay on the road, under the limit and consistent from message to
message (``plausible`` attacks only; the default is ``stale``, a smoothly growing time lag that
makes it look further back than it is, so a trusting ego thinks it has time to cross).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from arena.registry import AdversaryBehaviour


class PassiveNonEvident(AdversaryBehaviour):
    vtype = "honest"
    plausible_attacks_only = True
    default_attacks = {"stale": 1.0}

    @dataclasses.dataclass(frozen=True)
    class Params:
        min_speed_factor: float = 0.9
        """The speed plan: a constant factor of the limit drawn in [min_speed_factor, 1]."""

        def __post_init__(self):
            if not 0.0 < self.min_speed_factor <= 1.0:
                raise ValueError(f"min_speed_factor: must be in (0, 1], got {self.min_speed_factor}")

    def __init__(self, spec, attack, params: Params, rng: np.random.Generator) -> None:
        super().__init__(spec.vehicle_id, attack)
        self.speed_factor = float(rng.uniform(params.min_speed_factor, 1.0))

    def on_insert(self, env) -> None:
        env.sim.sumo.vehicle.setSpeedFactor(self.vehicle_id, self.speed_factor)
