"""The scenarios in sumo_nets: complete, built from their sources, and drivable."""
from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import arena
from arena.netbuild import check_net

SCENARIOS = ["cross_priority", "cross_rbl", "cross_priority_2lane"]


def test_the_three_scenarios_exist():
    assert set(SCENARIOS) <= set(arena.available_scenarios())


@pytest.mark.parametrize("name", SCENARIOS)
def test_committed_net_matches_a_rebuild(name):
    assert check_net(arena.load_scenario(name)), f"run python -m arena.netbuild {name}"


def test_netbuild_check_command():
    result = subprocess.run([sys.executable, "-m", "arena.netbuild", "--check"], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.parametrize("name, junction_type, lanes", [
    ("cross_priority", "priority", 1), ("cross_rbl", "right_before_left", 1), ("cross_priority_2lane", "priority", 2)])
def test_geometry_and_junction_type(name, junction_type, lanes):
    scenario = arena.load_scenario(name)
    root = ET.parse(scenario.net_file).getroot()
    junction = next(j for j in root.iter("junction") if j.get("id") == scenario.junction_id)
    assert junction.get("type") == junction_type
    assert (float(junction.get("x")), float(junction.get("y"))) == scenario.centre_xy == (0.0, 0.0)
    approach = next(e for e in root.iter("edge") if e.get("id") == "W_in")
    assert len(approach.findall("lane")) == lanes
    for lane in approach.findall("lane"):
        assert float(lane.get("speed")) == pytest.approx(13.89)
        assert 180.0 < float(lane.get("length")) <= 200.0
    turns = sorted((m.from_arm, m.turn) for m in scenario.movements)
    assert turns == sorted((arm, t) for arm in "NESW" for t in ("left", "straight", "right"))


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_runs_episodes(name, make_env):
    env = make_env(scenario=name)
    for seed in range(2):
        env.reset(seed=seed)
        while env.agents:
            env.step({a: 1 for a in env.agents})


def test_egos_start_only_on_the_chosen_arms(make_env):
    env = make_env(ego_arms=("N", "S"))
    starts = set()
    for seed in range(8):
        env.reset(seed=seed)
        starts |= {v.route_id.split("_")[0] for v in env.population.egos}
    assert starts == {"N", "S"}


def _movement(route_id):
    from_arm, to_arm = route_id.split("_")
    return f"{from_arm}_in", f"{to_arm}_out"


@pytest.mark.parametrize("name, yields, has_way", [
    # the major road (E-W) gives way to no one; the minor road to it; a left turn to oncoming traffic
    ("cross_priority", [("N_S", "W_E"), ("S_N", "E_W"), ("N_S", "E_W"), ("E_S", "W_E"), ("S_W", "N_S")],
     [("W_E", "S_N"), ("E_W", "N_S"), ("W_E", "E_S"), ("N_S", "S_W")]),
    # right before left: each arm gives way to the one on its right
    ("cross_rbl", [("N_S", "W_E"), ("W_E", "S_N"), ("S_N", "E_W"), ("E_W", "N_S")],
     [("W_E", "N_S"), ("S_N", "W_E"), ("E_W", "S_N"), ("N_S", "E_W")]),
])
def test_right_of_way_comes_from_the_nets_request_rows(name, yields, has_way):
    from arena.junction import net_geometry

    geometry = net_geometry(arena.load_scenario(name).net_file)
    for route, other in yields:
        assert geometry.must_yield(_movement(route), _movement(other)), (route, other)
    for route, other in has_way:
        assert not geometry.must_yield(_movement(route), _movement(other)), (route, other)
    major = [_movement(r) for r in ("W_E", "E_W", "W_S", "E_N")]
    if name == "cross_priority":  # straight on and right turns of the major road yield to nothing
        assert not any(geometry.must_yield(m, _movement(o)) for m in major
                       for o in ("N_S", "S_N", "N_E", "S_W", "E_S", "W_N", "N_W", "S_E"))


def test_opposing_left_turns_meet_only_with_a_near_pass_distance():
    """They never cross; they pass 1.7 m apart (checked here on densely sampled paths), so
    ``near_m`` = 2.5 gives each a meeting point on its own path and 1.5 gives none; opposing
    straight movements (3.2 m apart) do not meet at 2.5."""
    from arena.junction import net_geometry

    geometry = net_geometry(arena.load_scenario("cross_priority").net_file)
    north_left, south_left = _movement("N_E"), _movement("S_W")
    assert geometry.conflict_point(north_left, south_left) is None

    def dense(path):
        t = np.linspace(0.0, 1.0, 200)[:, None]
        return np.concatenate([a + t * (b - a) for a, b in zip(path[:-1], path[1:])])

    a, b = dense(geometry.junction_path(*north_left)), dense(geometry.junction_path(*south_left))
    gaps = np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1))
    assert 1.6 < gaps.min() < 1.8
    for mine, theirs, samples in ((north_left, south_left, a), (south_left, north_left, b)):
        point = geometry.conflict_point(mine, theirs, near_m=2.5)
        assert point is not None and np.hypot(*(samples - point).T).min() < 0.05  # on its own path
    assert geometry.conflict_point(north_left, south_left, near_m=1.5) is None
    assert geometry.conflict_point(_movement("N_S"), _movement("S_N"), near_m=2.5) is None
