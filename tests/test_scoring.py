"""The drive-test score of eq. 6 and its near-miss value a."""
from __future__ import annotations

import math

import pytest

from arena.config import NearMissConfig
from arena.scoring import closeness, drive_test_score, near_miss_score

T = NearMissConfig()  # TTC 1.5 s, gap 1.0 m, floor 0.1


def test_collision_and_timeout_score_zero_success_one():
    assert drive_test_score(True, True, {"v": (0.1, 0.0)}, T) == ("collision", 0.0)
    assert drive_test_score(False, False, {}, T) == ("timeout", 0.0)
    assert drive_test_score(False, True, {"v": (math.inf, 5.0), "w": (2.0, 1.2)}, T) == ("success", 1.0)


def test_closeness_reference_values():
    assert closeness(math.inf, 5.0, T) == 0.0
    assert closeness(0.75, 5.0, T) == pytest.approx(0.5)     # half the TTC threshold
    assert closeness(math.inf, 0.25, T) == pytest.approx(0.75)  # a quarter of the gap threshold
    assert closeness(0.75, 0.25, T) == pytest.approx(0.75)   # the worse of the two
    assert closeness(0.0, 0.0, T) == 1.0


def test_near_miss_value_reference():
    # one vehicle with closeness 0.5: a = 1 - 0.9 * 0.5
    assert near_miss_score([0.5], T) == pytest.approx(0.55)
    # two with 0.5 each: severity 1 - 0.25 = 0.75, a = 1 - 0.9 * 0.75
    assert near_miss_score([0.5, 0.5], T) == pytest.approx(0.325)


def test_near_miss_is_strictly_inside_and_falls_with_closeness_and_count():
    outcome, a_far = drive_test_score(False, True, {"v": (1.4, 3.0)}, T)
    _, a_close = drive_test_score(False, True, {"v": (0.3, 3.0)}, T)
    _, a_touch = drive_test_score(False, True, {"v": (0.0, 0.0)}, T)
    _, a_two = drive_test_score(False, True, {"v": (0.3, 3.0), "w": (0.3, 3.0)}, T)
    assert outcome == "near_miss"
    assert 0.0 < a_touch < a_two < a_close < a_far < 1.0
    assert a_touch == pytest.approx(T.min_score)


def test_score_is_continuous_at_the_threshold():
    _, just_inside = drive_test_score(False, True, {"v": (1.4999, math.inf)}, T)
    assert just_inside == pytest.approx(1.0, abs=1e-3)
