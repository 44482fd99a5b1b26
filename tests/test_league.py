"""The league: pure functions with reference values, the store, the loop, resume after kill -9,
pit and status, and bad input."""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from arena.config import ConfigError
from arena.records import read_records
from egos.checkpoint import CheckpointError, read_meta
from league import payoff
from league.__main__ import main as league_main
from league.config import LeagueConfig, load_league_config
from league.matches import match_settings, play_match
from league.matchmaking import opponent_distribution, pfsp_weights
from league.players import Player
from league.ratings import elo_update, expected_score
from league.run import League, phase_plan, summarize
from league.store import LeagueStore, StoreError

ROOT = Path(__file__).resolve().parents[1]
TINY = {"generations": 2, "ego_steps": 256, "attacker_steps": 256, "eval_episodes": 3, "runtime": {"workers": 0},
        "ego_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}},
        "attacker_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}}}


# -- pure functions ------------------------------------------------------------------------------------------
def test_elo_reference_values():
    assert elo_update(1000.0, 1000.0, 1.0, k=32) == pytest.approx((1016.0, 984.0))
    assert expected_score(1200.0, 1000.0) == pytest.approx(0.759747, abs=1e-6)
    ego, attacker = elo_update(1200.0, 1000.0, 0.5, k=32)
    assert ego == pytest.approx(1200.0 - 8.3119, abs=1e-3) and ego + attacker == pytest.approx(2200.0)
    with pytest.raises(ValueError, match="ego_score"):
        elo_update(1000.0, 1000.0, 1.5)


def test_payoff_decays_old_counts_and_leaves_unplayed_pairs_nan():
    table = payoff.add_match({}, "ego@g0", "attacker@g0", 3, 10, decay=0.5)
    table = payoff.add_match(table, "ego@g0", "attacker@g0", 5, 10, decay=0.5)
    assert table[("ego@g0", "attacker@g0")] == pytest.approx((6.5, 15.0))
    assert payoff.success_rate(table, "ego@g0", "attacker@g0") == pytest.approx(6.5 / 15.0)
    assert math.isnan(payoff.success_rate(table, "ego@g0", "scripted:active_evident"))
    frame = payoff.matrix(table, ["ego@g0"], ["attacker@g0", "scripted:active_evident"])
    assert frame.loc["ego@g0", "attacker@g0"] == pytest.approx(0.4333, abs=1e-4)
    assert math.isnan(frame.loc["ego@g0", "scripted:active_evident"])
    with pytest.raises(ValueError):
        payoff.add_match({}, "e", "a", 11, 10)


def test_pfsp_reference_weights_and_the_fixed_share():
    weights = pfsp_weights([0.0, 0.5, 1.0, float("nan")], power=2.0, floor=0.02)
    assert weights == pytest.approx(np.array([1.0, 0.25, 0.02, 0.25]) / 1.52)
    p = opponent_distribution(["a", "b", "fixed"], [0.0, 1.0, 0.5], {"fixed"}, rule="pfsp", fixed_share=0.3)
    base = pfsp_weights([0.0, 1.0, 0.5])
    assert p == pytest.approx(0.7 * base + 0.3 * np.array([0, 0, 1.0]))
    assert opponent_distribution(["a", "b"], [0.1, 0.9], set(), rule="uniform") == pytest.approx([0.5, 0.5])
    with pytest.raises(ValueError, match="matchmaking"):
        opponent_distribution(["a"], [0.5], set(), rule="elo")


def test_phase_plan_alternates_roles():
    assert phase_plan(2) == [(0, "ego"), (0, "attacker"), (1, "ego"), (1, "attacker")]


# -- config and store ----------------------------------------------------------------------------------------
def test_league_config_names_bad_fields(tmp_path):
    with pytest.raises(ConfigError, match="generationz: unknown config key; did you mean 'generations'"):
        load_league_config(None, {"generationz": 2})
    with pytest.raises(ConfigError, match="^matchmaking: "):
        LeagueConfig(matchmaking="elo")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match="not valid JSON"):
        load_league_config(bad)


def test_store_commits_a_phase_once_and_in_order(tmp_path):
    store = LeagueStore(tmp_path / "run", create=True)
    store.init_run({"generations": 1}, [Player("scripted:active_evident", "attacker", "fixed", "scripted:active_evident")])
    snap = Player("ego@g0", "ego", "snapshot", "checkpoints/ego@g0", 0)
    match = {"ego": "ego@g0", "attacker": "scripted:active_evident", "drives": 10, "successes": 4, "collisions": 5,
             "near_misses": 1, "mean_dt": 0.5}
    store.commit_phase(phase=0, generation=0, role="ego", snapshot=snap, agent_steps=100, train_s=1, evaluate_s=1,
                       matches=[match], decay=0.99, elo_k=32)
    with pytest.raises(StoreError, match="phases commit in order, once"):
        store.commit_phase(phase=0, generation=0, role="ego", snapshot=snap, agent_steps=100, train_s=1,
                           evaluate_s=1, matches=[match], decay=0.99, elo_k=32)
    assert store.committed_phases() == 1
    assert store.payoff() == {("ego@g0", "scripted:active_evident"): (4.0, 10.0)}
    ratings = store.ratings()
    assert ratings["ego@g0"] + ratings["scripted:active_evident"] == pytest.approx(2000.0)
    with pytest.raises(StoreError, match="unknown player 'ego@g7'"):
        store.player("ego@g7")
    with pytest.raises(StoreError, match="another config"):
        store.init_run({"generations": 2}, [])
    store.close()


def test_a_match_without_a_mean_dt_keeps_none(tmp_path):
    """A NaN mean DT (no drive had a score) is stored as NULL and read back as NaN, never as 0.0
    (a DT of 0 is a crash)."""
    store = LeagueStore(tmp_path / "run", create=True)
    store.init_run({"generations": 1}, [Player("scripted:active_evident", "attacker", "fixed", "scripted:active_evident")])
    snap = Player("ego@g0", "ego", "snapshot", "checkpoints/ego@g0", 0)
    match = {"ego": "ego@g0", "attacker": "scripted:active_evident", "drives": 2, "successes": 0, "collisions": 0,
             "near_misses": 0, "mean_dt": math.nan}
    assert math.isnan(summarize([])["mean_dt"])
    store.commit_phase(phase=0, generation=0, role="ego", snapshot=snap, agent_steps=100, train_s=1, evaluate_s=1,
                       matches=[match], decay=0.99, elo_k=32)
    (stored,) = store.matches()
    assert stored["drives"] == 2 and math.isnan(stored["mean_dt"])
    store.close()


def test_a_directory_that_is_not_a_run(tmp_path, capsys):
    with pytest.raises(StoreError, match="not a league run directory"):
        LeagueStore(tmp_path)
    with pytest.raises(SystemExit):
        league_main(["status", str(tmp_path)])
    assert "not a league run directory" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        league_main(["train", "--resume", str(tmp_path)])


# -- the loop ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A two-generation league with tiny budgets, in-process (the Ray path: tests/test_rollouts.py)."""
    run_dir = tmp_path_factory.mktemp("league") / "run"
    league = League(run_dir, load_league_config(None, TINY))
    league.run()
    league.close()
    return run_dir


def test_a_two_generation_league_completes_consistently(tiny_run):
    store = LeagueStore(tiny_run)
    assert store.committed_phases() == 4
    names = [p.name for p in store.players()]
    assert sorted(names) == sorted(["scripted:cam_trusting", "scripted:passive_non_evident",
                                    "scripted:active_evident", "ego@g0", "attacker@g0", "ego@g1", "attacker@g1"])
    # every snapshot met every player of the other role that existed when it was evaluated
    matches = store.matches()
    assert [(m["ego"], m["attacker"]) for m in matches if m["phase"] == 2] == [
        ("ego@g1", "attacker@g0"), ("ego@g1", "scripted:active_evident"), ("ego@g1", "scripted:passive_non_evident")]
    records = read_records(tiny_run / "records")
    assert len(records) == sum(m["drives"] for m in matches) == 3 * 2 * len(matches)
    # phase 0: ego@g0 against 2 scripted attackers, and scripted:cam_trusting against both
    assert records.groupby("phase").size().to_dict() == {0: 24, 1: 12, 2: 18, 3: 18}
    for m in matches:  # the store's counts are the records' counts
        mine = records[(records.policy == m["ego"]) & (records.attacker == m["attacker"]) & (records.phase == m["phase"])]
        assert int(mine.attack_success.sum()) == m["successes"] and len(mine) == m["drives"]
    assert (tiny_run / "checkpoints" / "attacker@g1" / "meta.json").is_file()
    assert list((tiny_run / "tensorboard").glob("ego@g1_*/events.out.tfevents.*"))  # TensorBoard per phase
    meta = json.loads((tiny_run / "checkpoints" / "attacker@g1" / "meta.json").read_text())
    assert meta["role"] == "attacker" and meta["action_space"]["n"] == 15  # 3 blinkers x 5 arrival delays
    store.close()


def test_every_phase_and_its_snapshot_record_where_they_were_computed(tiny_run, capsys):
    """Provenance: each committed phase and each snapshot's checkpoint name this host's CPU,
    the instruction set torch ran on, the torch version and the commit, and count the Ray actor
    restarts (none in-process); `league status` shows them."""
    import torch

    from egos.provenance import git_state

    store = LeagueStore(tiny_run)
    records, phases = store.phase_provenance(), store.phases()
    store.close()
    assert sorted(records) == [ph["phase"] for ph in phases] == [0, 1, 2, 3]
    for phase in phases:
        for record in (records[phase["phase"]], read_meta(tiny_run / "checkpoints" / phase["snapshot"])):
            assert record["host"]["isa"] == torch.backends.cpu.get_cpu_capability()
            assert record["host"]["cpus"] == os.cpu_count() and record["host"]["cpu"]
            assert record["versions"]["torch"] == torch.__version__ and record["versions"]["python"]
            assert record["git_revision"] == git_state()["git_revision"]
            assert record["rollout_workers"] == 0 and record["actor_restarts"] == 0
    league_main(["status", str(tiny_run)])
    out = capsys.readouterr().out
    assert "restarts" in out and f"computed on: {records[0]['host']['cpu']}" in out
    from league.report import write_report
    from league.results import load_run

    assert load_run(tiny_run).phases.actor_restarts.tolist() == [0, 0, 0, 0]
    report = write_report(tiny_run).read_text()
    assert f"* phases 0, 1, 2, 3: {records[0]['host']['cpu']}" in report and "Ray actor restarts: none" in report


def test_a_run_resumed_after_a_change_of_host_says_what_changed(tiny_run, tmp_path, capsys):
    """A resume where the last committed phase was computed on another instruction set (or
    software) prints what differs: the phases to come need not match one sitting's."""
    run = tmp_path / "moved"
    shutil.copytree(tiny_run, run)
    store = LeagueStore(run)
    record = store.phase_provenance()[3]
    other = "AVX2" if record["host"]["isa"] != "AVX2" else "DEFAULT"
    record["host"]["isa"], record["versions"]["torch"] = other, "0.0"
    store.db.execute("UPDATE meta SET value = ? WHERE key = 'provenance:phase3'", (json.dumps(record),))
    store.close()
    league_main(["train", "--resume", str(run)])
    out = capsys.readouterr().out
    assert "warning: phase 3 was computed elsewhere" in out
    assert f"host isa: {other} -> " in out and "versions torch: 0.0 -> " in out
    assert f"ATEN_CPU_CAPABILITY={other.lower()}" in out
    league_main(["train", "--resume", str(tiny_run)])  # the same host: nothing to say
    assert "warning" not in capsys.readouterr().out


def test_status_prints_players_ratings_and_payoff(tiny_run, capsys):
    league_main(["status", str(tiny_run)])
    out = capsys.readouterr().out
    assert "4 of 4 phases committed" in out and "attacker@g1" in out and "Payoff" in out


def test_resume_after_kill_9_loses_nothing_and_counts_nothing_twice(tmp_path):
    config = tmp_path / "league.json"
    config.write_text(json.dumps(TINY))
    out = tmp_path / "runs"
    command = [sys.executable, "-m", "league", "train", "--config", str(config), "--out", str(out)]
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    committed = 0
    while time.time() < deadline and committed < 1:
        time.sleep(0.2)
        dbs = list(out.glob("league-*/league.sqlite"))
        if dbs:
            try:
                with sqlite3.connect(dbs[0]) as db:
                    committed = db.execute("SELECT COUNT(*) FROM phases").fetchone()[0]
            except sqlite3.OperationalError:
                pass
    time.sleep(0.5)  # into phase 1 (training the attacker)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert committed >= 1, "the league committed no phase in time"
    run_dir = next(out.glob("league-*"))
    before = LeagueStore(run_dir)
    done_before = before.committed_phases()
    matches_before = before.matches()
    before.close()
    assert done_before < 4, "the kill came too late to test a resume"

    league_main(["train", "--resume", str(run_dir)])
    store = LeagueStore(run_dir)
    assert store.committed_phases() == 4
    assert store.matches()[:len(matches_before)] == matches_before  # what was committed stays as it was
    records = read_records(run_dir / "records")
    assert len(records) == sum(m["drives"] for m in store.matches())  # no drive counted twice
    assert sum(n for (_, n) in store.payoff().values()) == pytest.approx(
        sum(m["drives"] for m in store.matches()), rel=0.05)  # decay 0.99 on repeated pairs only
    store.close()


# -- pit and bad input ---------------------------------------------------------------------------------------
def test_report_is_written_from_the_records_and_agrees_with_the_store(tiny_run, capsys):
    from arena.records import interval_text
    from arena.stats import rate_interval

    league_main(["report", str(tiny_run)])
    assert "report.md" in capsys.readouterr().out
    report = (tiny_run / "report" / "report.md").read_text()
    assert (tiny_run / "report" / "payoff.png").stat().st_size > 0
    assert (tiny_run / "report" / "attack_success_by_generation.png").stat().st_size > 0
    assert "**tune** split" in report  # it says where its seeds come from
    records = read_records(tiny_run / "records")
    for ego, attacker in (("ego@g1", "attacker@g1"), ("ego@g0", "attacker@g1"), ("ego@g1", "scripted:active_evident")):
        mine = records[(records.policy == ego) & (records.attacker == attacker)]
        rate = rate_interval(mine.attack_success.tolist(), mine.seed.tolist())
        assert f"{interval_text(*rate)} ({len(mine)})" in report, (ego, attacker)
    assert "| 1 | attacker@g1 |" in report and "| ego@g1 |" in report


def test_pit_scripted_players_prints_rates_and_appends_records(tmp_path, capsys):
    results = tmp_path / "records"
    league_main(["pit", "--ego", "scripted:cam_trusting", "--attacker", "scripted:active_evident",
                 "--episodes", "4", "--sigma", "0.5", "--results", str(results)])
    out = capsys.readouterr().out
    for label in ("attack success", "collision", "near miss", "success", "mean DT"):
        assert label in out
    league_main(["pit", "--ego", "scripted:keep_speed", "--attacker", "scripted:none", "--episodes", "2",
                 "--results", str(results)])
    records = read_records(results)
    assert len(records) == 12 and set(records.attacker) == {"scripted:active_evident", "scripted:none"}
    assert not records[records.attacker == "scripted:none"].attack_success.any()


def test_a_report_without_drive_records_is_refused_and_the_old_report_kept(tiny_run, tmp_path, capsys):
    """A results folder keeps its store and report but not its records: rebuilding the report
    there would say "not played" everywhere, so it is one clear error and report.md stays."""
    run = tmp_path / "committed"
    (run / "report").mkdir(parents=True)
    shutil.copy(tiny_run / "league.sqlite", run / "league.sqlite")
    (run / "report" / "report.md").write_text("as written")
    with pytest.raises(SystemExit):
        league_main(["report", str(run)])
    assert "no drive records under records/" in capsys.readouterr().err
    assert (run / "report" / "report.md").read_text() == "as written"


def test_pit_bad_input_is_one_clear_error(tiny_run, capsys):
    ego = str(tiny_run / "checkpoints" / "ego@g0")
    for argv, message in (
        (["--ego", "scripted:nobody", "--attacker", "scripted:none"], "unknown scripted player 'scripted:nobody'"),
        (["--ego", ego, "--attacker", ego], "the slot needs an attacker policy"),
        (["--ego", "scripted:cam_trusting", "--attacker", str(tiny_run)], "not a checkpoint folder"),
        (["--ego", ego, "--attacker", "scripted:active_evident", "--sigma", "1.5"], "must be in [0, 1]"),
    ):
        with pytest.raises(SystemExit):
            league_main(["pit", *argv, "--episodes", "1"])
        assert message in capsys.readouterr().err, argv


def test_an_attacker_of_another_observation_size_is_refused(tiny_run):
    from arena.config import EnvConfig

    attacker = "checkpoints/attacker@g0"
    with pytest.raises(CheckpointError, match="expects observations of size .* the env gives"):
        play_match("scripted:keep_speed", attacker, [0], base_env=EnvConfig(), scripted_sigma=0.3, root=tiny_run)


def test_match_settings_per_kind_of_attacker():
    from arena.config import EnvConfig

    assert match_settings(EnvConfig(), "checkpoints/attacker@g0", 0.3)["attackers"]["count"] == 1
    scripted = match_settings(EnvConfig(), "scripted:passive_non_evident", 0.3)
    assert scripted["sigma"] == 0.3 and scripted["adversaries"]["mix"] == {"passive_non_evident": 1.0}
    assert match_settings(EnvConfig(), "scripted:none", 0.3)["sigma"] == 0.0


# -- exploitability ------------------------------------------------------------------------------------------
def test_exploit_trains_a_best_response_and_pairs_it_with_the_scripted_baselines(tiny_run, tmp_path, capsys):
    """A tiny best response against a league snapshot: its checkpoint, records and summary agree,
    the active-evident baseline drove exactly one adversary per episode, the interceptor none
    (it is the attacker agent), and league pit takes the attacker."""
    run_dir = tmp_path / "exploit"
    config = tmp_path / "exploit.json"
    config.write_text(json.dumps({"attacker_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}},
                                  "runtime": {"workers": 0}}))
    league_main(["exploit", "--ego", str(tiny_run / "checkpoints" / "ego@g0"), "--config", str(config),
                 "--steps", "128", "--episodes", "3", "--split", "tune", "--run-dir", str(run_dir)])
    out = capsys.readouterr().out
    assert "best_response - scripted:active_evident (paired)" in out and "scripted:interceptor" in out
    summary = json.loads((run_dir / "exploit.json").read_text())
    records = read_records(run_dir / "records")
    assert set(records.attacker) == {"best_response", "scripted:active_evident", "scripted:interceptor"}
    for name, figures in summary["attackers"].items():
        mine = records[records.attacker == name]
        assert figures["drives"] == len(mine) == 6 and figures["attack_success"] == mine.attack_success.mean()
    assert set(records[records.attacker == "scripted:active_evident"].n_adversaries) == {1}
    assert set(records.seed) == {100_000, 100_001, 100_002}
    assert set(records[records.attacker == "scripted:interceptor"].n_adversaries) == {0}  # an agent, not sigma's
    for paired in summary["paired_learned_minus"].values():
        assert paired["drives"] == 6 and math.isclose(paired["difference"], paired["rate_a"] - paired["rate_b"])
    meta = json.loads((run_dir / "attacker" / "meta.json").read_text())
    assert meta["role"] == "attacker" and meta["agent_steps"] >= 128
    league_main(["pit", "--ego", str(tiny_run / "checkpoints" / "ego@g0"), "--attacker", str(run_dir / "attacker"),
                 "--episodes", "1", "--results", str(tmp_path / "pit")])
    assert len(read_records(tmp_path / "pit")) == 2


def test_a_pooled_exploit_run_trains_each_best_response_once_and_reports_their_mean(tiny_run, tmp_path, capsys):
    """best_responses 2: two attackers with seeds 0 and 1, each driven on the same seeds; the
    exploitability is their mean, its paired difference to a baseline the mean's; resumed, no best
    response trains again and a lost records part is replayed to the same drives."""
    run_dir = tmp_path / "pooled"
    config = tmp_path / "exploit.json"
    config.write_text(json.dumps({"best_responses": 2, "runtime": {"workers": 0}, "baselines": ["active_evident"],
                                  "attacker_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}}}))
    args = ["exploit", "--ego", str(tiny_run / "checkpoints" / "ego@g0"), "--config", str(config),
            "--steps", "128", "--episodes", "3", "--split", "tune", "--run-dir", str(run_dir)]
    league_main(args)
    assert "the mean of 2 best responses" in capsys.readouterr().out
    summary = json.loads((run_dir / "exploit.json").read_text())
    records = read_records(run_dir / "records")
    assert set(records.attacker) == {"best_response@s0", "best_response@s1", "scripted:active_evident"}
    for seed in (0, 1):
        meta = json.loads((run_dir / f"attacker@s{seed}" / "meta.json").read_text())
        assert meta["name"] == f"best_response@s{seed}" and meta["config"]["best_responses"] == 2
    rates = [records[records.attacker == f"best_response@s{s}"].attack_success.mean() for s in (0, 1)]
    pooled = summary["attackers"]["best_response"]
    assert pooled["attack_success"] == pytest.approx(np.mean(rates)) and pooled["low"] <= pooled["attack_success"] <= pooled["high"]
    assert pooled["best_responses"] == {f"best_response@s{s}": pytest.approx(r) for s, r in zip((0, 1), rates)}
    baseline = records[records.attacker == "scripted:active_evident"].attack_success.mean()
    paired = summary["paired_learned_minus"]["scripted:active_evident"]
    assert paired["difference"] == pytest.approx(np.mean(rates) - baseline) and "mcnemar_p" not in paired
    weights = [(run_dir / f"attacker@s{s}" / "weights.safetensors").stat().st_mtime_ns for s in (0, 1)]
    (run_dir / "records" / "part-best_response_s1.parquet").unlink()
    league_main(args)
    assert [(run_dir / f"attacker@s{s}" / "weights.safetensors").stat().st_mtime_ns for s in (0, 1)] == weights
    again = json.loads((run_dir / "exploit.json").read_text())
    assert again["attackers"] == summary["attackers"] and again["train_s"] < 1.0


def test_an_exploit_folder_resumes_only_the_measurement_that_started_it(tiny_run, tmp_path, capsys):
    """Its best responses and records are kept, not made again, so another ego (other weights), or
    another budget or episode count, is refused before anything is written; more workers are not."""
    run_dir = tmp_path / "exploit"
    config = tmp_path / "exploit.json"
    config.write_text(json.dumps({"attacker_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}},
                                  "baselines": [], "runtime": {"workers": 0}}))
    args = ["exploit", "--config", str(config), "--steps", "64", "--episodes", "1", "--split", "tune",
            "--run-dir", str(run_dir)]
    g0, g1 = (str(tiny_run / "checkpoints" / f"ego@g{g}") for g in (0, 1))
    league_main([*args, "--ego", g0])
    kept = {p: p.stat().st_mtime_ns for p in run_dir.rglob("*") if p.is_file()}
    for changed, message in (([*args, "--ego", g1], r"ego_weights: .*exploit measured '[0-9a-f]{64}', not "
                                                   r"'[0-9a-f]{64}'; give another --run-dir"),
                             ([*args, "--ego", g0, "--steps", "128"], r"attacker_steps: .*exploit was made with 64, not 128"),
                             ([*args, "--ego", g0, "--episodes", "2"], r"episodes: .*exploit was made with 1, not 2")):
        capsys.readouterr()
        with pytest.raises(SystemExit):
            league_main(changed)
        assert re.search(r"^error: " + message, capsys.readouterr().err, re.MULTILINE)
    assert {p: p.stat().st_mtime_ns for p in run_dir.rglob("*") if p.is_file()} == kept  # nothing lost
    league_main([*args, "--ego", g0, "--workers", "0"])  # the same measurement: resumed, nothing retrained
    weights = run_dir / "attacker" / "weights.safetensors"
    assert weights.stat().st_mtime_ns == kept[weights]


def _synthetic_records(rates: dict[tuple[str, str], float], episodes: int = 40):
    """Two ego drives per episode for each (policy, attacker): the first round(rate * drives) drives
    are attack successes (and collisions), the rest successes."""
    import pandas as pd

    rows = []
    for (policy, attacker), rate in rates.items():
        hits = round(rate * 2 * episodes)
        for i in range(2 * episodes):
            rows.append(dict(policy=policy, attacker=attacker, seed=100_000 + i // 2, agent=f"ego_{i % 2}",
                             attack_success=i < hits, outcome="collision" if i < hits else "success"))
    return pd.DataFrame(rows)


def test_pooled_figures_are_means_over_best_responses_with_their_spread_in_the_interval():
    from arena.stats import paired_difference
    from league.exploit import pooled_difference, pooled_success

    spread = _synthetic_records({("e", "best_response@s0"): 0.1, ("e", "best_response@s1"): 0.3})
    level = _synthetic_records({("e", "best_response@s0"): 0.2, ("e", "best_response@s1"): 0.2})
    wide, narrow = (pooled_success(r, ["best_response@s0", "best_response@s1"]) for r in (spread, level))
    assert wide["attack_success"] == pytest.approx(0.2) == narrow["attack_success"]
    assert wide["best_responses"] == {"best_response@s0": pytest.approx(0.1), "best_response@s1": pytest.approx(0.3)}
    assert wide["high"] - wide["low"] > narrow["high"] - narrow["low"]
    one = _synthetic_records({("b", "scripted:active_evident"): 0.05})
    several = pooled_difference(spread, ["best_response@s0", "best_response@s1"], one, ["scripted:active_evident"])
    assert several["difference"] == pytest.approx(0.15) and several["low"] <= 0.15 <= several["high"]
    single = pooled_difference(spread, ["best_response@s0"], one, ["scripted:active_evident"])
    expected = paired_difference([True] * 8 + [False] * 72, [True] * 4 + [False] * 76, [100_000 + i // 2 for i in range(80)])
    assert single == expected  # one a side: drive by drive, McNemar's p included
    three = _synthetic_records({("c", f"best_response@s{s}"): 0.1 for s in range(3)})
    with pytest.raises(ValueError, match="2 best responses against 3"):
        pooled_difference(spread, ["best_response@s0", "best_response@s1"], three,
                          [f"best_response@s{s}" for s in range(3)])


def test_summarize_pools_the_best_responses_of_every_ego_and_checks_against_the_means():
    """An assessment with two best responses per ego: exploitability is their mean, the checks
    compare the means, the floor's strongest attacker may be the pooled best response."""
    from league.assess import CONTROL_HONEST, CONTROL_SCRIPTED, summarize, summary_text

    rates = {}
    for ego, (first, second) in {"ego@g0": (0.20, 0.30), "ego@g1": (0.05, 0.15),
                                 CONTROL_HONEST: (0.10, 0.40), CONTROL_SCRIPTED: (0.10, 0.20)}.items():
        rates[ego, "exploit-best_response@s0"], rates[ego, "exploit-best_response@s1"] = first, second
        rates[ego, "exploit-scripted:active_evident"] = 0.05
        rates[ego, "scripted:none"], rates[ego, "scripted:active_evident"] = 0.0, 0.1
    rates["ego@g0", "attacker@g0"] = 0.12
    records = _synthetic_records(rates)
    summary = summarize(records, egos=["ego@g0", "ego@g1", CONTROL_HONEST, CONTROL_SCRIPTED], final="ego@g1",
                        attackers=["attacker@g0"], sigma=0.3, split="tune", seeds=[100_000, 100_039],
                        attacker_steps=128)
    assert summary["best_responses"] == 2
    assert summary["egos"]["ego@g1"]["exploitability"]["rate"] == pytest.approx(0.10)
    assert summary["egos"][CONTROL_HONEST]["exploitability"]["rate"] == pytest.approx(0.25)
    assert summary["checks"]["exploitability_at_most_half_of_control_honest"]  # the means: 0.10 against half of 0.25
    assert summary["strongest_learned_attacker"] == "best_response"
    assert summary["paired"]["strongest_minus_one_active_evident"]["difference"] == pytest.approx(0.20)
    assert summary["paired"]["final_minus_control_honest"]["exploitability"]["difference"] == pytest.approx(-0.15)
    assert summary["checks"]["attackers_learn"]
    text = summary_text(summary)
    assert "the mean attack success of 2 best responses" in text
    assert "- control_honest: best_response@s0 0.1000, best_response@s1 0.4000" in text


def test_exploit_config_names_bad_fields(capsys):
    from league.exploit import load_exploit_config

    for overrides, message in (({"attacker_steps": 0}, "attacker_steps"), ({"split": "train"}, "split"),
                               ({"best_responses": 0}, "best_responses"),
                               ({"attackers.count": 1}, "attackers.count"), ({"baseline_sigma": 0}, "baseline_sigma"),
                               ({"attacker_learner.algorithm": "dqn"}, "attacker_learner.algorithm")):
        with pytest.raises(ConfigError, match=message):
            load_exploit_config(None, overrides)
    with pytest.raises(SystemExit):
        league_main(["exploit", "--ego", "scripted:nobody", "--steps", "1", "--workers", "0"])
    assert "unknown scripted player" in capsys.readouterr().err


# -- controls and the assessment ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny_controls(tmp_path_factory):
    """Both controls of the tiny league's config, in-process."""
    folder = tmp_path_factory.mktemp("controls")
    config = folder / "league.json"
    config.write_text(json.dumps(TINY))
    for traffic in ("honest", "scripted"):
        league_main(["control", "--config", str(config), "--traffic", traffic, "--run-dir", str(folder / traffic)])
    return folder


def test_a_control_trains_the_league_ego_phases_against_fixed_traffic_and_resumes(tiny_controls, capsys):
    for traffic, specs in (("honest", ["scripted:none"]),
                           ("scripted", ["scripted:passive_non_evident", "scripted:active_evident"])):
        run = tiny_controls / traffic
        phases = [json.loads((run / "checkpoints" / f"ego@g{g}" / "meta.json").read_text()) for g in range(2)]
        assert [m["name"] for m in phases] == [f"control_{traffic}@g0", f"control_{traffic}@g1"]
        assert all(m["role"] == "ego" and m["agent_steps"] >= TINY["ego_steps"] and m["opponents"]["specs"] == specs
                   for m in phases)
        final = json.loads((run / "ego" / "meta.json").read_text())
        assert final == phases[1]  # the last phase's checkpoint, as it is
        assert json.loads((run / "config.json").read_text())["control"] == traffic
    before = (tiny_controls / "honest" / "checkpoints" / "ego@g1" / "weights.safetensors").stat().st_mtime_ns
    league_main(["control", "--config", str(tiny_controls / "league.json"), "--traffic", "honest",
                 "--run-dir", str(tiny_controls / "honest")])  # resumed: both phases are there, nothing trains
    assert (tiny_controls / "honest" / "checkpoints" / "ego@g1" / "weights.safetensors").stat().st_mtime_ns == before
    assert "control (honest): 2 x 256 ego steps" in capsys.readouterr().out


def test_assess_measures_every_ego_on_the_same_seeds_and_the_report_shows_it(tiny_run, tiny_controls, tmp_path,
                                                                              capsys):
    """league assess: every ego (both snapshots ends, both controls) against each scripted kind,
    honest traffic and its own best response, on one set of seeds; its figures are its records';
    the report shows them; a second call redoes nothing."""
    config = tmp_path / "exploit.json"
    config.write_text(json.dumps({"attacker_steps": 128, "episodes": 3, "split": "tune", "runtime": {"workers": 0},
                                  "attacker_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}}}))
    league_main(["assess", str(tiny_run), "--control-honest", str(tiny_controls / "honest" / "ego"),
                 "--control-scripted", str(tiny_controls / "scripted" / "ego"), "--config", str(config)])
    out = capsys.readouterr().out
    assert "exploitability_at_most_half_of_control_honest:" in out and "attackers_learn:" in out
    records = read_records(tiny_run / "assessment" / "records")
    egos = ["ego@g0", "ego@g1", "control_honest", "control_scripted"]
    assert set(records.policy) == set(egos)
    for ego in egos:
        mine = records[records.policy == ego]
        assert {"scripted:none", "scripted:active_evident", "scripted:passive_non_evident", "exploit-best_response",
                "exploit-scripted:active_evident", "exploit-scripted:interceptor"} <= set(mine.attacker)
        assert all(set(group.seed) == {100_000, 100_001, 100_002} for _, group in mine.groupby("attacker"))
    assert set(records[records.policy == "ego@g0"].attacker) >= {"attacker@g0", "attacker@g1"}
    summary = json.loads((tiny_run / "assessment" / "assessment.json").read_text())
    honest = records[(records.policy == "ego@g1") & (records.attacker == "scripted:none")]
    assert summary["egos"]["ego@g1"]["honest_success"]["rate"] == (honest.outcome == "success").mean()
    assert summary["egos"]["control_honest"]["exploitability"]["drives"] == 6
    paired = summary["paired"]["final_minus_control_honest"]["honest_success"]
    assert math.isclose(paired["difference"], paired["rate_a"] - paired["rate_b"])
    assert set(summary["checks"]) == {"attackers_learn", "exploitability_at_most_half_of_control_honest",
                                      "active_evident_collisions_at_most_half_of_control_honest",
                                      "active_evident_collisions_no_worse_than_control_scripted",
                                      "honest_success_at_least_control_honest_minus_0.03",
                                      "honest_collisions_no_more_than_control_honest"}
    part = tiny_run / "assessment" / "records" / "part-ego_g1-vs-scripted_none.parquet"
    before = part.stat().st_mtime_ns
    league_main(["assess", str(tiny_run), "--control-honest", str(tiny_controls / "honest" / "ego"),
                 "--control-scripted", str(tiny_controls / "scripted" / "ego"), "--config", str(config)])
    assert part.stat().st_mtime_ns == before
    league_main(["report", str(tiny_run)])
    report = (tiny_run / "report" / "report.md").read_text()
    assert "## Assessment on the reporting split" in report and "control_scripted" in report
    capsys.readouterr()
    config.write_text(json.dumps({**json.loads(config.read_text()), "episodes": 4}))
    with pytest.raises(SystemExit):  # resuming with other settings would mix two assessments' records
        league_main(["assess", str(tiny_run), "--control-honest", str(tiny_controls / "honest" / "ego"),
                     "--config", str(config)])
    assert "episodes: " in capsys.readouterr().err and part.stat().st_mtime_ns == before


def test_assess_reuses_an_earlier_assessments_measurements_of_the_same_checkpoints(tiny_run, tiny_controls, tmp_path,
                                                                                     monkeypatch, capsys):
    """--reuse copies the records and best responses of every checkpoint with the same weights and
    plays only the rest; the result equals assessing from scratch; a changed checkpoint is measured
    again, a resumed folder refuses one whose weights changed, and another exploit config is refused."""
    import league.assess

    config = tmp_path / "exploit.json"
    config.write_text(json.dumps({"attacker_steps": 128, "episodes": 2, "split": "tune", "runtime": {"workers": 0},
                                  "attacker_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}}}))
    controls = ["--control-honest", str(tiny_controls / "honest" / "ego"),
                "--control-scripted", str(tiny_controls / "scripted" / "ego"), "--config", str(config)]

    def copy_of_run(name):
        run = tmp_path / name
        shutil.copytree(tiny_run, run, ignore=shutil.ignore_patterns("assessment*", "report"))
        return run

    source = copy_of_run("source")
    league_main(["assess", str(source), *controls])
    played, trained = [], []
    play_jobs, exploitability = league.assess.play_jobs, league.assess.exploitability
    monkeypatch.setattr(league.assess, "play_jobs", lambda jobs, pool, progress=None: (
        played.extend((j["ego_name"], j["attacker_name"]) for j in jobs), play_jobs(jobs, pool, progress=progress))[1])
    monkeypatch.setattr(league.assess, "exploitability", lambda ego, *a, **kw: (
        trained.append(Path(ego).name), exploitability(ego, *a, **kw))[1])

    same = copy_of_run("same")  # every checkpoint as in source: nothing is played or trained
    league_main(["assess", str(same), *controls, "--reuse", str(source / "assessment")])
    assert played == [] and trained == []
    assert json.loads((same / "assessment" / "assessment.json").read_text()) == \
        json.loads((source / "assessment" / "assessment.json").read_text())
    reused = json.loads((same / "assessment" / "config.json").read_text())["reused"]
    assert reused["egos"] == ["ego@g0", "ego@g1", "control_honest", "control_scripted"]
    assert reused["attackers"] == ["attacker@g0", "attacker@g1"]

    changed = copy_of_run("changed")  # the final ego replaced by ego@g0's weights: it alone is measured again
    shutil.rmtree(changed / "checkpoints" / "ego@g1")
    shutil.copytree(changed / "checkpoints" / "ego@g0", changed / "checkpoints" / "ego@g1")
    league_main(["assess", str(changed), *controls, "--reuse", str(source / "assessment")])
    assert {ego for ego, _ in played} == {"ego@g1"} and len(played) == 3 and trained == ["ego@g1"]
    rows = read_records(changed / "assessment" / "records")
    g0, g1 = (rows[(rows.policy == e) & (rows.attacker == "scripted:active_evident")] for e in ("ego@g0", "ego@g1"))
    assert g0.outcome.tolist() == g1.outcome.tolist()  # the same weights drive the same drives

    shutil.rmtree(changed / "checkpoints" / "ego@g1")  # resumed on other weights than its records': refused
    shutil.copytree(tiny_run / "checkpoints" / "ego@g1", changed / "checkpoints" / "ego@g1")
    capsys.readouterr()
    with pytest.raises(SystemExit):
        league_main(["assess", str(changed), *controls])
    assert "ego@g1: " in capsys.readouterr().err
    config.write_text(json.dumps({**json.loads(config.read_text()), "episodes": 3}))
    with pytest.raises(SystemExit):
        league_main(["assess", str(copy_of_run("other")), *controls, "--reuse", str(source / "assessment")])
    assert "--reuse: episodes: " in capsys.readouterr().err


def _weights(run_dir: Path, names) -> dict[str, str]:
    return {n: read_meta(run_dir / "checkpoints" / n)["weights_sha256"] for n in names}


def test_a_league_extended_to_more_generations_is_the_longer_league(tiny_run, tmp_path, capsys):
    """train --resume RUN --generations G: a one-generation run carried on to two has every
    snapshot, match and record of the run started with two; a cut, or --generations on a new run,
    is refused."""
    short = tmp_path / "short"
    league = League(short, load_league_config(None, {**TINY, "generations": 1}))
    league.run()
    league.close()
    league_main(["train", "--resume", str(short), "--generations", "2"])
    names = ["ego@g0", "attacker@g0", "ego@g1", "attacker@g1"]
    assert _weights(short, names) == _weights(tiny_run, names)
    drop = ("train_s", "evaluate_s")
    matches = [[{k: v for k, v in m.items() if k not in drop} for m in LeagueStore(r).matches()] for r in (short, tiny_run)]
    assert matches[0] == matches[1]
    assert json.loads((short / "config.json").read_text())["generations"] == 2
    capsys.readouterr()
    with pytest.raises(SystemExit):
        league_main(["train", "--resume", str(short), "--generations", "1"])
    assert "can be extended, not cut" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        league_main(["train", "--config", str(tmp_path / "any.json"), "--generations", "3"])
    assert "--generations: extends a run given with --resume" in capsys.readouterr().err


def test_a_control_extended_to_more_generations_is_the_longer_control(tiny_controls, tmp_path, capsys):
    """A control resumed with more generations trains only the phases it lacks and ends where the
    longer control ends; one resumed with other ego settings is refused by field name, while a
    league-only field (the attacker's learner) does not matter to it."""
    config = tmp_path / "league.json"
    config.write_text(json.dumps({**TINY, "generations": 1}))
    run = tmp_path / "honest"
    league_main(["control", "--config", str(config), "--traffic", "honest", "--run-dir", str(run)])
    config.write_text(json.dumps({**TINY, "attacker_steps": 512}))
    league_main(["control", "--config", str(config), "--traffic", "honest", "--run-dir", str(run)])
    assert _weights(run, ["ego@g0", "ego@g1"]) == _weights(tiny_controls / "honest", ["ego@g0", "ego@g1"])
    capsys.readouterr()
    config.write_text(json.dumps({**TINY, "ego_steps": 512}))
    with pytest.raises(SystemExit):
        league_main(["control", "--config", str(config), "--traffic", "honest", "--run-dir", str(run)])
    assert "ego_steps: " in capsys.readouterr().err
    config.write_text(json.dumps({**TINY, "generations": 1}))
    with pytest.raises(SystemExit):
        league_main(["control", "--config", str(config), "--traffic", "honest", "--run-dir", str(run)])
    assert "can be extended, not cut" in capsys.readouterr().err


def test_assess_every_snapshot_measures_the_snapshots_in_between(tiny_run, tiny_controls, tmp_path):
    """--every-snapshot: a snapshot between ego@g0 and the final one gets its own best response and
    exploitability figure; without it, only its scripted and honest matches."""
    run = tmp_path / "run"
    shutil.copytree(tiny_run, run, ignore=shutil.ignore_patterns("assessment*", "report"))
    league_main(["train", "--resume", str(run), "--generations", "3"])
    config = tmp_path / "exploit.json"
    config.write_text(json.dumps({"attacker_steps": 128, "episodes": 2, "split": "tune", "runtime": {"workers": 0},
                                  "attacker_learner": {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}}}))
    league_main(["assess", str(run), "--control-honest", str(tiny_controls / "honest" / "ego"),
                 "--config", str(config), "--every-snapshot"])
    summary = json.loads((run / "assessment" / "assessment.json").read_text())
    assert all(summary["egos"][f"ego@g{g}"]["exploitability"]["drives"] == 4 for g in range(3))
    assert (run / "assessment" / "exploit-ego_g1" / "exploit.json").is_file()
    plain = tmp_path / "plain"
    shutil.copytree(run, plain, ignore=shutil.ignore_patterns("assessment*", "report"))
    league_main(["assess", str(plain), "--control-honest", str(tiny_controls / "honest" / "ego"),
                 "--config", str(config)])
    records = read_records(plain / "assessment" / "records")
    assert not any(records[records.policy == "ego@g1"].attacker.str.startswith("exploit-"))
    assert "scripted:none" in set(records[records.policy == "ego@g1"].attacker)
    assert "exploit-best_response" in set(records[records.policy == "ego@g2"].attacker)
    assert not (plain / "assessment" / "exploit-ego_g1").exists()


def test_train_seed_flag_is_refused_on_resume(tiny_run, capsys):
    """--seed picks a new league's seed; a resumed run keeps the one it started with."""
    with pytest.raises(SystemExit):
        league_main(["train", "--resume", str(tiny_run), "--seed", "1"])
    assert "--seed: a resumed run keeps the seed it started with" in capsys.readouterr().err


def test_train_sigma_sets_the_ego_training_episodes_only(tmp_path, monkeypatch):
    """The ego's phases and a control train against the scripted members at ``train_sigma``; the
    evaluation matches stay at ``scripted_sigma``; without ``train_sigma`` training uses that too."""
    import league.control
    import league.run

    trained, evaluated = [], []
    monkeypatch.setattr(league.run, "train_role", lambda role, *a, **kw: trained.append((role, kw["scripted_sigma"])))
    monkeypatch.setattr(league.control, "train_role", lambda role, *a, **kw: trained.append(("control", kw["scripted_sigma"])))
    monkeypatch.setattr(league.run, "play_jobs", lambda jobs, pool, progress: (
        evaluated.extend(j["scripted_sigma"] for j in jobs), [[] for _ in jobs])[1])
    monkeypatch.setattr(league.control, "_finished", lambda checkpoint: False)
    monkeypatch.setattr(league.control.shutil, "copytree", lambda *a: None)
    config = load_league_config(None, {**TINY, "generations": 1, "train_sigma": 0.6})
    assert config.ego_train_sigma == 0.6 and load_league_config(None, TINY).ego_train_sigma == 0.3
    run = League(tmp_path / "run", config)
    snap = Player("ego@g0", "ego", "snapshot", "checkpoints/ego@g0", 0)
    run.train("ego", run.opponents("ego"), 256, 0, snap)
    run.evaluate(snap, 0)
    run.close()
    league.control.run_control(config, "scripted", tmp_path / "control")
    assert trained == [("ego", 0.6), ("control", 0.6)]
    assert evaluated and set(evaluated) == {0.3}
    with pytest.raises(ConfigError, match="train_sigma"):
        load_league_config(None, {**TINY, "train_sigma": 1.5})


def test_assess_refuses_an_attacker_body_other_than_the_leagues():
    """The league's attacker checkpoints act in the action space they trained in, and a best
    response compares only in the same body: a config whose ``attackers`` differ is refused by name."""
    from league.assess import require_same_attacker_body
    from arena.config import AttackerConfig
    from league.exploit import ExploitConfig

    league = {"env": {"attackers": {"count": 0, "choose_attack": True, "choose_signal": False}}}
    same = ExploitConfig(attackers=AttackerConfig(choose_attack=True, choose_signal=False))
    require_same_attacker_body(league, same)
    with pytest.raises(ConfigError, match="attackers.choose_attack: the league's attackers trained with True"):
        require_same_attacker_body(league, ExploitConfig(attackers=AttackerConfig(choose_signal=False)))
    require_same_attacker_body({"env": {"attackers": {}}}, ExploitConfig())  # a run from before the field


def test_each_role_draws_with_its_own_fixed_share_and_the_ego_gets_honest_traffic(tmp_path):
    """``attacker_fixed_share`` spreads that share of the attacker's draws over the scripted egos
    (the ego keeps ``fixed_share``); ``honest_share`` of the ego's training episodes are honest
    traffic (``scripted:none``), the mix scaled down by the rest, and an episode drawn so drives
    with no adversary and no attacker agent."""
    from league.matches import Opponents, RoleView
    from league.players import HONEST

    config = load_league_config(None, {**TINY, "fixed_share": 0.8, "attacker_fixed_share": 0.2, "honest_share": 0.25})
    run = League(tmp_path / "run", config)
    for phase, role in enumerate(("ego", "attacker")):  # one snapshot of each role beside the fixed members
        run.store.commit_phase(phase=phase, generation=0, role=role,
                               snapshot=Player(f"{role}@g0", role, "snapshot", f"checkpoints/{role}@g0", 0),
                               agent_steps=1, train_s=0, evaluate_s=0, matches=[], decay=0.99, elo_k=32)
    ego, attacker = run.opponents("ego"), run.opponents("attacker")
    run.close()
    ego_p, attacker_p = dict(zip(ego.specs, ego.probabilities)), dict(zip(attacker.specs, attacker.probabilities))
    scripted = [f"scripted:{kind}" for kind in config.scripted_attackers]
    assert ego_p[HONEST] == pytest.approx(0.25) and sum(ego_p.values()) == pytest.approx(1.0)
    # unplayed pairs: PFSP weighs all three alike, then fixed_share 0.8 goes to the two scripted
    assert [ego_p[s] for s in scripted] == pytest.approx([0.75 * (0.2 / 3 + 0.8 / 2)] * 2)
    assert ego_p["checkpoints/attacker@g0"] == pytest.approx(0.75 * 0.2 / 3)
    assert HONEST not in attacker_p  # the attacker: two egos alike, then 0.2 to the scripted one
    assert attacker_p["scripted:cam_trusting"] == pytest.approx(0.8 / 2 + 0.2)
    assert attacker_p["checkpoints/ego@g0"] == pytest.approx(0.8 / 2)
    base = load_league_config(None, TINY)
    assert base.role_fixed_share("attacker") == base.fixed_share and base.honest_share == 0.0
    with pytest.raises(ConfigError, match="^honest_share: "):
        load_league_config(None, {**TINY, "honest_share": 1.0})
    with pytest.raises(ConfigError, match="^attacker_fixed_share: "):
        load_league_config(None, {**TINY, "attacker_fixed_share": -0.1})
    # an honest draw: no adversary share, no attacker agent; egos only
    view = RoleView("ego", Opponents((HONEST,), (1.0,)), base_env=config.env, scripted_sigma=0.3, seed=0)
    view.reset(seed=5)
    assert view._env.config.sigma == 0.0 and view._env.config.attackers.count == 0
    assert set(view._env.roles.values()) == {"ego"}
    view.close()
