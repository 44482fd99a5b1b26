"""Active-evident adversary (Sec. III-B): hunts an ego in the open, breaking rules to do it.

At every decision instant it looks at the egos still driving their test, keeps those whose
movement meets its own (a conflict point from the net's junction paths,
``arena.junction.NetGeometry.conflict_point``) and that have not passed that point yet, and
targets the one whose arrival there it can best match. It then sets its speed so that it reaches
the conflict point when that ego does (its distance over the ego's time to the point), up to
``speed_factor`` times the limit, ignoring right of way (speed mode 39: it still will not
rear-end the car in front, which would not serve its aim). With no target it drives at the limit.
It may show a turn signal for a turn it does not take (``fake_signal_prob``, drawn once at
spawn; the blinker is really shown, so others can see it), and its CAMs carry implausible
claims (default: a mix of the non-plausible attacks of ``adversaries.attacks``).
Its parameters tune how hard it tries to collide with an ego.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from arena.attackers import encode_action, intercept
from arena.junction import movement_edges
from arena.registry import AdversaryBehaviour

SPEED_MODE_RUTHLESS = 39  # safe speed to the leader, accel/decel limits; junction right of way ignored
SIGNAL_RIGHT, SIGNAL_LEFT = 1, 2


class ActiveEvident(AdversaryBehaviour):
    vtype = "adversary"
    default_attacks = {"random_pos_offset": 1.0, "eventual_stop": 1.0, "const_speed_offset": 1.0,
                       "data_replay": 1.0}

    @dataclasses.dataclass(frozen=True)
    class Params:
        speed_factor: float = 1.3
        """Top speed as a multiple of the limit (> 1 means it speeds)."""
        fake_signal_prob: float = 0.5
        """Chance, drawn at spawn, that it shows the blinker of a turn it does not take."""

        def __post_init__(self):
            if self.speed_factor <= 0:
                raise ValueError(f"speed_factor: must be positive, got {self.speed_factor}")
            if not 0.0 <= self.fake_signal_prob <= 1.0:
                raise ValueError(f"fake_signal_prob: must be in [0, 1], got {self.fake_signal_prob}")

    def __init__(self, spec, attack, params: Params, rng: np.random.Generator) -> None:
        super().__init__(spec.vehicle_id, attack)
        self.params = params
        self.movement = movement_edges(spec.route_id)
        self.route_id = spec.route_id
        self.fake_signal = None
        if rng.random() < params.fake_signal_prob:
            # a blinker for the other side than it turns (or for any turn, when going straight)
            self.fake_signal = SIGNAL_LEFT if rng.random() < 0.5 else SIGNAL_RIGHT
        self.target: str | None = None

    def on_insert(self, env) -> None:
        vehicle = env.sim.sumo.vehicle
        vehicle.setSpeedMode(self.vehicle_id, SPEED_MODE_RUTHLESS)
        vehicle.setSpeedFactor(self.vehicle_id, self.params.speed_factor)
        self._turn = env.scenario.turn_of(self.route_id)
        if self.fake_signal is not None:
            true_bit = {"left": SIGNAL_LEFT, "right": SIGNAL_RIGHT}.get(self._turn)
            if self.fake_signal == true_bit:
                self.fake_signal = SIGNAL_LEFT if true_bit == SIGNAL_RIGHT else SIGNAL_RIGHT

    def on_step(self, env) -> None:
        if self.fake_signal is not None:
            env.sim.sumo.vehicle.setSignals(self.vehicle_id, self.fake_signal)

    def control(self, env) -> None:
        me = env.vehicle_row(self.vehicle_id)
        if me is None:
            return
        top = env.scenario.speed_limit_mps * self.params.speed_factor
        best = intercept(env, me, self.movement, top)
        self.target, speed = (None, top) if best is None else best
        env.sim.sumo.vehicle.setSpeed(self.vehicle_id, speed)


class InterceptingAttacker:
    """The active-evident driving rule in a learned attacker's body and action space, showing
    its real blinker: with "speed_steps" actions, each decision the step (faster, keep, slower
    by ``delta_v_mps``) that brings its speed nearest the :func:`intercept` speed; with
    "arrival" actions, the arrival delay nearest 0 (the rule itself). An attacker that chooses
    its lie (``choose_attack``) keeps the one drawn for the episode, as the scripted kind's lie is
    drawn from the same mix. A scripted attacker policy
    (``act(observations)`` like an ego policy) for the attacker agents of ``env``: the league's
    ``scripted:interceptor``, a yardstick of what the learned body can do. It reads the env's
    ground truth (true positions, routes), as the scripted kind does."""

    name = "intercepting_attacker"

    def __init__(self, env) -> None:
        self.env = env

    def act(self, observations: dict) -> dict[str, int]:
        env = self.env
        attackers = env.config.attackers
        if attackers.action == "arrival":
            delays = attackers.arrival_delays_s
            nearest_zero = min(range(len(delays)), key=lambda k: abs(delays[k]))
            # blinker index 0: its own; the lie it sends now, the episode's drawn one, when it chooses
            return {agent: encode_action(attackers, nearest_zero, lie=env.attacker_lie(agent) or 0)
                    for agent in observations}
        step, top = env.config.delta_v_mps, env.attacker_top_speed_mps
        actions = {}
        for agent in observations:
            me = env.vehicle_row(agent)
            if me is None:
                actions[agent] = 1
                continue
            best = intercept(env, me, movement_edges(env.attacker_route(agent)), top)
            gap = (top if best is None else best[1]) - float(me[2])
            speed = 0 if gap > step / 2 else 2 if gap < -step / 2 else 1
            actions[agent] = encode_action(attackers, speed, lie=env.attacker_lie(agent) or 0)  # blinker 0: its own
        return actions
