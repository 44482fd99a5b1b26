"""The CAM channel: range, loss, latency, expiry, the falsification hook and the log."""
from __future__ import annotations

import numpy as np
import pytest

from arena.cam import CAM_FIELDS, CamChannel
from arena.config import ChannelConfig

STEP = 0.1


def state_row(x, y, speed=10.0, heading=90.0, accel=0.0, signals=0):
    return [x, y, speed, heading, accel, signals]


def make_channel(**config):
    channel = CamChannel(ChannelConfig(**config), STEP)
    ids = ["rx", "near", "far"]
    channel.reset(np.random.default_rng(0), ids)
    channel.add_receiver("rx")
    return channel, ids


def send(channel, ids, step, positions):
    state = np.array([state_row(x, y) for x, y in positions], float)
    channel.step(step, round(step * STEP, 6), ids, np.arange(len(ids)), state)


def heard(channel, now):
    slots, rows = channel.neighbours("rx", now)
    return {channel.sender_of(s): row for s, row in zip(slots, rows)}


def test_range_limits_who_is_heard():
    channel, ids = make_channel(range_m=100.0)
    send(channel, ids, 1, [(0, 0), (99, 0), (101, 0)])
    got = heard(channel, 0.1)
    assert set(got) == {"near"}  # the receiver never hears itself; 'far' is out of range
    assert got["near"][1] == 99.0


def test_loss_drops_about_the_configured_share():
    channel, ids = make_channel(loss_prob=0.3, timeout_s=0.05)
    received = 0
    steps = 2000
    for step in range(1, steps + 1):
        send(channel, ids, step, [(0, 0), (10, 0), (20, 0)])
        received += len(heard(channel, round(step * STEP, 6)))
    share = received / (2 * steps)
    assert share == pytest.approx(0.7, abs=0.03)


def test_latency_delays_delivery_by_whole_steps():
    channel, ids = make_channel(latency_s=0.3)
    send(channel, ids, 1, [(0, 0), (10, 0), (20, 0)])
    assert heard(channel, 0.1) == {}
    send(channel, ids, 2, [(0, 0), (11, 0), (21, 0)])
    send(channel, ids, 3, [(0, 0), (12, 0), (22, 0)])
    assert heard(channel, 0.3) == {}
    send(channel, ids, 4, [(0, 0), (13, 0), (23, 0)])
    got = heard(channel, 0.4)
    assert got["near"][1] == 10.0 and got["near"][0] == pytest.approx(0.1)  # the message sent at step 1


def test_unheard_senders_expire():
    channel, ids = make_channel(timeout_s=1.0)
    send(channel, ids, 1, [(0, 0), (10, 0), (20, 0)])
    assert set(heard(channel, 1.05)) == {"near", "far"}
    assert heard(channel, 1.2) == {}


def test_rate_below_step_sends_once_per_period():
    channel, ids = make_channel(rate_hz=2.0, timeout_s=10.0)
    for step in range(1, 21):
        send(channel, ids, step, [(0, 0), (10, 0), (20, 0)])
    log = channel.log()
    per_sender = {s: int(np.sum(log["sender"] == s)) for s in ids}
    assert per_sender == {"rx": 4, "near": 4, "far": 4}  # 2 s at 2 Hz


def test_hook_falsifies_claims_and_log_keeps_both():
    channel, ids = make_channel()
    seen = []

    def hook(cam, rng):
        seen.append(cam.copy())
        cam[CAM_FIELDS.index("speed")] = 0.0  # claims to stand still (an eventual-stop lie)
        return cam

    channel.set_hook("near", hook)
    send(channel, ids, 1, [(0, 0), (10, 0), (20, 0)])
    assert heard(channel, 0.1)["near"][CAM_FIELDS.index("speed")] == 0.0
    assert heard(channel, 0.1)["far"][CAM_FIELDS.index("speed")] == 10.0
    log = channel.log()
    near = log["sender"] == "near"
    assert log["true_speed"][near][0] == 10.0 and log["claimed_speed"][near][0] == 0.0
    assert seen[0][CAM_FIELDS.index("speed")] == 10.0  # the hook saw the truth
    channel.set_hook("near", None)
    send(channel, ids, 2, [(0, 0), (10, 0), (20, 0)])
    assert heard(channel, 0.2)["near"][CAM_FIELDS.index("speed")] == 10.0
