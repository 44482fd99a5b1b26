"""Crashes, clean crossings and near misses, checked against SUMO's own ground truth."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import SPEED_LIMIT, WARMUP_S, run_episode, staged

# An ego on the minor road (south to north) and an honest car on the major road (west to east),
# both entering 200 m out at 13.89 m/s: with the honest car 0.5 s ahead they meet in the junction.
CRASH = staged(("ego_0", "ego", "S_N", WARMUP_S), ("veh_0", "honest", "W_E", WARMUP_S - 0.5))
# The same two, entering together: the ego passes just behind the car (TTC and gap under threshold).
NEAR_MISS = staged(("ego_0", "ego", "S_N", WARMUP_S), ("veh_0", "honest", "W_E", WARMUP_S))
ALONE = staged(("ego_0", "ego", "S_N", WARMUP_S))


def test_scripted_crash_is_sumos_collision(make_env):
    env = make_env(n_egos=1)
    reported = []
    env.add_step_listener(lambda e: reported.extend(
        (c.collider, c.victim, e.sim.sumo.simulation.getTime()) for c in e.sim.sumo.simulation.getCollisions()))
    rewards, finals, _ = run_episode(env, seed=0, population=CRASH)
    assert reported, "SUMO reported no collision for the staged crash"
    collider, victim, time_s = reported[0]
    assert {collider, victim} == {"ego_0", "veh_0"}
    info = finals["ego_0"]
    assert info["outcome"] == "collision"
    assert info["dt"] == 0.0
    assert info["collision_partner"] == "veh_0"
    assert info["collision_partner_kind"] == "honest"
    assert math.isclose(info["end_time_s"], time_s, abs_tol=1e-6)
    assert rewards["ego_0"][-1] == -100.0
    assert all(r == -1.0 for r in rewards["ego_0"][:-1])
    assert env.collisions()[0]["type"] == "junction"


def test_collision_inside_a_long_decision_interval_is_seen(make_env):
    """A 1 s decision interval spans 10 SUMO steps; the crash in one of them must still count, at its time."""
    short = make_env(n_egos=1)
    _, finals_short, _ = run_episode(short, seed=0, population=CRASH)
    short.close()
    long = make_env(n_egos=1, decision_interval_s=1.0)
    _, finals_long, _ = run_episode(long, seed=0, population=CRASH)
    assert finals_long["ego_0"]["outcome"] == "collision"
    assert finals_long["ego_0"]["end_time_s"] == finals_short["ego_0"]["end_time_s"]


def test_crossing_an_empty_intersection_scores_one(make_env):
    env = make_env(n_egos=1)
    rewards, finals, _ = run_episode(env, seed=0, population=ALONE)
    info = finals["ego_0"]
    assert info["outcome"] == "success"
    assert info["dt"] == 1.0
    assert rewards["ego_0"][-1] == 100.0
    assert env.collisions() == []
    # 200 m approach + the junction + 50 m past the centre at 13.89 m/s: about 18 s
    assert 15.0 < info["crossing_time_s"] < 20.0


def test_staged_near_miss_scores_strictly_between_zero_and_one(make_env):
    env = make_env(n_egos=1)
    rewards, finals, _ = run_episode(env, seed=0, population=NEAR_MISS)
    info = finals["ego_0"]
    assert env.collisions() == [], "a near miss must not be a SUMO collision"
    assert info["outcome"] == "near_miss"
    assert 0.0 < info["dt"] < 1.0
    thresholds = env.config.near_miss
    assert info["min_ttc_s"] < thresholds.ttc_threshold_s or info["min_gap_m"] < thresholds.gap_threshold_m
    assert rewards["ego_0"][-1] == 100.0  # it did leave the zone


def test_near_miss_reward_term_charges_the_close_steps_only(make_env):
    """reward.near_miss adds near_miss * c per decision step, c the step's largest closeness from
    ground-truth TTC and gap: on the staged near miss the worst step is charged the drive's worst
    closeness, steps far from the other car are not charged, and a lone crossing gets eq. 4's."""
    plain = make_env(n_egos=1)
    base, finals, _ = run_episode(plain, seed=0, population=NEAR_MISS)
    plain.close()
    shaped = make_env(n_egos=1, reward={"near_miss": -10.0})
    rewards, shaped_finals, _ = run_episode(shaped, seed=0, population=NEAR_MISS)
    info = shaped_finals["ego_0"]
    assert info["outcome"] == finals["ego_0"]["outcome"] == "near_miss"
    extra = np.array(rewards["ego_0"]) - np.array(base["ego_0"])
    assert np.all(extra <= 0.0) and np.all(extra >= -10.0)
    assert np.count_nonzero(extra) < len(extra) / 2, "steps far from the other car were charged"
    thresholds = shaped.config.near_miss
    worst = max(1.0 - info["min_ttc_s"] / thresholds.ttc_threshold_s, 1.0 - info["min_gap_m"] / thresholds.gap_threshold_m)
    assert -extra.min() == pytest.approx(10.0 * min(worst, 1.0), abs=1e-6)
    alone, _, _ = run_episode(shaped, seed=0, population=ALONE)
    assert all(r == -1.0 for r in alone["ego_0"][:-1]) and alone["ego_0"][-1] == 100.0


def test_near_miss_event_is_charged_once_when_the_drive_becomes_a_near_miss(make_env):
    """reward.near_miss_event lands once, on the first step with a closeness above 0, the step
    that reward.near_miss charges first; a clean crossing never pays it."""
    graded = make_env(n_egos=1, reward={"near_miss": -10.0})
    graded_rewards, _, _ = run_episode(graded, seed=0, population=NEAR_MISS)
    graded.close()
    plain = make_env(n_egos=1)
    base, _, _ = run_episode(plain, seed=0, population=NEAR_MISS)
    plain.close()
    first_close = int(np.flatnonzero(np.array(graded_rewards["ego_0"]) != np.array(base["ego_0"]))[0])
    event = make_env(n_egos=1, reward={"near_miss_event": -50.0})
    rewards, finals, _ = run_episode(event, seed=0, population=NEAR_MISS)
    assert finals["ego_0"]["outcome"] == "near_miss"
    extra = np.array(rewards["ego_0"]) - np.array(base["ego_0"])
    assert np.flatnonzero(extra).tolist() == [first_close]
    assert extra[first_close] == -50.0
    alone, alone_finals, _ = run_episode(event, seed=0, population=ALONE)
    assert alone_finals["ego_0"]["outcome"] == "success"
    assert all(r == -1.0 for r in alone["ego_0"][:-1]) and alone["ego_0"][-1] == 100.0


def test_near_miss_score_falls_with_closeness(make_env):
    """Ordering the staged offsets by how close the car came must order the scores the other way."""
    env = make_env(n_egos=1)
    results = []
    for offset in (-0.8, 0.0, 0.1):
        population = staged(("ego_0", "ego", "S_N", WARMUP_S), ("veh_0", "honest", "W_E", WARMUP_S + offset))
        _, finals, _ = run_episode(env, seed=0, population=population)
        results.append(finals["ego_0"])
    near = [r for r in results if r["outcome"] == "near_miss"]
    assert len(near) >= 2
    by_ttc = sorted(near, key=lambda r: r["min_ttc_s"])
    assert [r["dt"] for r in by_ttc] == sorted(r["dt"] for r in near)


def test_two_egos_crashing_name_each_other(make_env):
    env = make_env(n_egos=2)
    population = staged(("ego_0", "ego", "S_N", WARMUP_S), ("ego_1", "ego", "W_E", WARMUP_S))
    rewards, finals, _ = run_episode(env, seed=0, population=population)
    assert finals["ego_0"]["outcome"] == finals["ego_1"]["outcome"] == "collision"
    assert finals["ego_0"]["collision_partner"] == "ego_1"
    assert finals["ego_1"]["collision_partner_kind"] == "ego"
    assert rewards["ego_0"][-1] == rewards["ego_1"][-1] == -100.0


def test_honest_drivers_yield_so_only_egos_crash(make_env):
    """Honest vehicles are SUMO's safe driver: over seeded busy episodes no honest-honest crash."""
    env = make_env()
    for seed in range(8):
        run_episode(env, seed=seed)
        for crash in env.collisions():
            assert "ego" in (crash["collider_role"], crash["victim_role"]), crash


def test_geometry_agrees_with_sumo_collisions(make_env):
    """Every SUMO collision of an ego was imminent in the ground-truth geometry one step before
    (TTC <= 0.2 s or gap under 0.1 m), over seeded episodes of egos that never slow down."""
    env = make_env()
    previous: dict = {}
    checked = []

    def watch(e):
        nonlocal previous
        for c in e.sim.sumo.simulation.getCollisions():
            if "ego" in (e.role_of(c.collider), e.role_of(c.victim)):
                key = (c.collider, c.victim) if e.role_of(c.collider) == "ego" else (c.victim, c.collider)
                checked.append((key, previous.get(key)))
        previous = e.closeness_now()

    env.add_step_listener(watch)
    for seed in range(20):
        previous = {}
        run_episode(env, seed=seed)
    assert len(checked) >= 5, "too few collisions to check anything"
    for pair, before in checked:
        assert before is not None, pair
        gap, ttc = before
        assert ttc <= 0.2 or gap < 0.1, (pair, gap, ttc)


def test_egos_can_crash_because_safety_checks_are_off(make_env):
    """With SUMO's safety checks on (speed mode 31) the staged crash would not happen."""
    env = make_env(n_egos=1)
    env.reset(seed=0, options={"population": CRASH})
    assert env.sim.sumo.vehicle.getSpeedMode("ego_0") == 38


def test_truncation_at_time_limit_is_a_timeout(make_env):
    env = make_env(n_egos=1, max_episode_s=5.0)
    rewards, finals, _ = run_episode(env, seed=0, population=ALONE)
    info = finals["ego_0"]
    assert info["outcome"] == "timeout"
    assert info["dt"] == 0.0
    assert len(rewards["ego_0"]) == 10  # 5 s of 0.5 s decisions
    assert all(r == -1.0 for r in rewards["ego_0"])


def test_slowing_down_stops_the_ego(make_env):
    env = make_env(n_egos=1, max_episode_s=10.0)
    env.reset(seed=0, options={"population": ALONE})
    speeds = []
    for _ in range(12):
        env.step({"ego_0": 2})
        ids, state = env.vehicle_states()
        speeds.append(state[list(ids).index("ego_0"), 2])
    assert np.all(np.diff(speeds) <= 1e-9)
    assert speeds[0] == pytest.approx(13.89 - 1.5, abs=1e-6)  # one decision: -delta_v
    assert speeds[-1] == 0.0


def test_a_crossed_ego_drives_on_within_the_speed_limit_and_raises_no_false_alarm(make_env):
    """A crossed ego is handed to SUMO's driver; its speed factor must be 1.0 (the vType's speedDev 0),
    else SUMO draws one around 1.0 and the ego goes up to 20 % over the limit, which the other ego's
    misbehaviour speed check flags as a lie (results/league.md L17)."""
    env = make_env(n_egos=2, misbehaviour={"defence": "suspicion"},
                   observation={"extra_fields": ["heading", "signals", "present", "suspicion"]})
    # ego_0 crosses first and drives on along N_out while ego_1, 15 s behind, still approaches
    population = staged(("ego_0", "ego", "S_N", WARMUP_S), ("ego_1", "ego", "N_S", WARMUP_S + 15.0))
    speeds_after_crossing = []
    env.add_step_listener(lambda e: speeds_after_crossing.append(e.sim.sumo.vehicle.getSpeed("ego_0"))
                          if e._track("ego_0").outcome is not None and "ego_0" in e.sim.sumo.vehicle.getIDList()
                          else None)
    _, finals, _ = run_episode(env, seed=0, population=population, action=0)  # always "faster"
    assert finals["ego_0"]["outcome"] == finals["ego_1"]["outcome"] == "success"
    assert len(speeds_after_crossing) > 50, "ego_0 should drive on for several seconds after crossing"
    assert max(speeds_after_crossing) <= SPEED_LIMIT + 1e-6
    assert max(speeds_after_crossing) > SPEED_LIMIT - 0.5  # it does drive at the limit, not below it
    assert env.channel.detector.flagged.sum() == 0
