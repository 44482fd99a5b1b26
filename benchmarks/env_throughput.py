"""Env throughput against a raw libsumo loop running the same simulation, in one run.

    python benchmarks/env_throughput.py [--episodes 40] [--seed 0] [--rounds 3] [--json]

For each episode the env runs with uniformly random actions on the default scenario
(2 egos, 14-18 other vehicles). Then a raw libsumo loop replays the *same* simulation: the
same SUMO seed, the same vehicles and departures, the same number of 0.1 s steps, with the
minimal per-step reads (every vehicle's position and speed) and a ``setSpeed`` per ego every
decision interval. Both include their SUMO starts. Env and raw runs alternate for ``--rounds``
rounds and the fastest round of each is reported. Printed: steps per second of each, the
cost ratio (env wall time per simulated second over the raw loop's) and simulated seconds per
wall second; ``--json`` prints one JSON object with ``env_steps_per_s``, ``raw_steps_per_s``
(SUMO steps per second of the raw loop), ``cost_ratio`` and ``sim_s_per_wall_s``.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

import arena
from arena.sumo import STEP_LENGTH_S


def run_env(env, seeds: list[int], action_rng: np.random.Generator):
    """Random-action episodes; returns wall time, env steps, SUMO steps and each episode's replay data."""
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


def run_raw(env, replays, steps_per_action: int) -> float:
    """The same simulations driven by a bare libsumo loop; returns wall time."""
    sim = env.sim
    t0 = time.perf_counter()
    for sumo_seed, population, n_steps in replays:
        sim.restart(sumo_seed)
        sumo = sim.sumo
        for spec in population.vehicles:
            speed = "desired" if spec.depart_speed_mps is None else f"{spec.depart_speed_mps:.2f}"
            sumo.vehicle.add(spec.vehicle_id, spec.route_id, typeID="ego" if spec.role == "ego" else "honest",
                             depart=f"{spec.depart_s:.1f}", departLane="best", departSpeed=speed)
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
    # Interleaved rounds, best of each: this 2-core machine's background load swings single
    # runs by up to 40 %, and the minimum is the least disturbed measurement of the same work.
    env_walls, raw_walls = [], []
    for _ in range(args.rounds):
        env_wall, env_steps, sumo_steps, replays = run_env(env, seeds, np.random.default_rng(args.seed))
        env_walls.append(env_wall)
        raw_walls.append(run_raw(env, replays, env.steps_per_action))
    env_wall, raw_wall = min(env_walls), min(raw_walls)
    env.close()
    sim_s = sumo_steps * STEP_LENGTH_S
    result = {
        "episodes": args.episodes,
        "sumo_steps": sumo_steps,
        "env_steps_per_s": env_steps / env_wall,
        "env_sumo_steps_per_s": sumo_steps / env_wall,
        "raw_steps_per_s": sumo_steps / raw_wall,
        "cost_ratio": (env_wall / sim_s) / (raw_wall / sim_s),
        "sim_s_per_wall_s": sim_s / env_wall,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"episodes                  {args.episodes} ({sumo_steps} SUMO steps, {sim_s:.0f} simulated s)")
        print(f"env                       {result['env_steps_per_s']:.0f} env steps/s "
              f"({result['env_sumo_steps_per_s']:.0f} SUMO steps/s)")
        print(f"raw libsumo loop          {result['raw_steps_per_s']:.0f} SUMO steps/s")
        print(f"cost ratio (env / raw)    {result['cost_ratio']:.2f}  (target <= 2.0, stretch <= 1.5)")
        print(f"simulated s per wall s    {result['sim_s_per_wall_s']:.0f}")
    return result


if __name__ == "__main__":
    main()
