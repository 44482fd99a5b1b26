"""The analysis scripts under scripts/: they run on a small input and refuse a wrong one."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import suspicion_false_alarms  # noqa: E402  (the scripts are not a package)


def test_false_alarms_counts_every_ego_drive_and_refuses_an_observation_without_the_field(tmp_path):
    settings = json.loads((ROOT / "configs" / "league_suspicion.json").read_text())["env"]
    result = suspicion_false_alarms.false_alarms(settings, [100000, 100001])
    assert result["drives"] == 2 * settings["n_egos"]
    assert 0 <= result["flagged_drives"] <= result["drives"]
    assert 0 <= result["flagged_decisions"] <= result["decisions"] and result["decisions"] > 10 * result["drives"]
    assert set(result["flagged_cams"]) == {"egos", "others"} and min(result["flagged_cams"].values()) >= 0
    # no sender lies at sigma 0, and since the egos' speedDev 0 no honest sender fails a check (L17)
    assert result["flagged_drives"] == result["flagged_decisions"] == sum(result["flagged_cams"].values()) == 0
    plain = json.loads((ROOT / "configs" / "league_plain.json").read_text())
    (tmp_path / "plain.json").write_text(json.dumps(plain))
    with pytest.raises(SystemExit, match="no suspicion field"):
        suspicion_false_alarms.main(["--config", str(tmp_path / "plain.json"), "--episodes", "1"])


def test_committed_league_assessments_recompute_from_their_records(tmp_path):
    import assessment_tables

    folders = sorted(str(p.parent.parent) for p in (ROOT / "results").glob("league_*/*/assessment/summarize.json"))
    assert folders, "results/ holds league assessments"
    assert assessment_tables.main(["--check", *folders]) == 0
    with pytest.raises(SystemExit, match="no assessment/summarize.json"):
        assessment_tables.main([str(tmp_path)])


def test_outcome_shares_sum_to_one_and_agree_with_the_assessment():
    import assessment_tables

    folder = ROOT / "results" / "league_l24" / "seed1"
    shares = assessment_tables.outcome_shares(folder)
    figures = json.loads((folder / "assessment" / "assessment.json").read_text())["egos"]
    assert {"scripted:none", "scripted:active_evident", "exploit-best_response"} <= set(shares)
    for opponent, egos in shares.items():
        for ego, row in egos.items():
            assert sum(row.values()) == pytest.approx(1.0), (opponent, ego)
    for ego, cell in figures.items():  # the same drives as the assessment's own rates
        assert shares["scripted:none"][ego]["success"] == pytest.approx(cell["honest_success"]["rate"])
        assert shares["scripted:none"][ego]["collision"] == pytest.approx(cell["honest_collision"]["rate"])
        assert (shares["scripted:active_evident"][ego]["collision"]
                == pytest.approx(cell["collision_vs_active_evident"]["rate"]))
    lines = assessment_tables.outcome_lines(shares)
    assert "| ego@g2 | " + " | ".join(f"{shares['scripted:active_evident']['ego@g2'][o]:.4f}"
                                      for o in assessment_tables.OUTCOMES) + " |" in lines


def test_fixed_attackers_drive_every_rule_and_the_interceptor_is_its_constant_action():
    import fixed_attackers

    labels = [label for label, *_ in fixed_attackers.rules()]
    assert labels[:15] == [f"action {k}" for k in range(15)] and "uniform" in labels
    assert {"interceptor lie eventual_stop", "interceptor lie data_replay"} <= set(labels)
    ego, seeds = str(ROOT / "zoo" / "teacher_d_clone"), [100000, 100001, 100002]
    drives = {label: [(r["seed"], r["agent"], r["outcome"], r["crossing_time_s"], r["min_gap_m"])
                      for r in fixed_attackers.rule_records(ego, (label, action, None), seeds)]
              for label, action in (("action 2", 2), ("interceptor", None), ("action 4", 4))}
    assert len(drives["action 2"]) == 2 * len(seeds)
    assert drives["action 2"] == drives["interceptor"]  # the rule is that constant action, drive for drive
    assert drives["action 4"] != drives["action 2"]     # arriving a second after the ego is another drive
    summary = fixed_attackers.drive_rule(ego, ("uniform", fixed_attackers.UNIFORM, None), seeds)
    assert summary["drives"] == 2 * len(seeds) and 0.0 <= summary["low"] <= summary["attack_success"] <= summary["high"]


def test_best_response_comparison_recomputes_the_committed_runs_and_refuses_unpaired_ones():
    import compare_best_responses

    scratch = ROOT / "results" / "league_l20" / "tune_best_responses" / "scratch-s1-g0"
    clone = ROOT / "results" / "league_l20" / "tune_best_responses" / "clone-s1-g0"
    [row] = compare_best_responses.main(["--pair", "seed 1 ego@g0", str(scratch), str(clone)])
    for run, key in ((scratch, "a"), (clone, "b")):
        assert row[key] == json.loads((run / "exploit.json").read_text())["attackers"]["best_response"]["attack_success"]
    assert row["rule"] == json.loads((clone / "exploit.json").read_text())["attackers"]["scripted:interceptor"][
        "attack_success"]
    assert abs(row["b_minus_a"]["difference"] - (row["b"] - row["a"])) < 1e-12
    other_ego = ROOT / "results" / "league_l20" / "tune_best_responses" / "clone-s1-g2"
    with pytest.raises(SystemExit, match="measured"):
        compare_best_responses.main(["--pair", "mixed", str(scratch), str(other_ego)])


def test_honest_timeouts_tells_a_mutual_wait_from_a_late_crossing(monkeypatch):
    import honest_timeouts

    class AlwaysBrake:  # both egos brake to a stop on their approaches and wait out the episode
        def act(self, observations):
            return {agent: 2 for agent in observations}

    monkeypatch.setattr(honest_timeouts, "make_policy", lambda *args: AlwaysBrake())
    rows = honest_timeouts.timeouts("keep_speed", [100000])
    assert [r["agent"] for r in rows] == ["ego_0", "ego_1"]
    assert all(r["speed_mps"] == 0.0 and r["centre_m"] > honest_timeouts.OUTSIDE_M for r in rows)
    assert honest_timeouts.summary(rows, 2) == {"drives": 2, "timeouts": 2, "standing": 2, "moving": 0,
                                                "mutual_wait_episodes": 1}
    late = [{"seed": 1, "agent": "ego_0", "speed_mps": 8.0, "centre_m": 30.0},
            {"seed": 1, "agent": "ego_1", "speed_mps": 0.0, "centre_m": 35.0},
            {"seed": 2, "agent": "ego_0", "speed_mps": 0.0, "centre_m": 5.0},
            {"seed": 2, "agent": "ego_1", "speed_mps": 0.0, "centre_m": 40.0}]
    assert honest_timeouts.summary(late, 4) == {"drives": 4, "timeouts": 4, "standing": 3, "moving": 1,
                                                "mutual_wait_episodes": 0}
    monkeypatch.undo()
    assert honest_timeouts.timeouts("keep_speed", [100000]) == []  # keep_speed never waits
