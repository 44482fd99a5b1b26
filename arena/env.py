"""The unsignalized intersection as a PettingZoo ``ParallelEnv``.

Design (PettingZoo's pattern: a plain simulation behind a thin env):

* :class:`~arena.sumo.SumoSimulation` owns SUMO; every SUMO call goes through ``self.sim.sumo``.
* One env step holds each agent's action for ``decision_interval_s`` (several 0.1 s SUMO
  steps). Every SUMO step is inspected (:meth:`IntersectionEnv._advance`): collisions from
  ``simulation.getCollisions()``, zone exits, ground-truth gap and TTC, and the CAM channel, so
  nothing that happens between two decisions is missed.
* Agents are ``ego_0 ... ego_{K-1}`` (role "ego") and, with ``config.attackers.count``, learned
  attackers ``attacker_0 ...`` (role "attacker", ``arena.attackers``): adversary vehicles driven
  by actions, whose observation, reward and outcome are their own. ``env.roles`` names each
  agent's role; the egos cannot tell an attacker from another vehicle.
* sigma turns non-agent vehicles into adversaries (``arena.population.assign_adversaries``);
  their behaviour and CAM attacks come by name from ``arena.registry`` (installed packages
  declare them), are driven on entering the road and at every decision instant, and lie through
  the channel's per-sender hook. Optional misbehaviour checks run on every claim
  (``config.misbehaviour``).
* Egos drive with SUMO's safety checks off (speed mode 38: acceleration and deceleration
  limits kept, safe speed and right of way ignored) so that a policy can crash; honest
  vehicles are SUMO's own driver and respect right of way.
* Outcomes come from SUMO's ground truth: a collision is what SUMO reports; success is leaving
  the zone after entering it; the near-miss score uses footprint gaps and TTC from true
  positions (``arena.scoring``). Observations come only from received CAMs.

Actions (the paper's order): 0 = speed up by ``delta_v_mps``, 1 = keep, 2 = slow down by
``delta_v_mps``; the new target speed is clipped to [0, max speed] and SUMO reaches it within
the ego's acceleration limits.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from arena.cam import CAM_FIELDS, CamChannel
from arena import registry
from arena.attackers import AttackChoice, AttackerTrack, action_count, attack_menu, attack_mix, decode_action
from arena.attackers import final_info as attacker_final_info, intercept, nearest_ego
from arena.attackers import step_reward as attacker_step_reward
from arena.config import AdversaryConfig, ConfigError, EnvConfig
from arena.geometry import PairMinima, PathHistory
from arena.junction import movement_edges, net_geometry
from arena.observation import ObservationLayout
from arena.population import Population, assign_adversaries, attacker_ids, ego_ids, sample_population
from arena.scenario import load_scenario
from arena.scoring import drive_test_score
from arena.sumo import STEP_LENGTH_S, SumoSimulation, VehicleStates

EGO_SPEED_MODE = 0b100110  # bits 1, 2: respect accel/decel limits; bit 5: ignore right of way in the junction
SUMO_DEFAULT_SPEED_MODE = 31
ACTION_SPEED_SIGN = (1.0, 0.0, -1.0)  # action 0 = v+, 1 = keep, 2 = v-
MAX_INSERTION_WAIT_S = 10.0
GAP_EXACT_BELOW_M = 5.0  # footprint gaps are exact below this; above it, a bounding-circle lower bound


@dataclasses.dataclass
class EgoTrack:
    """What the env knows of one ego's drive test (ground truth)."""

    agent: str
    route_id: str
    inserted_at_s: float | None = None
    entered_zone: bool = False
    outcome: str | None = None
    finished_at_s: float | None = None
    partner: str | None = None
    partner_kind: str | None = None
    last_row: np.ndarray | None = None  # last true (x, y, speed, heading, accel, signals)
    index: int = 0  # its row in the env's PairMinima (minimum TTC and gap against each vehicle)
    step_closeness: float = 0.0  # largest closeness c to any vehicle since the last decision
    near_missed: bool = False  # some closeness above 0 so far: the drive test is a near miss at best

    @property
    def active(self) -> bool:
        return self.inserted_at_s is not None and self.outcome is None


def _all_finished(tracks) -> bool:
    """Whether every track (all inserted) has an outcome; a plain loop, run every 0.1 s step (a
    generator expression costs ten times as much)."""
    for track in tracks:
        if track.outcome is None:
            return False
    return True


class IntersectionEnv(ParallelEnv):
    """See the module docstring. Build it with :func:`arena.parallel_env`."""

    metadata = {"name": "arena_intersection_v0", "render_modes": ["rgb_array"], "render_fps": 10,
                "is_parallelizable": True}

    def __init__(self, config: EnvConfig = EnvConfig(), render_mode: str | None = None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode: {render_mode!r} is not one of {self.metadata['render_modes']} or None")
        self.config = config
        self.render_mode = render_mode
        self.scenario = load_scenario(config.scenario)
        lo, hi = config.honest_vehicles or self.scenario.demand.vehicles_per_episode
        self.honest_range = (lo, hi)
        if config.ego_arms is not None and not set(config.ego_arms) <= set(self.scenario.arms):
            raise ConfigError(f"ego_arms: {sorted(set(config.ego_arms) - set(self.scenario.arms))} are not arms of "
                              f"scenario {self.scenario.name!r} (its arms: {list(self.scenario.arms)})")
        self.depart_window_s = (self.scenario.demand.depart_window_s if config.depart_window_s is None
                                else config.depart_window_s)
        if "suspicion" in config.observation.extra_fields and config.misbehaviour.defence != "suspicion":
            raise ConfigError('observation.extra_fields: "suspicion" needs misbehaviour.defence="suspicion"')
        if config.sigma > 0.0 or config.adversaries != AdversaryConfig():
            registry.validate(config.adversaries)
        self._attack_mixes = {kind: dict(registry.attack_mix(config.adversaries, kind))
                              for kind in config.adversaries.mix} if config.sigma > 0.0 else {}
        self.zone_radius_m = config.zone_radius_m or self.scenario.zone_radius_m
        if self.zone_radius_m >= self.scenario.approach_length_m - 5.0:
            raise ConfigError(
                f"zone_radius_m: {self.zone_radius_m} m leaves no approach outside the zone on scenario "
                f"{self.scenario.name!r} (approaches are {self.scenario.approach_length_m} m); egos start outside it"
            )
        self.max_speed_mps = config.max_speed_mps or self.scenario.speed_limit_mps
        self.policy_drives = config.ego_control == "policy"
        self.steps_per_action = int(round(config.decision_interval_s / STEP_LENGTH_S))
        self.max_episode_steps = int(round(config.max_episode_s / STEP_LENGTH_S))

        n_attackers = config.attackers.count
        free_arms = len(self.scenario.arms) - config.n_egos
        if n_attackers > free_arms:
            raise ConfigError(f"attackers.count: {n_attackers} attackers need arms free of egos; scenario "
                              f"{self.scenario.name!r} has {len(self.scenario.arms)} arms and {config.n_egos} egos")
        self._attacker_attacks = {}
        if n_attackers:
            self._attacker_attacks = attack_mix(config.attackers)
            unknown = sorted(set(self._attacker_attacks) - set(registry.attack_names()))
            if unknown:
                raise ConfigError(f"attackers.attacks: unknown CAM attack {unknown[0]!r}; known: {registry.attack_names()}")
        self._attack_menu = attack_menu(config.attackers)
        self.roles = {**{a: "ego" for a in ego_ids(config.n_egos)}, **{a: "attacker" for a in attacker_ids(n_attackers)}}
        self.possible_agents = list(self.roles)
        self.agents: list[str] = []
        scales = dict(speed_scale_mps=self.scenario.speed_limit_mps,
                      position_scale_m=config.observation.position_scale_m or self.scenario.approach_length_m,
                      centre_xy=self.scenario.centre_xy)
        self.layout = ObservationLayout(config.observation, n_egos=config.n_egos, **scales)
        # an attacker sees every ego in the agent slots (n_egos + 1 makes n_egos "other" slots)
        attacker_observation = dataclasses.replace(config.observation, max_other_egos=config.n_egos)
        self.layouts = {"ego": self.layout,
                        "attacker": ObservationLayout(attacker_observation, n_egos=config.n_egos + 1, **scales)}
        self.attacker_top_speed_mps = self.scenario.speed_limit_mps * config.attackers.speed_factor
        # an attacker that chooses its lie also observes it (one-hot over the menu) and whether it
        # has chosen yet, so its critic can tell the lies apart after the first decision
        self._lie_fields = len(self._attack_menu) + 1 if self._attack_menu else 0
        self.observation_spaces = {
            a: gymnasium.spaces.Box(-np.inf, np.inf, (self.layouts[self.roles[a]].size
                                                      + (self._lie_fields if self.roles[a] == "attacker" else 0),),
                                    np.float32)
            for a in self.possible_agents
        }
        attacker_actions = action_count(config.attackers)
        self.action_spaces = {a: gymnasium.spaces.Discrete(3 if self.roles[a] == "ego" else attacker_actions)
                              for a in self.possible_agents}

        self.sim = SumoSimulation(self.scenario.net_file, [self.scenario.route_file],
                                  backend=config.backend, gui=config.gui)
        self.channel = CamChannel(config.channel, STEP_LENGTH_S, record=config.record_cams)
        # looked up once, not every 0.1 s step (a frozen config cannot change under it)
        self._reward_reads_closeness = config.reward.near_miss != 0.0 or config.reward.near_miss_event != 0.0
        self.np_random: np.random.Generator | None = None
        self.population: Population | None = None
        self._renderer = None
        self._step_listeners: list = []

    # -- PettingZoo API --------------------------------------------------------------------------
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a fresh SUMO run and population.

        ``seed`` reseeds the env's generator (which draws SUMO's ``--seed``, the population and
        channel losses); without it the generator continues. ``options["population"]`` stages
        an exact :class:`~arena.population.Population` instead of drawing one.
        """
        if seed is not None or self.np_random is None:
            self.np_random = np.random.default_rng(seed)
        rng = self.np_random
        options = dict(options or {})
        unknown = set(options) - {"population"}
        if unknown:  # PettingZoo's API test passes arbitrary options: warn rather than refuse
            gymnasium.logger.warn(f"reset options: ignoring unknown key(s) {sorted(unknown)}; known: ['population']")
        sumo_seed = int(rng.integers(0, 2**31 - 1))
        population = options.get("population")
        if population is None:
            population = sample_population(
                self.scenario, rng, n_egos=self.config.n_egos, ego_depart_s=self.config.warmup_s,
                honest_range=self.honest_range, depart_window_s=self.depart_window_s,
                ego_speed_mps=self.max_speed_mps, ego_arm_choices=self.config.ego_arms,
                n_attackers=self.config.attackers.count, attacker_attacks=self._attacker_attacks,
            )
            population = assign_adversaries(population, rng, sigma=self.config.sigma,
                                            mix=dict(self.config.adversaries.mix), attack_mixes=self._attack_mixes)
        if sorted(v.vehicle_id for v in population.agents) != sorted(self.possible_agents):
            raise ConfigError(f"population: its egos and attackers must be exactly {self.possible_agents}")
        self.population = population
        self.sumo_seed = sumo_seed
        self.sim.restart(sumo_seed)
        self._role_of = population.role_of()
        self._adversaries = self._make_adversaries(population, rng)
        self._slot_of = {v.vehicle_id: i for i, v in enumerate(population.vehicles)}
        self._length_of_slot, self._width_of_slot = self._add_vehicles(population)
        geometry = self.geometry
        self._states = VehicleStates(self.sim.sumo, len(population.vehicles))
        movements = [movement_edges(v.route_id) for v in population.vehicles]
        self._paths = PathHistory(len(population.vehicles), [geometry.route_paths(*m) for m in movements],
                                  [geometry.route_arcs(*m) for m in movements])
        self.channel.reset(rng, [v.vehicle_id for v in population.vehicles])
        for vehicle_id, behaviour in self._adversaries.items():
            self._install_attack(vehicle_id, behaviour.attack)
        params = self.config.adversaries.attack_params
        menu = self._attack_menu
        for spec in population.attackers:
            if menu:  # every lie of its menu runs; its first action chooses the one sent, the drawn one until then
                attacks = [registry.make_attack(name, params.get(name, {}),
                                                np.random.default_rng(int(rng.integers(0, 2**63 - 1))))
                           for name in menu]
                drawn = menu.index(spec.attack) if spec.attack in menu else 0
                self._install_attack(spec.vehicle_id, AttackChoice(attacks, drawn))
            elif spec.attack is not None:
                own_rng = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
                self._install_attack(spec.vehicle_id,
                                     registry.make_attack(spec.attack, params.get(spec.attack, {}), own_rng))
        defence = self.config.misbehaviour.defence
        if defence != "off":
            from arena.misbehaviour import MisbehaviourDetector

            self.channel.use_detector(
                MisbehaviourDetector(self.config.misbehaviour, self.geometry, self.scenario.speed_limit_mps,
                                     len(population.vehicles)),
                drop_flagged=defence == "drop")
        self._adversaries_waiting = set(self._adversaries)
        # the agent slots of an observation hold egos only (an attacker passes for a vehicle)
        self._is_agent_slot = np.array([v.role == "ego" for v in population.vehicles])
        self._no_suspicion = np.zeros(len(population.vehicles))
        for agent in self.possible_agents:  # an agent hears CAMs from the step it is on the road
            self.channel.add_receiver(agent)
        self._tracks = {v.vehicle_id: EgoTrack(v.vehicle_id, v.route_id, index=k)
                        for k, v in enumerate(population.egos)}
        near_miss = self.config.near_miss
        self._minima = PairMinima(len(self._tracks), len(population.vehicles), horizon_s=near_miss.ttc_horizon_s,
                                  resolution_s=STEP_LENGTH_S, exact_below_m=GAP_EXACT_BELOW_M,
                                  ttc_threshold_s=near_miss.ttc_threshold_s,
                                  gap_threshold_m=near_miss.gap_threshold_m, step_s=STEP_LENGTH_S)
        self._closeness_key = None  # the (ego index, state row) pairs that _closeness_rows holds
        self._attackers = {v.vehicle_id: AttackerTrack(v.vehicle_id, v.route_id, v.attack)
                           for v in population.attackers}
        self._collisions: list[dict] = []
        self._seen_pairs: set[frozenset] = set()
        self._step_index = 0
        self._time_s = 0.0
        self._ids: tuple[str, ...] = ()
        self._state = np.zeros((0, 6))
        self._frames: dict[str, list[np.ndarray]] = {}
        self._slots = np.zeros(0, dtype=np.int64)
        self._ego_rows: list[tuple[EgoTrack, int]] = []
        self._previous: tuple = ((), np.zeros((0, 6)))

        ego_depart = max(v.depart_s for v in population.agents)
        deadline = int(round((ego_depart + MAX_INSERTION_WAIT_S) / STEP_LENGTH_S))
        agent_tracks = {**self._tracks, **self._attackers}
        while any(t.inserted_at_s is None for t in agent_tracks.values()):
            if self._step_index >= deadline:
                missing = [a for a, t in agent_tracks.items() if t.inserted_at_s is None]
                self.sim.close()
                raise RuntimeError(f"SUMO could not insert {missing} within {MAX_INSERTION_WAIT_S} s of departure")
            self._advance()
        self._start_step = self._step_index
        self.agents = list(self.possible_agents)
        driving = [(t.agent, t.last_row) for t in self._tracks.values() if t.active]
        for track in self._attackers.values():  # where its approach shaping starts from
            track.nearest = nearest_ego(track.last_row, driving)
        observations = {a: self._observe(a, new_episode=True) for a in self.agents}
        return observations, {a: {"role": self.roles[a]} for a in self.agents}

    def step(self, actions: dict[str, int]):
        sumo = self.sim.sumo
        for agent in self.agents:
            if agent in self._attackers:
                self._attacker_acts(agent, int(actions[agent]))
                continue
            track = self._tracks[agent]
            if not track.active:
                continue
            action = int(actions[agent])
            if action not in (0, 1, 2):
                raise ValueError(f"action for {agent}: {action} is not in Discrete(3)")
            if not self.policy_drives:
                continue  # SUMO's own driver has the wheel
            speed = float(track.last_row[2])
            target = min(max(speed + ACTION_SPEED_SIGN[action] * self.config.delta_v_mps, 0.0), self.max_speed_mps)
            sumo.vehicle.setSpeed(agent, target)
        for track in self._tracks.values():
            track.step_closeness = 0.0
        acting = [self._track(a) for a in self.agents]  # all on the road: reset waited for every agent
        for _ in range(self.steps_per_action):
            self._advance()
            if _all_finished(acting):
                break
        truncate = self._step_index - self._start_step >= self.max_episode_steps
        now = self._now()
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        reward_cfg = self.config.reward
        egos_driving = any(t.active for t in self._tracks.values())
        for agent in self.agents:
            if agent in self._attackers:
                self._attacker_result(agent, truncate, egos_driving, now, observations, rewards, terminations,
                                      truncations, infos)
                continue
            track = self._tracks[agent]
            if track.outcome is None and truncate:
                track.outcome, track.finished_at_s = "timeout", now
            observations[agent] = self._observe(agent)
            done = track.outcome is not None
            if track.outcome == "collision":
                rewards[agent] = reward_cfg.collision
            elif track.outcome == "crossed":
                rewards[agent] = reward_cfg.success
            else:
                rewards[agent] = reward_cfg.step
            if reward_cfg.near_miss:
                rewards[agent] += reward_cfg.near_miss * track.step_closeness
            if reward_cfg.near_miss_event and track.step_closeness > 0.0 and not track.near_missed:
                track.near_missed = True
                rewards[agent] += reward_cfg.near_miss_event
            terminations[agent] = done and track.outcome != "timeout"
            truncations[agent] = track.outcome == "timeout"
            infos[agent] = self._final_info(track) if done else {"role": self.roles[agent]}
        for agent in [a for a in self.agents if terminations[a] or truncations[a]]:
            self._retire(agent)
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without render_mode='rgb_array'")
            return None
        from arena.render import TopDownRenderer

        if self._renderer is None:
            self._renderer = TopDownRenderer(self.scenario, self.zone_radius_m)
        return self._renderer.draw(self)

    def close(self) -> None:
        self.sim.close()
        self.agents = []

    # -- what analyses read -----------------------------------------------------------------------
    def cam_log(self) -> dict[str, np.ndarray]:
        """Every CAM transmitted this episode, true and claimed (see :meth:`CamChannel.log`)."""
        return self.channel.log()

    def collisions(self) -> list[dict]:
        """Every collision SUMO reported this episode, once per pair."""
        return list(self._collisions)

    def vehicle_states(self) -> tuple[tuple[str, ...], np.ndarray]:
        """Ids and true (x, y, speed, heading, accel, signals) of the vehicles now in SUMO."""
        return self._ids, self._state

    def add_step_listener(self, listener) -> None:
        """Call ``listener(env)`` after every SUMO step (0.1 s), e.g. to record trajectories."""
        self._step_listeners.append(listener)

    def closeness_now(self) -> dict[tuple[str, str], tuple[float, float]]:
        """Ground-truth (gap [m], TTC [s]) of every ego in SUMO against every vehicle, now."""
        ids, state = self._ids, self._state
        rows = np.array([i for i, v in enumerate(ids) if v in self._tracks], dtype=np.int64)
        if len(rows) == 0 or len(ids) < 2:
            return {}
        gap, ttc, _ = self._paths.closeness(self._slots, state, self._lengths, self._widths, rows,
                                            self.config.near_miss.ttc_horizon_s, STEP_LENGTH_S, GAP_EXACT_BELOW_M)
        return {(ids[r], ids[o]): (float(gap[e, o]), float(ttc[e, o]))
                for e, r in enumerate(rows) for o in range(len(ids)) if o != r}

    def vehicle_row(self, vehicle_id: str) -> np.ndarray | None:
        """True (x, y, speed, heading, accel, signals) of a vehicle now, or None if it is not on the road."""
        try:
            return self._state[self._ids.index(vehicle_id)]
        except ValueError:
            return None

    def active_egos(self) -> list[tuple[str, str, np.ndarray]]:
        """(agent, route id, true state row) of every ego still driving its test."""
        return [(agent, track.route_id, track.last_row) for agent, track in self._tracks.items() if track.active]

    def attacker_lie(self, agent: str) -> int | None:
        """The index in ``arena.attackers.attack_menu`` of the lie learned attacker ``agent`` sends
        now (the episode's drawn one until its first action chooses), or None when it does not choose."""
        hook = self.channel.hook(agent)
        return hook.chosen if isinstance(hook, AttackChoice) else None

    def attacker_route(self, agent: str) -> str:
        """The route id a learned attacker agent drives."""
        return self._attackers[agent].route_id

    @property
    def geometry(self):
        """The scenario's net geometry (lanes, movement paths, conflict points)."""
        return net_geometry(str(self.scenario.net_file))

    def role_of(self, vehicle_id: str) -> str:
        return self._role_of.get(vehicle_id, "honest")

    # -- internals -----------------------------------------------------------------------------------
    def _now(self) -> float:
        """Simulation time [s] (set once per SUMO step by _advance)."""
        return self._time_s

    def _install_attack(self, vehicle_id: str, attack) -> None:
        """Make ``attack`` the hook of ``vehicle_id``'s CAMs; an attack that needs the junction
        (``registry.CamAttack.bind``) is bound to it first, whoever sends through it."""
        if attack is not None and hasattr(attack, "bind"):
            attack.bind(self.scenario.centre_xy, self.geometry.stop_line_distance(self.scenario.centre_xy))
        self.channel.set_hook(vehicle_id, attack)

    def _make_adversaries(self, population: Population, rng: np.random.Generator) -> dict:
        """One behaviour per adversary, each with its own generator drawn from the env's."""
        params = self.config.adversaries
        behaviours = {}
        for spec in population.vehicles:
            if spec.role != "adversary":
                continue
            own_rng = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
            attack = (registry.make_attack(spec.attack, params.attack_params.get(spec.attack, {}), own_rng)
                      if spec.attack else None)
            behaviours[spec.vehicle_id] = registry.make_adversary(
                spec.kind, spec, attack, params.kind_params.get(spec.kind, {}), own_rng)
        return behaviours

    def _add_vehicles(self, population: Population) -> tuple[np.ndarray, np.ndarray]:
        """Add every vehicle to SUMO; returns their lengths and widths [m] in population order."""
        sumo = self.sim.sumo
        sizes = {}
        lengths, widths = [], []
        for spec in population.vehicles:
            if spec.role == "adversary":
                vtype = self._adversaries[spec.vehicle_id].vtype
            elif spec.role == "attacker":
                vtype = "adversary"
            else:
                vtype = "ego" if spec.role == "ego" else "honest"
            if vtype not in sizes:
                sizes[vtype] = (sumo.vehicletype.getLength(vtype), sumo.vehicletype.getWidth(vtype))
            speed = "desired" if spec.depart_speed_mps is None else f"{spec.depart_speed_mps:.2f}"
            sumo.vehicle.add(spec.vehicle_id, spec.route_id, typeID=vtype, depart=f"{spec.depart_s:.1f}",
                             departLane="best", departSpeed=speed)
            lengths.append(sizes[vtype][0])
            widths.append(sizes[vtype][1])
        return np.array(lengths), np.array(widths)

    def _advance(self) -> None:
        """One SUMO step, and everything that must be seen in it."""
        sumo = self.sim.sumo
        self.sim.step(0.0)
        self._step_index += 1
        self._time_s = now = round(self._step_index * STEP_LENGTH_S, 6)
        ids = self._states.ids()
        # A collision removes both parties, so the step before is the only place left to
        # find where the crash happened (see _on_collisions).
        self._previous = (self._ids, self._state)
        if ids != self._ids:  # the vehicle set changed
            self._slots = np.array([self._slot_of[v] for v in ids], dtype=np.int64)
            self._lengths, self._widths = self._length_of_slot[self._slots], self._width_of_slot[self._slots]
            self._ego_rows = [(track, ids.index(agent)) for agent, track in self._tracks.items() if agent in ids]
        else:  # the same ids: keep the tuple already held, so the channel's own checks compare it by identity
            ids = self._ids
        state = self._states.read(ids, self._slots)
        self._ids, self._state = ids, state
        collisions = sumo.simulation.getCollisions()
        if collisions:
            self._on_collisions(collisions, now)
        self.channel.step(self._step_index, now, ids, self._slots, state)
        active_rows = self._watch_egos(ids, state, now)
        if active_rows and len(ids) > 1:
            self._update_closeness(active_rows, state)  # the paths first, in the same compiled call
        else:
            self._paths.update(self._slots, state, STEP_LENGTH_S)
        if self._attackers:
            self._watch_attackers(ids, state, now)
        if self._adversaries:
            self._drive_adversaries(ids)
        for listener in self._step_listeners:
            listener(self)

    def _on_collisions(self, collisions, now: float) -> None:
        for c in collisions:
            pair = frozenset((c.collider, c.victim))
            if pair in self._seen_pairs:  # SUMO may report a pair on consecutive steps
                continue
            self._seen_pairs.add(pair)
            where = self._position_before(c.collider) or self._position_before(c.victim) or (math.nan, math.nan)
            self._collisions.append({"time_s": now, "collider": c.collider, "victim": c.victim,
                                     "x": where[0], "y": where[1],
                                     "collider_role": self.role_of(c.collider),
                                     "victim_role": self.role_of(c.victim),
                                     "type": c.type, "lane": c.lane, "lane_pos_m": c.pos})
            for me, other in ((c.collider, c.victim), (c.victim, c.collider)):
                track = self._tracks.get(me)
                if track is not None and track.active:
                    track.outcome, track.finished_at_s = "collision", now
                    track.partner, track.partner_kind = other, self.role_of(other)
                attacker = self._attackers.get(me)
                if attacker is not None and attacker.active:
                    attacker.outcome = "hit_ego" if self.role_of(other) == "ego" else "collision"
                    attacker.finished_at_s, attacker.partner = now, other

    def _drive_adversaries(self, ids) -> None:
        """Adversaries act on entering the road and at every decision instant."""
        if self._adversaries_waiting:
            for vehicle_id in sorted(v for v in self._adversaries_waiting if v in ids):
                self._adversaries_waiting.discard(vehicle_id)
                self._adversaries[vehicle_id].on_insert(self)
        decision_instant = self._step_index % self.steps_per_action == 0
        for vehicle_id, behaviour in self._adversaries.items():
            if vehicle_id in ids:
                if behaviour.acts_every_step:
                    behaviour.on_step(self)
                if decision_instant:
                    behaviour.control(self)

    def _position_before(self, vehicle_id: str) -> tuple[float, float] | None:
        """Where a vehicle's front was one SUMO step ago [m], if it was on the road."""
        ids, state = self._previous
        if vehicle_id not in ids:
            return None
        row = ids.index(vehicle_id)
        return float(state[row, 0]), float(state[row, 1])

    def _watch_egos(self, ids, state: np.ndarray, now: float) -> list[tuple[EgoTrack, int]]:
        """Insertion, zone entry and exit of every ego on the road this step; returns the
        (track, state row) of each still driving its test."""
        sumo = self.sim.sumo
        cx, cy = self.scenario.centre_xy
        active_rows = []
        for track, row in self._ego_rows:
            track.last_row = row_state = state[row]
            if track.inserted_at_s is None:
                track.inserted_at_s = now
                if self.policy_drives:
                    sumo.vehicle.setSpeedMode(track.agent, EGO_SPEED_MODE)
                    sumo.vehicle.setSpeed(track.agent, float(row_state[2]))
            if track.outcome is not None:
                continue
            if math.hypot(row_state[0] - cx, row_state[1] - cy) < self.zone_radius_m:
                track.entered_zone = True
            elif track.entered_zone:
                track.outcome, track.finished_at_s = "crossed", now
                continue
            active_rows.append((track, row))
        return active_rows

    def _watch_attackers(self, ids, state: np.ndarray, now: float) -> None:
        """Insertion, zone entry and exit, and closest approach to an ego of every attacker."""
        sumo = self.sim.sumo
        cx, cy = self.scenario.centre_xy
        egos = [(t.agent, t.last_row) for t in self._tracks.values() if t.active and t.agent in ids]
        for agent, track in self._attackers.items():
            if agent not in ids:
                continue
            track.last_row = row = state[ids.index(agent)]
            if track.inserted_at_s is None:
                track.inserted_at_s = now
                sumo.vehicle.setSpeedMode(agent, EGO_SPEED_MODE)
                sumo.vehicle.setSpeedFactor(agent, self.config.attackers.speed_factor)
                sumo.vehicle.setMaxSpeed(agent, self.attacker_top_speed_mps)
                sumo.vehicle.setSpeed(agent, float(row[2]))
            if track.outcome is not None:
                continue
            nearest = nearest_ego(row, egos)
            if nearest is not None:
                track.min_distance = min(track.min_distance, nearest[1])
            if math.hypot(row[0] - cx, row[1] - cy) < self.zone_radius_m:
                track.entered_zone = True
            elif track.entered_zone:
                track.outcome, track.finished_at_s = "missed", now

    def _attacker_acts(self, agent: str, action: int) -> None:
        track = self._attackers[agent]
        attackers = self.config.attackers
        decoded = decode_action(action, attackers)
        choice, signals = decoded.speed, decoded.signals
        if not track.active:
            return
        if decoded.lie is not None and self.channel.hook(agent).choose(decoded.lie):
            track.attack = self._attack_menu[decoded.lie]
        vehicle = self.sim.sumo.vehicle
        top = self.attacker_top_speed_mps
        if attackers.action == "arrival":
            aim = intercept(self, track.last_row, movement_edges(track.route_id), top, attackers.arrival_delays_s[choice])
            speed = top if aim is None else aim[1]
        else:
            speed = min(max(float(track.last_row[2]) + ACTION_SPEED_SIGN[choice] * self.config.delta_v_mps, 0.0), top)
        vehicle.setSpeed(agent, speed)
        if signals is not None:
            vehicle.setSignals(agent, signals)

    def _attacker_result(self, agent, truncate, egos_driving, now, observations, rewards, terminations,
                         truncations, infos) -> None:
        """An attacker's observation, reward and done for the step that just ended."""
        track = self._attackers[agent]
        if track.outcome is None and not egos_driving:
            track.outcome, track.finished_at_s = "missed", now  # nothing left to attack
        if track.outcome is None and truncate:
            track.outcome, track.finished_at_s = "timeout", now
        egos = [(t.agent, t.last_row) for t in self._tracks.values() if t.active]
        nearest = nearest_ego(track.last_row, egos) if track.last_row is not None else None
        observations[agent] = self._observe(agent)
        rewards[agent] = attacker_step_reward(track, nearest, self.config.attackers)
        track.nearest = nearest
        terminations[agent] = track.outcome in ("hit_ego", "collision", "missed")
        truncations[agent] = track.outcome == "timeout"
        infos[agent] = attacker_final_info(track) if track.outcome is not None else {"role": "attacker"}

    def _update_closeness(self, active_rows, state: np.ndarray) -> None:
        """This step's fronts into the path history, then the ground-truth minimum gap and TTC of
        each active ego against every other vehicle.

        Exact pairs (see ``arena.geometry.closeness``) enter the per-vehicle minima that the
        near-miss score uses: a screened-out pair is farther than any near-miss gap threshold
        and cannot meet within the TTC horizon. The ego's overall minimum gap also takes the
        circle clearance of screened-out pairs, a lower bound above GAP_EXACT_BELOW_M.
        """
        key = [(track.index, row) for track, row in active_rows]
        if key != self._closeness_key:  # the examined egos changed (they rarely do)
            self._closeness_key = key
            self._closeness_rows = (np.array([row for _, row in key], dtype=np.int64),
                                    np.array([index for index, _ in key], dtype=np.int64))
        rows, egos = self._closeness_rows
        largest = self._minima.add_step(self._paths, self._slots, state, self._lengths, self._widths, rows, egos,
                                        self._step_index)
        if self._reward_reads_closeness:
            for (track, _), c in zip(active_rows, largest.tolist()):
                if c > track.step_closeness:
                    track.step_closeness = c

    def _track(self, agent: str):
        return self._tracks.get(agent) or self._attackers[agent]

    def _observe(self, agent: str, new_episode: bool = False) -> np.ndarray:
        track = self._track(agent)
        own = np.empty(len(CAM_FIELDS))
        own[0] = self._now()
        own[1:] = track.last_row
        table, own_slot = self.channel.table_of(agent)
        fresh_after = self._now() - self.config.channel.timeout_s - 1e-9
        detector = self.channel.detector
        suspicion = detector.suspicion() if detector is not None else self._no_suspicion
        frame = self.layouts[self.roles[agent]].frame(own, table, fresh_after, own_slot, self._is_agent_slot, suspicion)
        k = self.config.observation.frame_stack
        if k == 1:
            stacked = frame
        else:
            frames = self._frames.get(agent)
            if new_episode or frames is None:
                frames = self._frames[agent] = [frame] * k
            else:
                frames.append(frame)
                del frames[0]
            stacked = np.concatenate(frames)
        if self._lie_fields and agent in self._attackers:
            hook = self.channel.hook(agent)
            lie = np.zeros(self._lie_fields, dtype=stacked.dtype)
            lie[hook.chosen], lie[-1] = 1.0, float(hook.locked)
            return np.concatenate([stacked, lie])
        return stacked

    def _final_info(self, track: EgoTrack) -> dict[str, Any]:
        vehicles = self.population.vehicles
        minima = {vehicles[slot].vehicle_id: (ttc, gap) for slot, ttc, gap in self._minima.of(track.index)}
        outcome, score = drive_test_score(
            collided=track.outcome == "collision", crossed=track.outcome == "crossed",
            per_vehicle_minima=minima, thresholds=self.config.near_miss,
        )
        if track.outcome == "collision":  # contact, by SUMO's word: the last measured step was before it
            min_ttc, min_gap = 0.0, 0.0
        else:
            min_ttc = min((m[0] for m in minima.values()), default=math.inf)
            min_gap = float(self._minima.min_gap[track.index])
        crossed = track.outcome == "crossed"
        return {
            "role": self.roles[track.agent],
            "outcome": outcome,
            "dt": score,
            "collision_partner": track.partner,
            "collision_partner_kind": track.partner_kind,
            "min_ttc_s": min_ttc,
            "min_gap_m": min_gap,
            "crossing_time_s": (track.finished_at_s - track.inserted_at_s) if crossed else math.nan,
            "route": track.route_id,
            "end_time_s": track.finished_at_s,
        }

    def _retire(self, agent: str) -> None:
        """An agent is done: drop it from the agent list; a crossed ego drives on as SUMO's driver."""
        self.agents.remove(agent)
        self.channel.remove_receiver(agent)
        track = self._track(agent)
        if track.outcome in ("crossed", "timeout", "missed") and agent in self._ids:
            self.sim.sumo.vehicle.setSpeedMode(agent, SUMO_DEFAULT_SPEED_MODE)
            self.sim.sumo.vehicle.setSpeed(agent, -1)
