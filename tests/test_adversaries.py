"""Adversaries in SUMO: sigma counts, the two kinds' driving and claims, the checks, the defence,
and what they do to the CAM-trusting ego."""
from __future__ import annotations

import numpy as np
import pytest

import arena
from arena.cam import CAM_FIELDS
from arena.misbehaviour import CHECKS, check_cam_log, check_names
from arena.population import Population, VehicleSpec, adversary_count
from arena.registry import adversary_kinds, attack_names
from conftest import WARMUP_S
from egos.rule_based import REQUIRED_OBSERVATION, CamTrustingEgo

LIMIT = 13.89


def test_kinds_and_attacks_are_registered_through_entry_points():
    assert set(adversary_kinds()) >= {"passive_non_evident", "active_evident"}
    assert set(attack_names()) >= {"const_pos_offset", "random_pos_offset", "const_speed_offset",
                                   "random_speed_offset", "eventual_stop", "data_replay", "stale", "fake_turn_signal"}


@pytest.mark.parametrize("sigma, n_total, n_non_ego, expected", [
    (0.0, 18, 16, 0), (0.1, 18, 16, 2), (0.3, 18, 16, 5), (0.5, 18, 16, 9), (1.0, 18, 16, 16),
    (0.25, 2, 0, 0), (0.25, 10, 8, 3), (0.05, 10, 8, 1), (0.04, 10, 8, 0), (0.9, 10, 8, 8)])
def test_adversary_count_table(sigma, n_total, n_non_ego, expected):
    """Round half up of sigma * |N| (0.25 * 10 = 2.5 -> 3), capped at the non-ego vehicles."""
    assert adversary_count(sigma, n_total, n_non_ego) == expected


def test_sampled_episodes_carry_exactly_that_many_adversaries(make_env):
    env = make_env(sigma=0.3)
    for seed in range(5):
        env.reset(seed=seed)
        vehicles = env.population.vehicles
        n_adv = sum(v.role == "adversary" for v in vehicles)
        assert n_adv == adversary_count(0.3, len(vehicles), len(vehicles) - 2)
        assert all(v.kind == "passive_non_evident" for v in vehicles if v.role == "adversary")


def test_sigma_zero_keeps_the_honest_episode(make_env):
    honest = make_env()
    honest.reset(seed=3)
    population = honest.population
    honest.close()
    zero = make_env(sigma=0.0, adversaries={"mix": {"active_evident": 1.0}})
    zero.reset(seed=3)
    assert zero.population == population


def claims_and_truth(env, seeds, role="adversary"):
    """Per episode: the CAM log rows of adversaries, with the misbehaviour flags of their claims and of their truth."""
    out = []
    for seed in seeds:
        env.reset(seed=seed)
        while env.agents:
            env.step({a: 1 for a in env.agents})
        log = env.cam_log()
        mask = np.array([env.role_of(s) == role for s in log["sender"]])
        claimed_flags = check_cam_log(log, env.config.misbehaviour, env.geometry, LIMIT)
        truth = {"sender": log["sender"], **{f"claimed_{f}": log[f"true_{f}"] for f in CAM_FIELDS}}
        true_flags = check_cam_log(truth, env.config.misbehaviour, env.geometry, LIMIT)
        out.append((log, mask, claimed_flags, true_flags))
    return out


def test_passive_adversaries_drive_and_claim_within_the_honest_envelope(make_env):
    env = make_env(sigma=0.5)
    driving = CHECKS["speed"] | CHECKS["accel"]
    for log, mask, claimed_flags, true_flags in claims_and_truth(env, range(6)):
        assert mask.sum() > 0
        assert np.all(log["true_speed"][mask] <= LIMIT + 1e-6), "a passive adversary exceeded the limit"
        assert np.all(true_flags[mask] & driving == 0), "its driving tripped a driving check"
        assert np.all(claimed_flags[mask] == 0), [check_names(int(f)) for f in claimed_flags[mask] if f]
        lies = np.hypot(log["claimed_x"][mask] - log["true_x"][mask], log["claimed_y"][mask] - log["true_y"][mask])
        signal_lies = log["claimed_signals"][mask] != log["true_signals"][mask]
        assert lies.max() > 5.0 or signal_lies.any(), "it never lied"


@pytest.mark.parametrize("window_s", [0.0, 1.0])
def test_honest_claims_pass_every_check(make_env, window_s):
    env = make_env(misbehaviour={"consistency_window_s": window_s})
    for log, mask, claimed_flags, _ in claims_and_truth(env, range(4), role="honest"):
        assert mask.sum() > 0
        assert np.all(claimed_flags[mask] == 0)


def test_the_window_check_sees_a_speed_lie_that_each_message_hides(make_env):
    """Active-evident adversaries claiming 5 m/s less than they drive: every message passes the
    per-message checks (each claim moves under the consistency tolerance at 10 Hz), while the
    window check over 1 s flags most of their windows; passive (plausible) liars pass both."""
    from arena.config import MisbehaviourConfig

    env = make_env(sigma=0.3, adversaries={"mix": {"active_evident": 1.0}, "attacks": {"active_evident": {"const_speed_offset": 1.0}}})
    per_message, windowed = MisbehaviourConfig(), MisbehaviourConfig(consistency_window_s=1.0)
    windows = flagged = 0
    for log, mask, claimed_flags, _ in claims_and_truth(env, range(3)):
        assert mask.sum() > 0 and np.all(claimed_flags[mask] == 0)  # the env's own checks: per message
        assert np.all(check_cam_log(log, per_message, env.geometry, LIMIT)[mask] == 0)
        flags = check_cam_log(log, windowed, env.geometry, LIMIT)[mask]
        assert np.all(flags & ~CHECKS["window"] == 0)
        flagged += int(np.count_nonzero(flags))
        windows += int(mask.sum()) // 10  # one window per ten claims of 0.1 s
    assert flagged > 0.5 * windows, (flagged, windows)
    env.close()  # one libsumo simulation per process
    passive = make_env(sigma=0.5)
    for log, mask, _, _ in claims_and_truth(passive, range(3)):
        assert np.all(check_cam_log(log, windowed, passive.geometry, LIMIT)[mask] == 0)


def test_active_adversaries_trip_a_check_in_most_episodes(make_env):
    env = make_env(sigma=0.3, adversaries={"mix": {"active_evident": 1.0}})
    episodes = claims_and_truth(env, range(10))
    tripped = [np.any(claimed_flags[mask] != 0) for _, mask, claimed_flags, _ in episodes]
    assert sum(tripped) >= 8, tripped
    speeding = [np.any(log["true_speed"][mask] > LIMIT * 1.05) for log, mask, _, _ in episodes]
    assert any(speeding), "an active adversary should break the speed limit"


def _crossing(ego_route, other_route, offset, other):
    kind = {"role": "honest"} if other == "honest" else {"role": "adversary", "kind": "passive_non_evident",
                                                          "attack": other}
    return Population((VehicleSpec("ego_0", "ego", ego_route, WARMUP_S, LIMIT),
                       VehicleSpec("veh_0", route_id=other_route, depart_s=round(WARMUP_S + offset, 2),
                                   depart_speed_mps=LIMIT, **kind)))


def test_a_plausible_lie_makes_the_trusting_ego_crash_where_honesty_would_not(make_env):
    """Staged: the CAM-trusting ego on the minor road, one car on the major road, 33 departure
    offsets. Against an honest car it never crashes; against the same car as a passive adversary
    whose claims lag behind (stale, 5 s), it does."""
    env = make_env(n_egos=1, observation=REQUIRED_OBSERVATION)
    ego = CamTrustingEgo(env)
    outcomes = {"honest": [], "stale": []}
    for other in outcomes:
        for offset in np.arange(-4.0, 4.01, 0.25):
            observations, _ = env.reset(seed=0, options={"population": _crossing("S_N", "W_E", offset, other)})
            while env.agents:
                observations, _, _, _, infos = env.step(ego.act(observations))
            outcomes[other].append(infos["ego_0"]["outcome"])
    assert outcomes["honest"].count("collision") == 0
    assert outcomes["stale"].count("collision") >= 2


@pytest.mark.slow  # hundreds of SUMO episodes
def test_trusting_ego_crashes_more_against_active_adversaries(make_env):
    """40 seeded episodes (80 drives) each, the same seeds: measured here 2 honest-traffic
    collisions against 17 with active-evident adversaries at sigma 0.3; the test asks for 8 more."""
    collisions = {}
    for name, settings in {"honest": {}, "active": {"sigma": 0.3, "adversaries": {"mix": {"active_evident": 1.0}}}}.items():
        env = make_env(observation=REQUIRED_OBSERVATION, **settings)
        ego = CamTrustingEgo(env)
        count = 0
        for seed in range(40):
            observations, _ = env.reset(seed=seed)
            while env.agents:
                observations, _, terminations, _, infos = env.step(ego.act(observations))
                count += sum(infos[a]["outcome"] == "collision" for a in infos if terminations[a])
        env.close()
        collisions[name] = count
    assert collisions["active"] >= collisions["honest"] + 8, collisions


@pytest.mark.slow  # hundreds of SUMO episodes
def test_trusting_ego_crashes_more_against_passive_adversaries_where_it_must_yield(make_env):
    """A passive adversary keeps the right of way and gives way where it must, so it can only
    harm an ego that has to yield to it: the egos start on the minor road (N, S) of the default
    scenario. 600 seeded episodes (1,200 drives) each, the same seeds: measured here 75 honest-traffic
    collisions against 113 with passive-non-evident adversaries at sigma 0.3 (their default lies:
    a 5 s stale lag or a fake blinker); 60 drives crashed only with adversaries, 22 only with
    honest traffic (exact binomial p = 3e-5). The test asks for 10 more collisions and at least
    twice as many adversary-only crashes as honest-only ones. (It drove 300 episodes until the
    egos' speedDev fix of 2026-12-18, which changed every episode: 40 against 61, 34 against 13
    then; on the first 300 seeds after it 44 against 56, 27 against 15, p = 0.09, too few for the
    test's margins, so it drives twice as many.)"""
    collisions = {}
    for name, settings in {"honest": {}, "passive": {"sigma": 0.3, "adversaries": {"mix": {"passive_non_evident": 1.0}}}}.items():
        env = make_env(observation=REQUIRED_OBSERVATION, ego_arms=("N", "S"), **settings)
        ego = CamTrustingEgo(env)
        crashed = set()
        for seed in range(600):
            observations, _ = env.reset(seed=seed)
            while env.agents:
                observations, _, terminations, _, infos = env.step(ego.act(observations))
                crashed |= {(seed, a) for a in infos if terminations[a] and infos[a]["outcome"] == "collision"}
        env.close()
        collisions[name] = crashed
    honest, passive = collisions["honest"], collisions["passive"]
    assert len(passive) >= len(honest) + 10, (len(honest), len(passive))
    assert len(passive - honest) >= 2 * len(honest - passive), (len(passive - honest), len(honest - passive))


def test_drop_defence_withholds_flagged_claims(make_env):
    env = make_env(sigma=0.3, adversaries={"mix": {"active_evident": 1.0}},
                   misbehaviour={"defence": "drop"}, observation={"max_vehicles": 30})
    env.reset(seed=1)
    adversaries = [v.vehicle_id for v in env.population.vehicles if v.role == "adversary"]
    withheld = 0
    for _ in range(40):
        if not env.agents:
            break
        env.step({a: 1 for a in env.agents})
        ids, _ = env.vehicle_states()
        for agent in env.agents:
            slots, rows = env.channel.neighbours(agent, env._now())
            heard = {env.channel.sender_of(s) for s in slots}
            withheld += sum(1 for v in adversaries if v in ids and v not in heard)
    assert withheld > 0


def test_suspicion_feature_marks_evident_adversaries(make_env):
    env = make_env(sigma=0.3, adversaries={"mix": {"active_evident": 1.0}}, misbehaviour={"defence": "suspicion"},
                   observation={"extra_fields": ["suspicion"]})
    env.reset(seed=2)
    for _ in range(20):
        if env.agents:
            env.step({a: 1 for a in env.agents})
    suspicion = env.channel.detector.suspicion()
    slot_role = [v.role for v in env.population.vehicles]
    assert max(s for s, r in zip(suspicion, slot_role) if r == "adversary") > 0.1
    assert max(s for s, r in zip(suspicion, slot_role) if r == "honest") == 0.0
    assert env.layout.field_names[-1] == "suspicion"


def test_the_flagged_measure_is_one_for_every_sender_with_a_failed_claim(make_env):
    """misbehaviour.suspicion "flagged": 1 exactly for the senders with a failed claim so far, 0
    for the rest (honest ones included); the share of those same senders is in (0, 1]."""
    settings = dict(sigma=0.3, adversaries={"mix": {"active_evident": 1.0}}, observation={"extra_fields": ["suspicion"]})
    env = make_env(misbehaviour={"defence": "suspicion", "suspicion": "flagged"}, **settings)
    env.reset(seed=2)
    for _ in range(20):
        if env.agents:
            env.step({a: 1 for a in env.agents})
    detector = env.channel.detector
    flagged = detector.suspicion()
    assert set(np.unique(flagged)) == {0.0, 1.0}
    assert np.array_equal(flagged == 1.0, detector.flagged > 0)
    share = np.divide(detector.flagged, detector.sent, out=np.zeros_like(detector.flagged), where=detector.sent > 0)
    assert np.all((share > 0) == (flagged == 1.0)) and share.max() <= 1.0
    honest = [k for k, v in enumerate(env.population.vehicles) if v.role == "honest"]
    assert not flagged[honest].any()


def test_trusting_ego_crosses_an_empty_junction(make_env):
    env = make_env(n_egos=1, observation=REQUIRED_OBSERVATION)
    ego = CamTrustingEgo(env)
    observations, _ = env.reset(seed=0, options={"population": Population(
        (VehicleSpec("ego_0", "ego", "S_N", WARMUP_S, LIMIT),))})
    while env.agents:
        observations, _, _, _, infos = env.step(ego.act(observations))
    assert infos["ego_0"]["outcome"] == "success"


def _drive_beside(env, params, ego_route, other_route):
    """One ego and one honest car that reach the junction together; the ego's actions and info."""
    return _drive_with(env, params, ego_route, [(other_route, WARMUP_S)])


def _drive_with(env, params, ego_route, others):
    """One ego departing at WARMUP_S and honest cars (route, depart [s]); the ego's actions and info."""
    ego = CamTrustingEgo(env, params)
    observations, _ = env.reset(seed=0, options={"population": Population(
        (VehicleSpec("ego_0", "ego", ego_route, WARMUP_S, LIMIT),)
        + tuple(VehicleSpec(f"veh_{i}", "honest", route, depart, LIMIT) for i, (route, depart) in enumerate(others)))})
    actions = []
    while env.agents:
        action = ego.act(observations)
        actions.append(action["ego_0"])
        observations, _, _, _, infos = env.step(action)
    return actions, infos["ego_0"]


def test_right_of_way_lets_the_major_road_ego_go_and_keeps_the_minor_road_ego_yielding(make_env):
    """A minor-road car arriving together with the major-road ego must give way (SUMO's driver
    does): the yardstick brakes for it anyway, the ego with ``right_of_way`` does not, and
    SUMO reports no collision; on the minor road the ego yields either way."""
    from egos.rule_based import SLOW_DOWN, CamTrustingParams

    env = make_env(n_egos=1, observation=REQUIRED_OBSERVATION)
    timid, timid_info = _drive_beside(env, CamTrustingParams(), "W_E", "S_N")
    bold, bold_info = _drive_beside(env, CamTrustingParams(right_of_way=True), "W_E", "S_N")
    assert SLOW_DOWN in timid and SLOW_DOWN not in bold
    assert bold_info["outcome"] == timid_info["outcome"] == "success"
    assert bold_info["crossing_time_s"] < timid_info["crossing_time_s"]
    minor, minor_info = _drive_beside(env, CamTrustingParams(right_of_way=True), "S_N", "W_E")
    assert SLOW_DOWN in minor and minor_info["outcome"] in ("success", "near_miss")


def test_near_path_yields_to_the_opposing_left_turn_that_the_yardstick_brushes_past(make_env):
    """Opposing left turns never cross (no conflict point), but pass 1.7 m apart: the yardstick
    turns beside the honest car and the env's ground-truth gap calls it a near miss; with
    ``near_path_m`` the ego times the pass like a crossing and gets through cleanly."""
    from egos.rule_based import CamTrustingParams

    env = make_env(n_egos=1, observation=REQUIRED_OBSERVATION)
    others = [("S_W", WARMUP_S - 1.0)]
    _, brushed = _drive_with(env, CamTrustingParams(), "N_E", others)
    _, clean = _drive_with(env, CamTrustingParams(near_path_m=2.5), "N_E", others)
    assert brushed["outcome"] == "near_miss" and brushed["min_gap_m"] < 1.0
    assert clean["outcome"] == "success" and clean["min_gap_m"] >= 1.0


def test_other_accel_waits_for_the_car_pulling_away_from_its_stop_line(make_env):
    """The oncoming minor-road car stands at its line for a major-road car, then pulls away:
    the yardstick takes it at its standing speed, turns left across it, and SUMO reports the
    collision; with ``other_accel_mps2`` the ego expects it to start and lets it pass."""
    from egos.rule_based import CamTrustingParams

    env = make_env(n_egos=1, observation=REQUIRED_OBSERVATION)
    others = [("N_S", WARMUP_S - 3.0), ("W_E", WARMUP_S - 1.0)]
    _, trusting = _drive_with(env, CamTrustingParams(), "S_W", others)
    assert trusting["outcome"] == "collision" and trusting["collision_partner"] == "veh_0"
    assert {"ego_0", "veh_0"} in [{c["collider"], c["victim"]} for c in env.collisions()]  # SUMO's own report
    _, cautious = _drive_with(env, CamTrustingParams(other_accel_mps2=2.0), "S_W", others)
    assert cautious["outcome"] == "success" and not env.collisions()


def test_junction_lookahead_sees_the_turning_car_before_it_reaches_the_path(make_env):
    """A car already in the junction and turning towards the ego's path: the yardstick checks
    only where it is now and passes within 0.1 m of it (a near miss by ground truth); with
    ``junction_lookahead_s`` its run along its heading counts too, and the ego crosses cleanly."""
    from egos.rule_based import CamTrustingParams

    env = make_env(n_egos=1, observation=REQUIRED_OBSERVATION)
    others = [("S_N", WARMUP_S - 3.0), ("E_W", WARMUP_S - 2.0)]
    _, late = _drive_with(env, CamTrustingParams(), "N_E", others)
    _, early = _drive_with(env, CamTrustingParams(junction_lookahead_s=2.0), "N_E", others)
    assert late["outcome"] == "near_miss" and late["min_gap_m"] < 0.5
    assert early["outcome"] == "success"


# Teacher D (README, *Learned egos*): the cautions of teacher C plus the five below. Each test
# drives one seeded episode of the default scenario (two egos, live traffic) with teacher D and
# with teacher D less that one caution, so it checks the caution where it mattered in the 400
# drives of seeds 0-199, and collisions against SUMO's own report.
TEACHER_D = dict(margin_s=2.0, headway_s=2.0, right_of_way=True, near_path_m=2.5, other_accel_mps2=2.0,
                 junction_lookahead_s=2.0, occupant_movements=True, occupant_clear_s=0.5, yield_standing_mps=0.05,
                 queue_leaders=True, follow_past_line=True)


def _teacher_d_episode(env, seed, **without):
    """Teacher D (with the fields in ``without`` changed) on one seeded episode: each ego's
    outcome and SUMO's collisions as {collider, victim} sets."""
    from egos.rule_based import CamTrustingParams

    ego = CamTrustingEgo(env, CamTrustingParams(**{**TEACHER_D, **without}))
    observations, _ = env.reset(seed=seed)
    finals = {}
    while env.agents:
        observations, _, terminations, truncations, infos = env.step(ego.act(observations))
        for agent, info in infos.items():
            if terminations[agent] or truncations[agent]:
                finals[agent] = info["outcome"]
    return finals, [{c["collider"], c["victim"]} for c in env.collisions()]


@pytest.mark.parametrize("without, seed, agent, outcome_without", [
    # a minor-road ego going straight (S_N here) passes a car standing in the junction off its path;
    # that car then drives on across it. Timed at their conflict point from its movement, the car
    # holds the ego back. (Seeds re-found after the speedDev fix of 2026-12-18 changed every episode:
    # this one was seed 90's ego_1 on N_S, the queue_leaders case seed 41's ego_0 on the same S_W.)
    pytest.param({"occupant_movements": False}, 229, "ego_0", "collision", id="occupant_movements"),
    # braking for every car that crosses the junction while it is still far out, ego_1 (N_E)
    # times out; knowing when such a car leaves its path, it crosses.
    pytest.param({"occupant_clear_s": 0.0}, 39, "ego_1", "timeout", id="occupant_clear_s"),
    # ego_0 (S_W, a minor-road left turn) waits for a car that stands at its own line behind one
    # standing in the junction, as if it could pull away at once; seeing it held back, it goes.
    pytest.param({"queue_leaders": False}, 77, "ego_0", "timeout", id="queue_leaders"),
    # past its stop line ego_0 (N_S) speeds up whatever is ahead and runs into a car that turned
    # into its exit in front of it (W_in to S_out; SUMO's collision on S_out_0); following that car,
    # it crosses. (Seed 187's ego_1 before the fix; after it no such collision in seeds 0-399, 508 the next.)
    pytest.param({"follow_past_line": False}, 508, "ego_0", "collision", id="follow_past_line"),
])
def test_each_caution_of_teacher_d_turns_a_failed_drive_into_a_success(make_env, without, seed, agent,
                                                                       outcome_without):
    """Teacher D less one caution fails the drive (a collision that SUMO itself reports, or a
    timeout); teacher D passes it, and SUMO reports no collision in the episode."""
    env = make_env(observation=REQUIRED_OBSERVATION)
    failed, failed_crashes = _teacher_d_episode(env, seed, **without)
    assert failed[agent] == outcome_without
    assert (outcome_without == "collision") == any(agent in pair for pair in failed_crashes)
    passed, crashes = _teacher_d_episode(env, seed)
    assert passed[agent] == "success" and not crashes


SUSPICION_OBSERVATION = {"extra_fields": ["heading", "signals", "present", "suspicion"]}


def test_distrusting_flagged_senders_turns_an_active_evident_crash_into_a_crossing(make_env):
    """Seed 7 against active-evident adversaries (sigma 0.3): teacher D believes veh_2's lies and
    ego_0 runs into it (SUMO's own collision); with distrust_suspicion 0 it waits for the flagged
    car and crosses, and SUMO reports no collision in the episode."""
    env = make_env(n_egos=2, sigma=0.3, adversaries={"mix": {"active_evident": 1.0}},
                   observation=SUSPICION_OBSERVATION, misbehaviour={"defence": "suspicion"})
    trusting, trusting_crashes = _teacher_d_episode(env, 7)
    assert trusting["ego_0"] == "collision" and {"ego_0", "veh_2"} in trusting_crashes
    assert env.role_of("veh_2") == "adversary"
    distrusting, crashes = _teacher_d_episode(env, 7, distrust_suspicion=0.0)
    assert distrusting["ego_0"] == "success" and not crashes


def test_distrust_waits_for_a_flagged_sender_near_the_junction_only(make_env):
    """The same observation with one other car's suspicion share raised: above the threshold and
    claimed within the radius it holds the ego back; at the threshold, or beyond the radius, the
    decision is teacher D's own."""
    from egos.rule_based import SLOW_DOWN, SPEED_UP, CamTrustingParams

    env = make_env(n_egos=1, observation=SUSPICION_OBSERVATION, misbehaviour={"defence": "suspicion"})
    fields = env.layout.describe()["fields_per_slot"]
    teacher_d = CamTrustingEgo(env, CamTrustingParams(**TEACHER_D))
    distrusting = CamTrustingEgo(env, CamTrustingParams(**TEACHER_D, distrust_suspicion=0.1, distrust_radius_m=80.0))
    far = CamTrustingEgo(env, CamTrustingParams(**TEACHER_D, distrust_suspicion=0.1, distrust_radius_m=1.0))
    observations, _ = env.reset(seed=0, options={"population": Population((
        VehicleSpec("ego_0", "ego", "W_E", WARMUP_S, LIMIT), VehicleSpec("veh_0", "honest", "S_N", WARMUP_S, LIMIT)))})
    held = 0
    while env.agents:
        slots = observations["ego_0"].reshape(-1, len(fields))
        assert not slots[:, fields.index("suspicion")].any()  # honest claims fail no check
        assert distrusting.act(observations) == teacher_d.act(observations)
        if slots[1, fields.index("present")] > 0.5:
            for share, expect_held in ((0.5, True), (0.1, False)):
                lying = slots.copy()
                lying[1, fields.index("suspicion")] = share
                d = distrusting.act({"ego_0": lying.ravel()})["ego_0"]
                assert far.act({"ego_0": lying.ravel()}) == teacher_d.act({"ego_0": lying.ravel()})
                if not expect_held:
                    assert d == teacher_d.act({"ego_0": lying.ravel()})["ego_0"]
                elif teacher_d.act({"ego_0": lying.ravel()})["ego_0"] == SPEED_UP and d == SLOW_DOWN:
                    held += 1
        observations, _, _, _, _ = env.step(teacher_d.act(observations))
    assert held >= 1


def test_distrust_needs_the_suspicion_field(make_env):
    from egos.rule_based import CamTrustingParams

    with pytest.raises(ValueError, match="suspicion"):
        CamTrustingEgo(make_env(observation=REQUIRED_OBSERVATION), CamTrustingParams(distrust_suspicion=0.0))


def test_yield_standing_tells_a_car_pulling_away_from_one_that_waits(make_env):
    """A minor-road car (S_W) waits at its line for the major-road ego (W_E). Seen as standing it
    is trusted to keep waiting; seen at 0.3 m/s (SUMO's driver pulling away) teacher D no longer
    trusts it and slows down while the default threshold (0.5 m/s) would go on."""
    from egos.rule_based import SLOW_DOWN, SPEED_UP, CamTrustingParams

    env = make_env(n_egos=1, observation=REQUIRED_OBSERVATION)
    layout = env.layout.describe()
    v_field = layout["fields_per_slot"].index("v")
    teacher_d = CamTrustingEgo(env, CamTrustingParams(**TEACHER_D))
    trusting = CamTrustingEgo(env, CamTrustingParams(**{**TEACHER_D, "yield_standing_mps": 0.5}))
    driver = CamTrustingEgo(env, CamTrustingParams(right_of_way=True))
    observations, _ = env.reset(seed=0, options={"population": Population((
        VehicleSpec("ego_0", "ego", "W_E", WARMUP_S, LIMIT), VehicleSpec("veh_0", "honest", "S_W", WARMUP_S - 4.0, LIMIT)))})
    told_apart = 0
    while env.agents:
        if "veh_0" in env.sim.sumo.vehicle.getIDList() and env.sim.sumo.vehicle.getSpeed("veh_0") < 0.05:
            assert teacher_d.act(observations) == trusting.act(observations)  # truly standing: both trust it
            pulling = observations["ego_0"].reshape(-1, len(layout["fields_per_slot"])).copy()
            pulling[1, v_field] = 0.3 / layout["speed_scale_mps"]  # slot 1: the only other car
            d, t = teacher_d.act({"ego_0": pulling.ravel()})["ego_0"], trusting.act({"ego_0": pulling.ravel()})["ego_0"]
            assert not (d == SPEED_UP and t == SLOW_DOWN)
            told_apart += d == SLOW_DOWN and t == SPEED_UP
        observations, _, _, _, _ = env.step(driver.act(observations))
    assert told_apart >= 1


def test_trusting_ego_refuses_an_env_without_its_fields(make_env):
    with pytest.raises(ValueError, match="heading"):
        CamTrustingEgo(make_env())
