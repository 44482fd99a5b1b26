"""Env throughput against a raw libsumo loop running the same simulation, in one run.

    python benchmarks/env_throughput.py [--episodes 40] [--seed 0] [--rounds 3] [--json]

For each episode the env runs with uniformly random actions on the default scenario
(2 egos, 14-18 other vehicles). Then a raw libsumo loop replays the *same* simulation: the
same SUMO seed, the same vehicles and departures, the same number of 0.1 s steps, and every
vehicle command the env sent (each ``setSpeed`` of an ego's action, the speed mode that lets
an ego crash, at the SUMO step the env sent it), with the minimal per-step reads: every
vehicle's position and speed, and SUMO's collision list. So the raw loop drives the very
traffic the env drove, crashes included. The commands are recorded in an untimed pass of the
env (the same seeds and actions give the same episodes bit for bit), so the timed env runs
carry no recorder.

Until 2026-12-18 the raw loop (kept as ``legacy_raw``, printed for continuity with the
earlier figures) sent no recorded commands: its egos were SUMO's own drivers set to 13 m/s
every decision, respecting right of way, so its traffic was not the env's (no random stops,
no crashes) and its SUMO step cost less than the same step of the env's traffic.

Both include their SUMO starts. Env and raw runs alternate for ``--rounds`` rounds and the
fastest round of each is reported. Printed: steps per second of each, the cost ratio (env
wall time per simulated second over the raw loop's) and simulated seconds per wall second;
``--json`` prints one JSON object with ``env_steps_per_s``, ``raw_steps_per_s`` (SUMO steps
per second of the raw loop), ``cost_ratio``, ``sim_s_per_wall_s``, and the legacy loop's
``legacy_raw_steps_per_s`` and ``legacy_cost_ratio``.

It also times SUMO's own step (``simulationStep``) inside each loop, in the same best rounds:
``env_sumo_step_us``, ``raw_sumo_step_us`` and ``legacy_raw_sumo_step_us`` [µs per step]. The
same C++ step on the same traffic costs more inside the env, whose Python work between steps
evicts SUMO's data from the CPU caches; that share of the env's cost is not the env's Python.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import time

import numpy as np

import arena
from arena.sumo import STEP_LENGTH_S


class StepTimer:
    """Times every SUMO step while active (``with timer.timing():``). It replaces libsumo's SWIG
    step function, which the env calls directly (``SumoSimulation.step``, looked up at each
    SUMO start) and libsumo's ``simulationStep`` calls underneath, so it reaches both loops."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.steps = 0

    @contextlib.contextmanager
    def timing(self):
        from libsumo import _libsumo as flat

        self.seconds, self.steps = 0.0, 0
        step = flat.simulation_step

        def timed(*args):
            start = time.perf_counter()
            out = step(*args)
            self.seconds += time.perf_counter() - start
            self.steps += 1
            return out

        flat.simulation_step = timed
        try:
            yield self
        finally:
            flat.simulation_step = step

    @property
    def us_per_step(self) -> float:
        return self.seconds / max(self.steps, 1) * 1e6


def run_env(env, seeds: list[int], action_rng: np.random.Generator):
    """Random-action episodes; returns wall time, env steps, SUMO steps and each episode's replay
    data (SUMO seed, population, SUMO steps; its commands are added by :func:`record_commands`)."""
    replays = []
    env_steps = 0
    sumo_steps = 0
    t0 = time.perf_counter()
    for seed in seeds:
        env.reset(seed=seed)
        while env.agents:
            env.step({a: int(action_rng.integers(3)) for a in env.agents})
            env_steps += 1
        sumo_steps += env._step_index
        replays.append((env.sumo_seed, env.population, env._step_index))
    return time.perf_counter() - t0, env_steps, sumo_steps, replays


def record_commands(env, seeds: list[int], action_rng: np.random.Generator) -> list[tuple]:
    """:func:`run_env` (untimed) with every libsumo ``vehicle.set*`` call the env makes recorded as
    (SUMO steps done before it, setter name, arguments); returns each episode's replay data with
    its commands and the env's last vehicle ids and (x, y, speed) rows, for :func:`run_raw`'s
    check. The env calls the setters through ``libsumo.vehicle``'s attributes, so replacing them
    for the pass reaches every call."""
    import libsumo

    vehicle = libsumo.vehicle
    setters = {name: getattr(vehicle, name) for name in dir(vehicle) if name.startswith("set")}
    episode: list[tuple] = []

    def recorder(name, setter):
        def record(*args):
            episode.append((env._step_index, name, args))
            return setter(*args)
        return staticmethod(record)

    episodes = []
    for name, setter in setters.items():
        setattr(vehicle, name, recorder(name, setter))
    try:
        for seed in seeds:
            episode = []  # the recorder appends to the current episode's list
            _, _, _, (replay,) = run_env(env, [seed], action_rng)
            ids, state = env.vehicle_states()
            episodes.append((*replay, episode, (ids, state[:, :3].copy())))
    finally:
        for name, setter in setters.items():
            setattr(vehicle, name, staticmethod(setter))
    return episodes


def _add_vehicles(sumo, population) -> None:
    for spec in population.vehicles:
        speed = "desired" if spec.depart_speed_mps is None else f"{spec.depart_speed_mps:.2f}"
        sumo.vehicle.add(spec.vehicle_id, spec.route_id, typeID="ego" if spec.role == "ego" else "honest",
                         depart=f"{spec.depart_s:.1f}", departLane="best", departSpeed=speed)


def run_raw(env, replays, check: bool = False) -> float:
    """The same simulations, the env's recorded commands included, driven by a bare libsumo loop;
    returns wall time. ``check``: raise unless each episode ends with the env's vehicles at the
    env's positions and speeds, bit for bit (the baseline drove the env's traffic)."""
    sim = env.sim
    t0 = time.perf_counter()
    for sumo_seed, population, n_steps, commands, env_final in replays:
        sim.restart(sumo_seed)
        sumo = sim.sumo
        _add_vehicles(sumo, population)
        vehicle, simulation = sumo.vehicle, sumo.simulation
        setters = {name: getattr(vehicle, name) for name in {c[1] for c in commands}}
        k = 0
        for step in range(n_steps):
            while k < len(commands) and commands[k][0] == step:
                setters[commands[k][1]](*commands[k][2])
                k += 1
            sumo.simulationStep()
            ids = vehicle.getIDList()
            for v in ids:
                vehicle.getPosition(v)
                vehicle.getSpeed(v)
            simulation.getCollisions()
        if check:
            final = [(*vehicle.getPosition(v), vehicle.getSpeed(v)) for v in ids]
            if ids != env_final[0] or not np.array_equal(np.array(final).reshape(-1, 3), env_final[1]):
                raise RuntimeError(f"the raw loop did not reproduce the env's traffic (SUMO seed {sumo_seed})")
    return time.perf_counter() - t0


def run_legacy_raw(env, replays, steps_per_action: int) -> float:
    """The raw loop before 2026-12-18: the same vehicles and steps, egos left to SUMO's driver at
    13 m/s (no recorded commands, so not the env's traffic); returns wall time."""
    sim = env.sim
    t0 = time.perf_counter()
    for sumo_seed, population, n_steps, _, _ in replays:
        sim.restart(sumo_seed)
        sumo = sim.sumo
        _add_vehicles(sumo, population)
        egos = [v.vehicle_id for v in population.egos]
        vehicle = sumo.vehicle
        for step in range(n_steps):
            sumo.simulationStep()
            ids = vehicle.getIDList()
            for v in ids:
                vehicle.getPosition(v)
                vehicle.getSpeed(v)
            if step % steps_per_action == 0:
                for ego in egos:
                    if ego in ids:
                        vehicle.setSpeed(ego, 13.0)
    return time.perf_counter() - t0


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=3, help="interleaved env/raw rounds; the best of each counts")
    parser.add_argument("--json", action="store_true", help="print one JSON object only")
    args = parser.parse_args(argv)
    env = arena.parallel_env(n_egos=2)
    seeds = [args.seed + i for i in range(args.episodes)]
    run_env(env, seeds[:2], np.random.default_rng(1))  # warm-up: imports and numba kernels
    replays = record_commands(env, seeds, np.random.default_rng(args.seed))
    run_raw(env, replays, check=True)
    # Interleaved rounds, best of each: this 2-core machine's background load swings single
    # runs by up to 40 %, and the minimum is the least disturbed measurement of the same work.
    # The step timer costs about 0.2 µs per step in every loop (under 0.5 % of the raw loop's).
    timer = StepTimer()
    rounds: dict[str, list[tuple[float, float]]] = {"env": [], "raw": [], "legacy_raw": []}
    for _ in range(args.rounds):
        with timer.timing():
            env_wall, env_steps, sumo_steps, timed = run_env(env, seeds, np.random.default_rng(args.seed))
        rounds["env"].append((env_wall, timer.us_per_step))
        assert [r[:3] for r in timed] == [r[:3] for r in replays]  # the recorded pass drove the same episodes
        with timer.timing():
            raw_wall = run_raw(env, replays)
        rounds["raw"].append((raw_wall, timer.us_per_step))
        with timer.timing():
            legacy_wall = run_legacy_raw(env, replays, env.steps_per_action)
        rounds["legacy_raw"].append((legacy_wall, timer.us_per_step))
    best = {loop: min(walls) for loop, walls in rounds.items()}
    env.close()
    (env_wall, env_step_us), (raw_wall, raw_step_us), (legacy_wall, legacy_step_us) = (
        best["env"], best["raw"], best["legacy_raw"])
    sim_s = sumo_steps * STEP_LENGTH_S
    result = {
        "episodes": args.episodes,
        "sumo_steps": sumo_steps,
        "env_steps_per_s": env_steps / env_wall,
        "env_sumo_steps_per_s": sumo_steps / env_wall,
        "raw_steps_per_s": sumo_steps / raw_wall,
        "cost_ratio": env_wall / raw_wall,
        "sim_s_per_wall_s": sim_s / env_wall,
        "legacy_raw_steps_per_s": sumo_steps / legacy_wall,
        "legacy_cost_ratio": env_wall / legacy_wall,
        "env_sumo_step_us": env_step_us,
        "raw_sumo_step_us": raw_step_us,
        "legacy_raw_sumo_step_us": legacy_step_us,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"episodes                  {args.episodes} ({sumo_steps} SUMO steps, {sim_s:.0f} simulated s)")
        print(f"env                       {result['env_steps_per_s']:.0f} env steps/s "
              f"({result['env_sumo_steps_per_s']:.0f} SUMO steps/s)")
        print(f"raw libsumo loop          {result['raw_steps_per_s']:.0f} SUMO steps/s (the env's traffic and commands)")
        print(f"cost ratio (env / raw)    {result['cost_ratio']:.2f}  (target <= 2.0, stretch <= 1.5)")
        print(f"simulated s per wall s    {result['sim_s_per_wall_s']:.0f}")
        print(f"legacy raw loop           {result['legacy_raw_steps_per_s']:.0f} SUMO steps/s (egos at 13 m/s, "
              f"SUMO's driver): ratio {result['legacy_cost_ratio']:.2f}")
        print(f"SUMO's step [µs]          env {env_step_us:.1f}, raw {raw_step_us:.1f}, legacy raw {legacy_step_us:.1f} "
              f"(of {1e6 / result['env_sumo_steps_per_s']:.1f}, {1e6 / result['raw_steps_per_s']:.1f}, "
              f"{1e6 / result['legacy_raw_steps_per_s']:.1f} µs per step in all)")
    return result


if __name__ == "__main__":
    main()
