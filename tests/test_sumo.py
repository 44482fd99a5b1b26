"""SUMO's lifecycle: start, close, backends, errors, and the one-libsumo-per-process rule."""
from __future__ import annotations

import shutil

import libsumo
import numpy as np
import psutil
import pytest

import arena
from arena.sumo import SumoSimulation, SumoStartError


def sumo_children() -> list[psutil.Process]:
    return [p for p in psutil.Process().children(recursive=True) if "sumo" in p.name()]


def trajectory(backend: str, seed: int = 5, steps: int = 30) -> np.ndarray:
    env = arena.parallel_env(backend=backend)
    try:
        env.reset(seed=seed)
        rows = []
        actions = np.random.default_rng(0)
        for _ in range(steps):
            if not env.agents:
                break
            env.step({a: int(actions.integers(3)) for a in env.agents})
            ids, state = env.vehicle_states()
            rows.append(sorted((v, *state[i, :3].round(9)) for i, v in enumerate(ids)))
        return rows
    finally:
        env.close()


def test_libsumo_and_traci_give_the_same_trajectory():
    assert trajectory("libsumo") == trajectory("traci")


def test_close_leaves_no_sumo_process():
    env = arena.parallel_env(backend="traci")
    env.reset(seed=0)
    assert sumo_children(), "traci should run SUMO as a child process"
    env.close()
    assert not any(p.is_running() and p.status() != psutil.STATUS_ZOMBIE for p in sumo_children())
    env = arena.parallel_env()
    env.reset(seed=0)
    assert libsumo.simulation.isLoaded()
    env.close()
    assert not libsumo.simulation.isLoaded()


def test_context_manager_closes():
    scenario = arena.load_scenario()
    with SumoSimulation(scenario.net_file, [scenario.route_file]) as sim:
        sim.start(1)
        assert sim.running
    assert not sim.running and not libsumo.simulation.isLoaded()


def test_second_libsumo_simulation_in_one_process_is_refused(make_env):
    first = make_env()
    first.reset(seed=0)
    second = make_env()
    with pytest.raises(RuntimeError, match="one simulation per process"):
        second.reset(seed=0)
    first.close()
    second.reset(seed=0)  # once the first is closed the second may run


def broken_scenario(tmp_path):
    source = arena.load_scenario().directory
    target = tmp_path / "broken"
    shutil.copytree(source, target)
    net = target / "cross_priority.net.xml"
    text = net.read_text()
    net.write_text(text[: len(text) // 2])  # truncated XML
    return target, net


@pytest.mark.parametrize("backend", ["libsumo", "traci"])
def test_malformed_net_names_the_file_and_quotes_sumo(tmp_path, backend):
    scenario_dir, net = broken_scenario(tmp_path)
    env = arena.parallel_env(scenario=str(scenario_dir), backend=backend)
    with pytest.raises(SumoStartError) as error:
        env.reset(seed=0)
    message = str(error.value)
    assert str(net) in message
    assert "Error" in message  # SUMO's own words, from its error log
    assert not sumo_children() or all(p.status() == psutil.STATUS_ZOMBIE for p in sumo_children())
    assert not libsumo.simulation.isLoaded()
    env.close()


def test_missing_net_file_is_a_clear_error(tmp_path):
    source = arena.load_scenario().directory
    target = tmp_path / "incomplete"
    shutil.copytree(source, target)
    (target / "cross_priority.net.xml").unlink()
    with pytest.raises(FileNotFoundError, match="cross_priority.net.xml"):
        arena.parallel_env(scenario=str(target))


def test_sumo_seed_is_drawn_from_the_env_generator(make_env):
    env = make_env()
    env.reset(seed=7)
    first = env.sumo_seed
    env.reset(seed=7)
    assert env.sumo_seed == first
    env.reset(seed=8)
    assert env.sumo_seed != first
    command = env.sim.command(first)
    assert command[command.index("--seed") + 1] == str(first)


def test_derived_acceleration_is_sumos_own(make_env):
    """VehicleStates derives acceleration from consecutive speeds instead of reading it: the
    same doubles as SUMO's getAcceleration, for every vehicle on every step (egos driven by
    random actions, adversaries braking and honest drivers yielding included)."""
    env = make_env(n_egos=2, sigma=0.3)
    checked, braking = [], []

    def compare(e):
        vehicle = e.sim.sumo.vehicle
        for row, v in enumerate(e._ids):
            checked.append(e._state[row, 4] == vehicle.getAcceleration(v))
            braking.append(e._state[row, 4] < -1.0)

    env._step_listeners.append(compare)
    actions = np.random.default_rng(1)
    for seed in range(3):
        env.reset(seed=seed)
        while env.agents:
            env.step({a: int(actions.integers(3)) for a in env.agents})
    assert len(checked) > 3000 and all(checked)
    assert any(braking)  # the comparison covered braking, not only cruising at 0 m/s^2
