"""Bad input: each gives one clear error that names the field, and leaves no SUMO behind."""
from __future__ import annotations

import libsumo
import pytest

import arena
from arena.config import ConfigError, EnvConfig, config_from_dict


@pytest.mark.parametrize("sigma", [-0.1, 1.5, 2])
def test_sigma_outside_unit_interval(sigma):
    with pytest.raises(ConfigError, match=r"sigma: .*\[0, 1\]"):
        arena.parallel_env(sigma=sigma)
    assert not libsumo.simulation.isLoaded()


def test_unknown_adversary_kind():
    with pytest.raises(ConfigError, match=r"adversaries.mix: unknown adversary kind 'sneaky'; known: \['active_evident'"):
        arena.parallel_env(sigma=0.3, adversaries={"mix": {"sneaky": 1.0}})


def test_unknown_cam_attack():
    with pytest.raises(ConfigError, match="adversaries.attacks: unknown CAM attack 'teleport'"):
        arena.parallel_env(sigma=0.3, adversaries={"attacks": {"passive_non_evident": {"teleport": 1.0}}})


def test_bad_attack_parameter_names_the_field():
    with pytest.raises(ConfigError, match="adversaries.attack_params.stale.delay: unknown config key"):
        arena.parallel_env(sigma=0.3, adversaries={"attack_params": {"stale": {"delay": 2.0}}})


def test_passive_adversaries_refuse_implausible_attacks():
    with pytest.raises(ConfigError, match="random_pos_offset.*makes implausible claims"):
        arena.parallel_env(sigma=0.3, adversaries={"attacks": {"passive_non_evident": {"random_pos_offset": 1.0}}})


def test_suspicion_field_needs_the_suspicion_defence():
    with pytest.raises(ConfigError, match="suspicion"):
        arena.parallel_env(observation={"extra_fields": ["suspicion"]})


def test_unknown_key_suggests_the_right_one():
    with pytest.raises(ConfigError, match=r"sigmaa: unknown config key; did you mean 'sigma'\?"):
        arena.parallel_env(sigmaa=0.1)


def test_unknown_nested_key():
    with pytest.raises(ConfigError, match=r"channel\.loss: unknown config key; did you mean 'loss_prob'"):
        arena.parallel_env(channel={"loss": 0.1})


def test_wrong_type_names_the_field():
    with pytest.raises(ConfigError, match="n_egos: expected an integer"):
        arena.parallel_env(n_egos="2")


def test_unknown_scenario_lists_known_ones():
    with pytest.raises(ValueError, match="unknown scenario 'nowhere'.*cross_priority"):
        arena.parallel_env(scenario="nowhere")


@pytest.mark.parametrize("settings, field", [
    ({"channel": {"loss_prob": 1.2}}, "channel.loss_prob"),
    ({"decision_interval_s": 0.25}, "decision_interval_s"),
    ({"n_egos": 5}, "n_egos"),
    ({"observation": {"extra_fields": ["colour"]}}, "observation.extra_fields"),
    ({"near_miss": {"min_score": 1.0}}, "near_miss.min_score"),
    ({"backend": "sumo"}, "backend"),
    ({"gui": True}, "gui"),
    ({"ego_arms": ["N"]}, "ego_arms"),
    ({"ego_arms": ["N", "N"]}, "ego_arms"),
    ({"misbehaviour": {"consistency_window_s": -1.0}}, "misbehaviour.consistency_window_s"),
    ({"misbehaviour": {"suspicion": "count"}}, "misbehaviour.suspicion"),
])
def test_out_of_range_values_name_their_field(settings, field):
    with pytest.raises(ConfigError, match=f"^{field}: "):
        config_from_dict(EnvConfig, settings)


def test_zone_larger_than_the_approach():
    with pytest.raises(ConfigError, match="zone_radius_m: 250.0 m leaves no approach"):
        arena.parallel_env(zone_radius_m=250.0)


def test_ego_arms_must_be_arms_of_the_scenario():
    with pytest.raises(ConfigError, match=r"ego_arms: \['Q'\] are not arms of scenario 'cross_priority'"):
        arena.parallel_env(ego_arms=["N", "Q"])


def test_bad_render_mode():
    with pytest.raises(ConfigError, match="render_mode"):
        arena.parallel_env(render_mode="human")


def test_config_round_trips_through_plain_data():
    config = arena.make_config(n_egos=3, channel={"loss_prob": 0.1}, observation={"extra_fields": ["present"]})
    assert config_from_dict(EnvConfig, arena.config_to_dict(config)) == config


def test_config_drift_names_each_changed_field_by_its_path_and_fills_missing_ones_with_defaults():
    """What a resumed run compares its folder's config.json with: nested fields by dotted path, with
    both values; a field the stored config lacks (added to the code since) at its default; a key the
    code no longer has is a difference; fields under a resource prefix may differ."""
    from arena.config import config_drift

    config = arena.make_config(sigma=0.3, channel={"loss_prob": 0.1})
    stored = arena.config_to_dict(config)
    assert config_drift(stored, config) == []
    del stored["channel"]["latency_s"], stored["warmup_s"]  # written before these fields existed
    assert config_drift(stored, config) == []
    stored["channel"]["loss_prob"], stored["removed_since"] = 0.2, 1
    assert config_drift(stored, config) == [("channel.loss_prob", 0.2, 0.1), ("removed_since", 1, None)]
    assert config_drift(stored, config, resources=("channel.", "removed")) == []
    assert config_drift({**arena.config_to_dict(config), "adversaries": {"mix": {"active_evident": 1.0}}},
                        config) == [("adversaries.mix", {"active_evident": 1.0}, config.adversaries.mix)]  # one value


def test_dotted_overrides_never_write_into_a_section_the_caller_passed():
    """``load_config_file`` with a section and a dotted key into it: the config has both, and the
    caller's own dict is left as it was (it is often a module constant shared by many calls)."""
    from arena.config import load_config_file

    channel = {"loss_prob": 0.1}
    config = load_config_file(EnvConfig, None, {"channel": channel, "channel.latency_s": 0.2})
    assert (config.channel.loss_prob, config.channel.latency_s) == (0.1, 0.2)
    assert channel == {"loss_prob": 0.1}
