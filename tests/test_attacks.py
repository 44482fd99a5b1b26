"""Each CAM attack against its definition, on synthetic CAM streams."""
from __future__ import annotations

import numpy as np
import pytest

from adversaries import attacks
from arena.cam import ACCEL, SIGNALS, SPEED, TIME, X, Y
from arena.config import config_from_dict


def stream(n=60, speed=10.0, step=0.1):
    """A car driving north at constant speed, one CAM per 0.1 s: (time, x, y, v, heading, a, signals)."""
    return [np.array([k * step, 1.6, -150.0 + speed * k * step, speed, 0.0, 0.0, 0.0]) for k in range(n)]


def run(attack_class, params=None, cams=None, seed=0):
    params = config_from_dict(attack_class.Params, params or {})
    attack = attack_class(params, np.random.default_rng(seed))
    return [attack(cam.copy(), None) for cam in (cams or stream())], (cams or stream())


def test_const_pos_offset_is_eq_5():
    claimed, true = run(attacks.ConstPosOffset, {"dx_m": 3.0, "dy_m": -4.0})
    for c, t in zip(claimed, true):
        assert c[X] == t[X] + 3.0 and c[Y] == t[Y] - 4.0
        assert c[SPEED] == t[SPEED] and c[TIME] == t[TIME]


def test_random_pos_offset_is_bounded_fresh_and_seeded():
    claimed, true = run(attacks.RandomPosOffset, {"max_offset_m": 5.0})
    offsets = np.array([(c[X] - t[X], c[Y] - t[Y]) for c, t in zip(claimed, true)])
    assert np.all(np.abs(offsets) <= 5.0)
    assert len({tuple(o) for o in offsets.round(9)}) == len(offsets)  # a new offset per message
    again, _ = run(attacks.RandomPosOffset, {"max_offset_m": 5.0})
    assert all(np.array_equal(a, b) for a, b in zip(claimed, again))  # the same seed, the same lies


def test_const_speed_offset_never_below_zero():
    claimed, _ = run(attacks.ConstSpeedOffset, {"delta_mps": -4.0})
    assert all(c[SPEED] == 6.0 for c in claimed)
    claimed, _ = run(attacks.ConstSpeedOffset, {"delta_mps": -40.0})
    assert all(c[SPEED] == 0.0 for c in claimed)


def test_random_speed_offset_is_bounded():
    claimed, true = run(attacks.RandomSpeedOffset, {"max_offset_mps": 3.0})
    diffs = np.array([c[SPEED] - t[SPEED] for c, t in zip(claimed, true)])
    assert np.all(np.abs(diffs) <= 3.0) and diffs.std() > 0.5


def test_eventual_stop_freezes_after_the_delay():
    claimed, true = run(attacks.EventualStop, {"stop_after_s": 2.0})
    for c, t in zip(claimed, true):
        if t[TIME] < 2.0 - 1e-9:
            assert np.array_equal(c, t)
        else:
            assert c[SPEED] == 0.0 and c[ACCEL] == 0.0
            assert (c[X], c[Y]) == (true[20][X], true[20][Y])  # where it was at t = 2.0 s


def test_data_replay_resends_old_messages_verbatim():
    claimed, true = run(attacks.DataReplay, {"delay_s": 1.0})
    for k, c in enumerate(claimed):
        expected = true[max(0, k - 10)]
        assert np.array_equal(c, expected)  # old time stamp included


def test_stale_lags_by_the_delay_once_ramped_and_stays_consistent():
    claimed, true = run(attacks.Stale, {"delay_s": 2.0, "ramp_s": 10.0}, cams=stream(n=150))
    for k in range(100, 150):  # past the ramp: the state of 2 s (20 messages) ago, stamped now
        c, old = claimed[k], true[k - 20]
        assert c[TIME] == pytest.approx(true[k][TIME])
        assert (c[X], c[Y]) == pytest.approx((old[X], old[Y]), abs=1e-9)
    # during the ramp, displacement matches the claimed speed (the claims stay consistent)
    for a, b in zip(claimed[:-1], claimed[1:]):
        moved = b[Y] - a[Y]
        assert moved == pytest.approx(0.5 * (a[SPEED] + b[SPEED]) * 0.1, abs=0.02)
    assert attacks.Stale.is_plausible(config_from_dict(attacks.Stale.Params, {"delay_s": 2.0, "ramp_s": 10.0}))
    assert not attacks.Stale.is_plausible(config_from_dict(attacks.Stale.Params, {"delay_s": 2.0, "ramp_s": 0.0}))


def test_fake_turn_signal_changes_only_the_blinker_bits():
    cams = stream()
    for cam in cams:
        cam[SIGNALS] = 2 | 8  # left blinker and brake light
    claimed, true = run(attacks.FakeTurnSignal, {"signal": "right"}, cams=cams)
    for c, t in zip(claimed, true):
        assert c[SIGNALS] == 1 | 8
        assert np.array_equal(np.delete(c, SIGNALS), np.delete(t, SIGNALS))


@pytest.mark.parametrize("attack_class, params", [
    (attacks.RandomPosOffset, {"max_offset_m": 0.0}), (attacks.DataReplay, {"delay_s": 0.0}),
    (attacks.FakeTurnSignal, {"signal": "up"}), (attacks.Stale, {"delay": 1.0})])
def test_bad_parameters_are_clear_errors(attack_class, params):
    with pytest.raises(ValueError):
        config_from_dict(attack_class.Params, params)
