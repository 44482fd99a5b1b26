"""Observations per eq. 2-3: built from received CAMs, ordered, scaled and zero-filled."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import WARMUP_S, staged

SCALE_M = 200.0      # default position scale: the approach length
SPEED_SCALE = 13.89  # default speed scale: the speed limit


def decode(obs: np.ndarray, fields: int) -> np.ndarray:
    return obs.reshape(-1, fields)


def test_lossless_channel_gives_ground_truth(make_env):
    env = make_env(n_egos=2, observation={"max_vehicles": 30})
    env.reset(seed=4)
    for _ in range(20):
        observations, *_ = env.step({a: 1 for a in env.agents})
        if len(env.agents) < 2:
            break
        ids, state = env.vehicle_states()
        truth = {v: state[i] for i, v in enumerate(ids)}
        for agent, obs in observations.items():
            if agent not in truth:
                continue
            slots = decode(obs, 3)
            own = truth[agent]
            assert slots[0] == pytest.approx([own[2] / SPEED_SCALE, own[0] / SCALE_M, own[1] / SCALE_M], abs=1e-6)
            # radio range (300 m by default) is measured between true positions
            others = [v for v in ids if v != agent and np.hypot(*(truth[v][:2] - own[:2])) <= 300.0]
            other_ego = [v for v in others if v.startswith("ego_")]
            vehicles = sorted((v for v in others if not v.startswith("ego_")),
                              key=lambda v: np.hypot(*(truth[v][:2] - own[:2])))
            expected = [truth[v] for v in other_ego] + [truth[v] for v in vehicles]
            got = [s for s in slots[1:] if np.any(s != 0)]
            assert len(got) == len(expected)
            for row, slot in zip(expected, got):
                assert slot == pytest.approx([row[2] / SPEED_SCALE, row[0] / SCALE_M, row[1] / SCALE_M], abs=1e-6)


def test_few_vehicles_leave_zero_filled_slots(make_env):
    env = make_env(n_egos=1, observation={"max_vehicles": 6, "extra_fields": ["present"]})
    population = staged(("ego_0", "ego", "S_N", WARMUP_S), ("veh_0", "honest", "E_W", 1.0),
                        ("veh_1", "honest", "W_E", 2.0))  # both within 300 m of the ego
    observations, _ = env.reset(seed=0, options={"population": population})
    slots = decode(observations["ego_0"], 4)
    assert slots.shape == (7, 4)
    assert slots[0, 3] == 1.0
    assert list(slots[1:, 3]) == [1.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    assert np.all(slots[3:] == 0.0)


def test_nearest_vehicles_fill_the_slots_first(make_env):
    env = make_env(n_egos=1, observation={"max_vehicles": 2})
    observations, _ = env.reset(seed=1)
    ids, state = env.vehicle_states()
    own = state[list(ids).index("ego_0")]
    others = sorted((v for v in ids if v != "ego_0"), key=lambda v: np.hypot(*(state[list(ids).index(v), :2] - own[:2])))
    slots = decode(observations["ego_0"], 3)
    for k, vid in enumerate(others[:2]):
        row = state[list(ids).index(vid)]
        assert slots[1 + k, 1:] == pytest.approx([row[0] / SCALE_M, row[1] / SCALE_M], abs=1e-6)


def test_frame_stack_keeps_the_last_frames_oldest_first(make_env):
    env = make_env(n_egos=1, observation={"frame_stack": 3})
    observations, _ = env.reset(seed=0, options={"population": staged(("ego_0", "ego", "S_N", WARMUP_S))})
    first = observations["ego_0"].reshape(3, -1)
    assert np.all(first[0] == first[1]) and np.all(first[1] == first[2])
    frames = [first[2]]
    for _ in range(3):
        observations, *_ = env.step({"ego_0": 1})
        frames.append(observations["ego_0"].reshape(3, -1)[2])
    assert np.array_equal(observations["ego_0"].reshape(3, -1), np.stack(frames[-3:]))


def test_extra_fields_heading_and_signals(make_env):
    env = make_env(n_egos=1, observation={"extra_fields": ["heading", "signals"]})
    observations, _ = env.reset(seed=0, options={"population": staged(("ego_0", "ego", "S_N", WARMUP_S))})
    own = observations["ego_0"][:7]
    # heading north (SUMO angle 0): sin 0, cos 1
    assert own[3:5] == pytest.approx([0.0, 1.0], abs=1e-6)


def test_observation_uses_claims_not_truth(make_env):
    """A falsifying hook on a sender changes what the ego observes, not what SUMO simulates."""
    env = make_env(n_egos=1, observation={"max_vehicles": 1})
    population = staged(("ego_0", "ego", "S_N", WARMUP_S), ("veh_0", "honest", "E_W", 2.0))
    env.reset(seed=0, options={"population": population})

    def shift_east(cam, rng):
        cam[1] += 30.0  # x <- x + delta (eq. 5)
        return cam

    env.channel.set_hook("veh_0", shift_east)
    observations, *_ = env.step({"ego_0": 1})
    ids, state = env.vehicle_states()
    true_x = state[list(ids).index("veh_0"), 0]
    assert observations["ego_0"][4] == pytest.approx((true_x + 30.0) / SCALE_M, abs=1e-6)
    log = env.cam_log()
    lies = log["sender"] == "veh_0"
    offset = log["claimed_x"][lies] - log["true_x"][lies]
    assert np.any(np.isclose(offset, 30.0))


def _expected_ego_frame(own: np.ndarray, other: np.ndarray, scale: float) -> tuple[float, float, float]:
    """(x right of the ego, y ahead of it) [scaled] and relative heading [deg], by hand."""
    theta = np.radians(own[3])  # SUMO angle: 0 north, clockwise
    forward = np.array([np.sin(theta), np.cos(theta)])
    right = np.array([np.cos(theta), -np.sin(theta)])
    d = other[:2] - own[:2]
    return float(d @ right) / scale, float(d @ forward) / scale, float(other[3] - own[3])


def test_ego_frame_places_the_car_ahead_straight_ahead_from_every_arm(make_env):
    """A leader in the ego's lane is (0, gap) in the ego frame whichever arm the ego is on, and
    every other slot matches the hand-computed rotation of the true offset."""
    scale = 50.0
    for arm, route in (("S", "S_N"), ("W", "W_E"), ("N", "N_S"), ("E", "E_W")):
        env = make_env(n_egos=1, observation={"frame": "ego", "position_scale_m": scale, "max_vehicles": 4,
                                              "extra_fields": ["heading"]})
        population = staged(("veh_0", "honest", route, WARMUP_S - 2.0), ("ego_0", "ego", route, WARMUP_S))
        env.reset(seed=0, options={"population": population})
        observations, *_ = env.step({"ego_0": 1})
        ids, state = env.vehicle_states()
        own, leader = state[list(ids).index("ego_0")], state[list(ids).index("veh_0")]
        slots = decode(observations["ego_0"], 5)
        x, y, relative_heading = _expected_ego_frame(own, leader, scale)
        assert slots[1, 1:3] == pytest.approx([x, y], abs=1e-5)
        assert abs(slots[1, 1]) < 0.02 and slots[1, 2] > 0.2, f"{arm}: the leader is not straight ahead"
        assert slots[1, 3:5] == pytest.approx([np.sin(np.radians(relative_heading)),
                                               np.cos(np.radians(relative_heading))], abs=1e-6)
        # own slot: the position relative to the centre in the same frame, the absolute heading
        centre = np.array([*env.scenario.centre_xy, 0.0, own[3]])
        right_of_centre, ahead_of_centre, _ = _expected_ego_frame(centre, own, scale)
        assert slots[0, 1:3] == pytest.approx([right_of_centre, ahead_of_centre], abs=1e-5)
        # on the approach: the lane's offset to the right, minus the distance still to go
        assert 0.0 < slots[0, 1] * scale < 2.0 and slots[0, 2] * scale < -100.0
        assert slots[0, 3:5] == pytest.approx([np.sin(np.radians(own[3])), np.cos(np.radians(own[3]))], abs=1e-6)
        env.close()


def test_unknown_observation_frame_is_refused():
    from arena.config import ConfigError, ObservationConfig

    with pytest.raises(ConfigError, match="observation.frame"):
        ObservationConfig(frame="world")


def test_cam_trusting_ego_drives_the_same_in_either_frame(make_env):
    """The ego frame is the junction frame turned: the CAM-trusting ego, which turns it back,
    takes the same action in every state of a drive."""
    from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo

    junction = make_env(n_egos=2, observation=dict(REQUIRED_OBSERVATION))
    ego = make_env(n_egos=2, observation={**REQUIRED_OBSERVATION, "frame": "ego", "position_scale_m": 50.0},
                   backend="traci")
    rule_j, rule_e = CamTrustingEgo(junction), CamTrustingEgo(ego)
    for seed in (0, 1):
        obs_j, _ = junction.reset(seed=seed)
        obs_e, _ = ego.reset(seed=seed)
        decisions = 0
        while junction.agents:
            actions = rule_j.act(obs_j)
            assert rule_e.act(obs_e) == actions
            decisions += len(actions)
            obs_j, *_ = junction.step(actions)
            obs_e, *_ = ego.step(actions)
        assert decisions > 40 and not ego.agents


def test_cam_trusting_ego_labels_a_batch_as_it_labels_each_state(make_env):
    """The teacher turns a whole batch of ego-frame observations back at once (a cloning learner
    labels thousands of states): every state gets the action it gets alone."""
    from egos.learner import teacher_labels
    from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo

    env = make_env(n_egos=2, sigma=0.3, observation={**REQUIRED_OBSERVATION, "frame": "ego", "position_scale_m": 50.0})
    rule = CamTrustingEgo(env)
    rows, alone = [], []
    for seed in (0, 1, 2):
        observations, _ = env.reset(seed=seed)
        while env.agents:
            actions = rule.act(observations)
            for agent in env.agents:
                rows.append(observations[agent])
                alone.append(rule.act({agent: observations[agent]})[agent])
            observations, *_ = env.step(actions)
    batch = teacher_labels(rule, np.array(rows, dtype=np.float32))
    assert len(set(alone)) > 1, "the drives need both actions"
    assert list(batch) == alone
