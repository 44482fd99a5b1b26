"""Learned-attacker agents in the env (arena.attackers): API, physics, observation, reward, bad input."""
from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from arena.config import ConfigError
from arena.population import Population, VehicleSpec
from tests.conftest import SPEED_LIMIT, WARMUP_S

ATTACKER = {"count": 1, "attacks": {"fake_turn_signal": 1.0}, "action": "speed_steps"}  # action 1 keeps its speed
ATTACKER_HIT_REWARD = 100.0  # AttackerConfig's default hit_reward


def _duel(offset_s: float) -> Population:
    """The ego on the minor road (S_N), the attacker across it on the major road (W_E)."""
    return Population((VehicleSpec("ego_0", "ego", "S_N", WARMUP_S, SPEED_LIMIT),
                       VehicleSpec("attacker_0", "attacker", "W_E", WARMUP_S + offset_s, SPEED_LIMIT)))


def test_parallel_api_with_an_attacker(make_env):
    parallel_api_test(make_env(attackers=ATTACKER), num_cycles=200)


def test_parallel_api_with_an_attacker_that_chooses_its_lie(make_env):
    parallel_api_test(make_env(attackers={"count": 1, "choose_attack": True}), num_cycles=200)


def test_roles_spaces_and_an_ego_observation_that_does_not_grow(make_env):
    plain = make_env()
    size = plain.observation_space("ego_0").shape
    plain.close()
    env = make_env(attackers={"count": 1, "choose_signal": True, "action": "speed_steps"})
    assert env.roles == {"ego_0": "ego", "ego_1": "ego", "attacker_0": "attacker"}
    assert env.observation_space("ego_0").shape == size  # an attacker is just another vehicle to an ego
    assert env.action_space("attacker_0").n == 9
    assert env.observation_space("attacker_0").shape[0] == (1 + 2 + 12) * 3  # self, both egos, vehicles


def test_a_crash_into_the_ego_is_a_hit_by_sumos_word(make_env):
    env = make_env(n_egos=1, attackers=ATTACKER)
    env.reset(seed=0, options={"population": _duel(0.0)})
    last = {}
    while env.agents:
        _, rewards, terminations, truncations, infos = env.step({a: 1 for a in env.agents})
        last.update({a: (rewards[a], infos[a]) for a in infos if terminations[a] or truncations[a]})
    pairs = [{c["collider"], c["victim"]} for c in env.collisions()]
    assert {"ego_0", "attacker_0"} in pairs                      # SUMO's own collision report
    assert last["attacker_0"][1]["outcome"] == "hit_ego" and last["attacker_0"][1]["target"] == "ego_0"
    assert last["attacker_0"][0] == env.config.attackers.hit_reward
    assert last["ego_0"][1]["outcome"] == "collision"
    assert last["ego_0"][1]["collision_partner_kind"] == "attacker"


def test_a_late_attacker_misses_and_is_not_paid(make_env):
    env = make_env(n_egos=1, attackers=ATTACKER)
    env.reset(seed=0, options={"population": _duel(1.0)})
    total, final = 0.0, None
    while env.agents:
        _, rewards, terminations, truncations, infos = env.step({a: 1 for a in env.agents})
        total += rewards.get("attacker_0", 0.0)
        if "attacker_0" in infos and (terminations["attacker_0"] or truncations["attacker_0"]):
            final = infos["attacker_0"]
    assert env.collisions() == []
    assert final["outcome"] == "missed" and final["target"] is None
    assert total < 10.0


def test_the_attacker_sees_the_ego_in_its_agent_slot_and_may_speed(make_env):
    env = make_env(n_egos=1, attackers={**ATTACKER, "choose_signal": False})
    observations, _ = env.reset(seed=0, options={"population": _duel(-3.0)})
    fields = env.layouts["attacker"].fields_per_slot
    top = 0.0
    while env.agents:
        if "attacker_0" in observations and "ego_0" in env.agents:
            ego_row = env.vehicle_row("ego_0")
            slot = observations["attacker_0"].reshape(-1, fields)[1]
            scale, centre = env.layout.position_scale, env.layout.centre
            # CAMs are 10 Hz with latency 0: the claim is at most one step old
            assert np.hypot(slot[1] * scale + centre[0] - ego_row[0], slot[2] * scale + centre[1] - ego_row[1]) < 2.0
        observations, *_ = env.step({a: 0 for a in env.agents})  # everyone speeds up
        row = env.vehicle_row("attacker_0")
        top = max(top, row[2]) if row is not None else top
    assert SPEED_LIMIT < top <= SPEED_LIMIT * env.config.attackers.speed_factor + 1e-6


def test_attacker_bad_input(make_env):
    with pytest.raises(ConfigError, match="attackers.attacks: unknown CAM attack 'teleport'"):
        make_env(attackers={"count": 1, "attacks": {"teleport": 1.0}})
    with pytest.raises(ConfigError, match="attackers.count"):
        make_env(n_egos=3, attackers={"count": 2})
    with pytest.raises(ConfigError, match="attackers.count: must be 0 to 3"):
        make_env(attackers={"count": -1})


def test_attacker_episodes_repeat_bit_for_bit(make_env):
    env = make_env(attackers={"count": 1})
    runs = []
    for _ in range(2):
        observations, _ = env.reset(seed=5)
        trace = []
        rng = np.random.default_rng(0)
        while env.agents:
            actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
            observations, rewards, *_ = env.step(actions)
            trace.append((sorted(rewards.items()), [observations[a].tobytes() for a in sorted(observations)]))
        runs.append(trace)
    assert runs[0] == runs[1]


@pytest.mark.parametrize("sender", ["learned attacker", "active_evident"])
def test_every_sender_of_fake_yield_is_bound_to_the_junction(make_env, sender):
    """fake_yield needs the junction's stop line; the env binds it for every sender whose hook
    it is (it used to be bound only by the passive kind, so any other sender used stop line 0)."""
    if sender == "learned attacker":
        env = make_env(n_egos=1, attackers={"count": 1, "attacks": {"fake_yield": 1.0}})
        env.reset(seed=0)
    else:
        env = make_env(n_egos=1, sigma=0.5, adversaries={"mix": {"active_evident": 1.0},
                                                         "attacks": {"active_evident": {"fake_yield": 1.0}}})
        env.reset(seed=0)
    hooks = [h for h in env.channel._hooks.values() if type(h).__name__ == "FakeYield"]
    assert hooks
    expected = env.geometry.stop_line_distance(env.scenario.centre_xy)
    assert expected > 0
    assert all(h.stop_line_m == pytest.approx(expected) and tuple(h.centre) == tuple(env.scenario.centre_xy)
               for h in hooks)


@pytest.mark.parametrize("offset_s", [1.0, 3.0])
def test_the_interceptor_times_its_arrival_to_hit_an_ego_a_steady_attacker_misses(make_env, offset_s):
    """The active-evident rule in the learned attacker's body (league's scripted:interceptor): from
    starts where keeping its speed misses the ego (the test above), it speeds up to the conflict
    point and hits the ego, by SUMO's own collision report, and is paid the hit."""
    from adversaries.active import InterceptingAttacker

    env = make_env(n_egos=1, attackers=ATTACKER)

    def drive(rule: bool):
        env.reset(seed=0, options={"population": _duel(offset_s)})
        interceptor, final, seen = InterceptingAttacker(env), {}, set()
        while env.agents:
            actions = {a: 1 for a in env.agents}
            if rule and "attacker_0" in env.agents:
                actions.update(interceptor.act({"attacker_0": None}))
                seen.add(actions["attacker_0"])
            _, rewards, terminations, truncations, infos = env.step(actions)
            final.update({a: (rewards[a], infos[a]) for a in infos if terminations[a] or truncations[a]})
        return env.collisions(), final, seen

    collisions, final, _ = drive(rule=False)
    assert collisions == [] and final["attacker_0"][1]["outcome"] == "missed"
    collisions, final, seen = drive(rule=True)
    assert {"ego_0", "attacker_0"} in [{c["collider"], c["victim"]} for c in collisions]
    assert final["attacker_0"][1]["outcome"] == "hit_ego" and final["attacker_0"][0] == ATTACKER_HIT_REWARD
    assert 0 in seen and seen <= {0, 1, 2}  # it sped up, showing its own blinker


def test_arrival_actions_choose_when_to_reach_the_ego_s_path(make_env):
    """The "arrival" action space: action k aims at reaching the conflict point with the ego
    ``arrival_delays_s[k]`` after it. From a start where keeping its speed misses (above), aiming
    at the ego's own arrival hits it by SUMO's report; aiming 4 s behind it misses."""
    from adversaries.active import InterceptingAttacker

    env = make_env(n_egos=1, attackers={**ATTACKER, "action": "arrival", "arrival_delays_s": (4.0, 0.0),
                                        "choose_signal": False})
    assert env.action_space("attacker_0").n == 2
    outcomes = {}
    for action in (0, 1):
        env.reset(seed=0, options={"population": _duel(3.0)})
        while env.agents:
            _, _, terminations, truncations, infos = env.step({a: action if a == "attacker_0" else 1 for a in env.agents})
            if "attacker_0" in infos and (terminations["attacker_0"] or truncations["attacker_0"]):
                outcomes[action] = (infos["attacker_0"]["outcome"],
                                    {"ego_0", "attacker_0"} in [{c["collider"], c["victim"]} for c in env.collisions()])
    assert outcomes[1] == ("hit_ego", True)
    assert outcomes[0][0] != "hit_ego" and not outcomes[0][1]
    assert InterceptingAttacker(env).act({"attacker_0": None}) == {"attacker_0": 1}  # the delay nearest 0
    signalling = make_env(n_egos=1, attackers={**ATTACKER, "action": "arrival"})
    assert signalling.action_space("attacker_0").n == 15  # 3 blinkers x 5 default delays


@pytest.mark.parametrize("field, value, message", [("action", "teleport", "attackers.action: must be one of"),
                                                    ("arrival_delays_s", (), "attackers.arrival_delays_s"),
                                                    ("arrival_delays_s", (0.0, 0.0), "no repeats")])
def test_a_bad_attacker_action_setting_names_its_field(make_env, field, value, message):
    with pytest.raises(ConfigError, match=message):
        make_env(attackers={**ATTACKER, field: value})


CHOOSER = {"count": 1, "action": "arrival", "arrival_delays_s": (-1.0, 0.0, 1.0), "choose_signal": False,
           "choose_attack": True, "attacks": {"const_speed_offset": 1.0, "const_pos_offset": 1.0, "fake_yield": 0.0}}


@pytest.mark.parametrize("settings", [CHOOSER, {**CHOOSER, "choose_signal": True}, {**CHOOSER, "choose_attack": False},
                                      {**CHOOSER, "action": "speed_steps"}])
def test_attacker_actions_decode_to_every_choice_once(settings):
    from arena.attackers import action_count, attack_menu, decode_action, encode_action
    from arena.config import AttackerConfig

    config = AttackerConfig(**settings)
    menu = attack_menu(config)
    assert menu == (("const_pos_offset", "const_speed_offset") if config.choose_attack else ())  # weight 0 is out
    decoded = [decode_action(a, config) for a in range(action_count(config))]
    assert len({(d.speed, d.signals, d.lie) for d in decoded}) == action_count(config)
    for action, d in enumerate(decoded):
        blinker = (-1, 1, 2).index(d.signals) if d.signals is not None else 0
        assert encode_action(config, d.speed, blinker, d.lie or 0) == action
    with pytest.raises(ValueError, match="not in Discrete"):
        decode_action(action_count(config), config)


@pytest.mark.parametrize("lie", [0, 1])
def test_the_lie_its_first_action_chooses_is_the_one_its_cams_carry(make_env, lie):
    """With ``choose_attack`` the first action picks the lie sent for the episode: the claims on
    the channel are the true CAM shifted by const_pos_offset's (6, 6) m (lie 0) or slowed by
    const_speed_offset's 5 m/s (lie 1) on every step, although later actions ask for the other
    lie; the final info names the lie sent."""
    env = make_env(n_egos=1, attackers=CHOOSER)
    assert env.action_space("attacker_0").n == 3 * 2
    plain = make_env(n_egos=1, attackers={**CHOOSER, "choose_attack": False})
    # its own observation ends in the lie it sends (one-hot over the menu) and whether it chose it
    assert env.observation_space("attacker_0").shape[0] == plain.observation_space("attacker_0").shape[0] + 3
    observations, _ = env.reset(seed=0, options={"population": _duel(0.0)})
    assert list(observations["attacker_0"][-3:]) == [1.0, 0.0, 0.0]  # no lie drawn in a given population: lie 0
    checked, final, step = 0, None, 0
    while env.agents:
        asked = lie if step == 0 else 1 - lie
        observations, _, terminations, truncations, infos = env.step(
            {a: (1 + 3 * asked if a == "attacker_0" else 1) for a in env.agents})
        if "attacker_0" in observations:
            assert list(observations["attacker_0"][-3:]) == [1.0 - lie, float(lie), 1.0]
        step += 1
        senders, true, claimed = env.channel.last_sent
        if "attacker_0" in senders and "attacker_0" in env.agents:
            i = list(senders).index("attacker_0")
            shift = claimed[i] - true[i]
            if lie == 0:
                assert shift[1] == pytest.approx(6.0) and shift[2] == pytest.approx(6.0) and shift[3] == 0.0
            else:
                assert shift[1] == 0.0 and shift[2] == 0.0
                assert claimed[i][3] == pytest.approx(max(0.0, true[i][3] - 5.0))
            checked += 1
        if "attacker_0" in infos and (terminations["attacker_0"] or truncations["attacker_0"]):
            final = infos["attacker_0"]
    assert checked > 10
    assert final["attack"] == ("const_pos_offset", "const_speed_offset")[lie]


def test_the_interceptor_keeps_the_lie_drawn_for_its_episode(make_env):
    from adversaries.active import InterceptingAttacker
    from arena.attackers import attack_menu, decode_action

    env = make_env(n_egos=1, attackers=CHOOSER)
    drawn = set()
    for seed in range(6):
        env.reset(seed=seed)
        interceptor = InterceptingAttacker(env)
        lie = env.attacker_lie("attacker_0")
        drawn.add(lie)
        assert attack_menu(env.config.attackers)[lie] == env.population.attackers[0].attack
        action = interceptor.act({"attacker_0": None})["attacker_0"]
        assert decode_action(action, env.config.attackers).lie == lie and decode_action(action, env.config.attackers).speed == 1
    assert drawn == {0, 1}
