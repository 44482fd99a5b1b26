"""The Fig. 2 report: its numbers from known records, its verdicts, and byte-for-byte regeneration."""
from __future__ import annotations

import json

import numpy as np
import pytest

from arena.records import read_records, write_records
from arena.splits import split_seeds
from arena.stats import crossed_bootstrap
from egos.fig2 import load_sweep, write_report
from tests.scripts import ROOT, load_script

EPISODES = list(range(100_000, 100_010))
SEEDS = (0, 1)


def fake_sweep(folder, outcomes):
    """A sweep folder whose records are made up: ``outcomes[(train_kind, sigma_train)][(cell, sigma)]``
    gives, per episode index, the two egos' outcomes."""
    policies, rows = [], []
    for seed in SEEDS:
        for (train_kind, sigma_train), cells in outcomes.items():
            name = f"s{seed}-{train_kind}-{sigma_train:g}/step-1"
            policies.append({"policy": name, "checkpoint": name, "seed": seed, "train_kind": train_kind,
                             "sigma_train": sigma_train})
            for (kind, sigma), per_episode in cells.items():
                for i, episode in enumerate(EPISODES):
                    for agent, outcome in zip(("ego_0", "ego_1"), per_episode(i, seed)):
                        rows.append({"policy": name, "sigma_train": sigma_train, "sigma": sigma, "seed": episode,
                                     "agent": agent, "outcome": outcome, "dt": {"success": 1.0, "collision": 0.0}[outcome],
                                     "adversary_mix": "" if kind == "honest" else f"{kind}:1"})
    folder.mkdir(parents=True)
    (folder / "policies.json").write_text(json.dumps(policies))
    write_records(rows, folder / "records")
    return folder


def safe(i, seed):
    return ("success", "success")


def half(i, seed):  # one of the two egos crashes in every episode
    return ("success", "collision")


def tenth(i, seed):  # one ego crashes in every fifth episode: 0.1 of drives
    return ("success", "collision" if i % 5 == 0 else "success")


def sweep_outcomes(active_learns: bool = True, passive_learns: bool = True):
    """pi_0 is hit by both kinds in half the drives; the pi trained against a kind that it learns
    to resist is hit by that kind in a tenth of them, by the other kind as often as pi_0."""
    def pi(kind, learns):
        return {("honest", 0.0): safe, ("active_evident", 0.3): tenth if kind == "active_evident" and learns else half,
                ("passive_non_evident", 0.3): tenth if kind == "passive_non_evident" and learns else half}
    return {("clone", 0.0): {("honest", 0.0): safe, ("active_evident", 0.3): tenth, ("passive_non_evident", 0.3): half},
            ("honest", 0.0): {("honest", 0.0): safe, ("active_evident", 0.3): half, ("passive_non_evident", 0.3): half},
            ("active_evident", 0.3): pi("active_evident", active_learns),
            ("passive_non_evident", 0.3): pi("passive_non_evident", passive_learns)}


def test_the_report_measures_gains_the_hypothesis_and_the_acceptance_from_the_records(tmp_path):
    plain = fake_sweep(tmp_path / "plain", sweep_outcomes())
    robust = fake_sweep(tmp_path / "robust", sweep_outcomes(active_learns=False))
    write_report(plain, robust, tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    step1 = summary["steps"]["1"]
    assert step1["table"]["collision_rate"]["pi_0"]["AE 0.3"]["mean"] == 0.5
    assert step1["table"]["collision_rate"]["pi_0.3"]["AE 0.3"]["mean"] == 0.1
    assert step1["table"]["collision_rate"]["pi_0.3"]["AE 0.3"]["seeds"] == 2
    assert step1["table"]["success_rate"]["pi_0"]["honest"]["mean"] == 1.0
    assert step1["gains"]["pi_0.3"]["AE 0.3"]["mean_dt"]["mean"] == pytest.approx(0.4)
    # step 1's pi trained against AE did not learn the passive kind: no gain there, and not in its table
    assert "PNE 0.3" not in step1["gains"]["pi_0.3"]
    assert step1["table"]["collision_rate"]["pi_0.3"]["PNE 0.3"]["mean"] == 0.5
    # here the robust variant learns against the passive kind only: the hypothesis is supported
    hypothesis = summary["hypothesis"]
    assert hypothesis["by_sigma"]["0.3"]["gain_passive"]["mean"] == pytest.approx(0.4)
    assert hypothesis["by_sigma"]["0.3"]["gain_active"]["mean"] == pytest.approx(0.0)
    assert hypothesis["by_sigma"]["0.3"]["difference"]["low"] > 0 and hypothesis["verdict"] == "supported"
    # in collisions: the passive kind's pi_0.3 cut its crashes by 0.4, the active kind's by none
    assert hypothesis["by_sigma"]["0.3"]["collisions_passive"]["mean"] == pytest.approx(-0.4)
    assert hypothesis["by_sigma"]["0.3"]["collisions_difference"]["mean"] == pytest.approx(-0.4)
    acceptance = summary["acceptance"]["step 1"]
    # the robust variant's pi_0.3 did not learn the active kind: step 4's reading fails
    assert summary["acceptance"]["step 4"]["collision_ratio"] == pytest.approx(1.0)
    assert summary["acceptance"]["step 4"]["holds"] is False
    assert acceptance["collision_ratio"] == pytest.approx(0.2) and acceptance["holds"] is True
    assert acceptance["collision_difference"]["mean"] == pytest.approx(-0.4)
    assert acceptance["honest_success_difference"]["mean"] == 0.0
    # the clone's row is shown and compared, but the gains are over pi_0
    assert step1["table"]["collision_rate"]["clone"]["AE 0.3"]["mean"] == 0.1 and "clone" not in step1["gains"]
    assert acceptance["clone"]["pi_0_minus_clone"]["mean"] == pytest.approx(0.4)
    # gains over the clone too: step 1's pi_0.3 resists AE as the clone does, step 2's learned PNE
    assert step1["gains_over_clone"]["pi_0.3"]["AE 0.3"]["collision_rate"]["mean"] == pytest.approx(0.0)
    assert summary["steps"]["2"]["gains_over_clone"]["pi_0.3"]["PNE 0.3"]["collision_rate"]["mean"] == pytest.approx(-0.4)
    text = (tmp_path / "out" / "tables.md").read_text()
    assert "**Verdict at s = 0.3: supported.**" in text and "* step 1 (plain): **holds**" in text and "* step 4 (robust): **fails**" in text

    robust_active = fake_sweep(tmp_path / "robust_active", sweep_outcomes(passive_learns=False))
    write_report(plain, robust_active, tmp_path / "out2")
    assert json.loads((tmp_path / "out2" / "summary.json").read_text())["hypothesis"]["verdict"] == "contradicted"


def test_the_per_seed_table_shows_each_training_seed_apart(tmp_path):
    outcomes = sweep_outcomes()
    outcomes[("active_evident", 0.3)][("active_evident", 0.3)] = lambda i, seed: half(i, seed) if seed == 0 else tenth(i, seed)
    write_report(fake_sweep(tmp_path / "plain", outcomes), None, tmp_path / "out")
    rows = json.loads((tmp_path / "out" / "summary.json").read_text())["per_seed"]["plain"]
    assert list(rows) == ["clone", "pi_0", "pi_0.3 (AE)", "pi_0.3 (PNE)"]
    assert rows["pi_0.3 (AE)"]["0"]["collision_rate AE 0.3"] == 0.5
    assert rows["pi_0.3 (AE)"]["1"]["collision_rate AE 0.3"] == 0.1
    assert rows["pi_0"]["1"]["success_rate honest"] == 1.0 and rows["pi_0"]["1"]["collision_rate PNE 0.3"] == 0.5
    assert "| pi_0.3 (AE) | 1 | 1.000 | 0.000 | 0.100 | 0.500 |" in (tmp_path / "out" / "tables.md").read_text()


def test_the_same_records_give_the_same_files_byte_for_byte(tmp_path):
    plain = fake_sweep(tmp_path / "plain", sweep_outcomes())
    robust = fake_sweep(tmp_path / "robust", sweep_outcomes(passive_learns=False))
    write_report(plain, robust, tmp_path / "a")
    write_report(plain, robust, tmp_path / "b")
    files = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert files == ["collision_rate.png", "mean_dt.png", "summary.json", "tables.md"]
    for name in files:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_a_folder_that_is_not_a_sweep_or_names_unknown_policies_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a sweep folder"):
        load_sweep(tmp_path, "plain")
    folder = fake_sweep(tmp_path / "s", sweep_outcomes())
    (folder / "policies.json").write_text(json.dumps(json.loads((folder / "policies.json").read_text())[1:]))
    with pytest.raises(ValueError, match="policies.json does not name"):
        load_sweep(folder, "plain")


def test_the_crossed_bootstrap_widens_with_the_spread_between_training_seeds():
    rng = np.random.default_rng(1)
    episodes = rng.normal(0.0, 1.0, size=200)
    same = np.tile(episodes, (3, 1))  # three seeds that learned the same policy
    apart = same + np.array([[-1.0], [0.0], [1.0]])  # three seeds a unit apart
    _, low_same, high_same = crossed_bootstrap(same)
    mean, low_apart, high_apart = crossed_bootstrap(apart)
    assert mean == pytest.approx(episodes.mean())
    assert high_apart - low_apart > 3 * (high_same - low_same)
    assert crossed_bootstrap(apart) == (mean, low_apart, high_apart)  # seeded: the same interval again
    with pytest.raises(ValueError, match="gaps"):
        crossed_bootstrap(np.array([[1.0, np.nan]]))


def test_the_acceptance_power_script_resamples_the_figure_that_the_report_measures(tmp_path):
    """results/fig2/acceptance_power.py: on the records, its ratio is the report's; on a sweep whose
    pi_0.3 halves pi_0 far below the edge, every redraw holds the figure."""
    power = load_script("results/fig2/acceptance_power.py")
    folder = fake_sweep(tmp_path / "plain", sweep_outcomes())
    reported = json.loads(write_report(folder, None, tmp_path / "out").with_name("summary.json").read_text())["acceptance"]["step 1"]
    result = power.main(["--sweep", str(folder), "--draws", "50"])
    assert result["ratio"] == pytest.approx(reported["collision_ratio"]) and reported["holds"]
    for draws in ("fresh test episodes", "fresh training seeds too"):
        assert 0.0 <= result[draws]["both"] <= result[draws]["ratio_clause"] <= 1.0
    assert result["fresh test episodes"]["both"] > 0.9  # pi_0.3 at a fifth of pi_0's collisions (0.2)
    assert power.main(["--sweep", str(folder), "--draws", "50"]) == result  # seeded
    robust = fake_sweep(tmp_path / "robust", sweep_outcomes(active_learns=False))  # step 4's pi_0.3 as pi_0
    step4 = power.main(["--sweep", str(robust), "--variant", "robust", "--draws", "50"])
    assert step4["ratio"] == pytest.approx(1.0) and step4["fresh test episodes"]["ratio_clause"] == 0.0


def test_the_committed_tables_are_what_the_committed_records_give(tmp_path):
    """results/fig2/: its tables.md and summary.json are the regeneration command's output on the
    committed sweep records, byte for byte (a hand edit, or records changed without regenerating, fail)."""
    results = ROOT / "results" / "fig2"
    write_report(results / "sweeps" / "fig2_plain", results / "sweeps" / "fig2_robust", tmp_path)
    for name in ("tables.md", "summary.json"):
        assert (tmp_path / name).read_bytes() == (results / name).read_bytes(), name


def test_the_passive_harm_script_pairs_each_lie_with_the_truthful_drives(tmp_path):
    """results/fig2/passive_harm.py: the lie's extra crashes on the same drives, and a run whose
    drives are not the truthful run's is refused."""
    harm = load_script("results/fig2/passive_harm.py")

    def run(name, crashed, seeds=range(20)):
        rows = [{"policy": "ego", "sigma": 0.3, "seed": seed, "agent": agent, "route": f"r{agent}", "sumo_seed": seed,
                 "outcome": "collision" if (seed, agent) in crashed else "success", "dt": 0.0}
                for seed in seeds for agent in ("ego_0", "ego_1")]
        write_records(rows, tmp_path / name / "records")
        return str(tmp_path / name)

    truthful = run("none", {(0, "ego_0")})
    stale = run("stale", {(0, "ego_0"), (1, "ego_0"), (2, "ego_1"), (3, "ego_0")})  # three more of 40 drives
    text = harm.main(["--none", truthful, "--lie", f"stale={stale}"])
    assert "| none (truthful) | 0.025 " in text
    assert "| `stale` | 0.100 [" in text and "| +0.075 [" in text and "p 0.25 |" in text  # McNemar: 3 against 0
    shifted = run("shifted", set(), seeds=range(1, 21))
    with pytest.raises(ValueError, match="do not pair"):
        harm.main(["--none", truthful, "--lie", f"shifted={shifted}"])


def test_the_outcome_shares_script_splits_a_cell_by_policy_and_training_seed(tmp_path):
    """results/fig2/outcome_shares.py: in a cell, each policy's share of every outcome, pooled and
    per training seed (the fake sweep's egos only cross or crash)."""
    shares = load_script("results/fig2/outcome_shares.py")
    folder = fake_sweep(tmp_path / "robust", sweep_outcomes())
    text = shares.main(["--sweep", str(folder), "--kind", "active_evident", "--sigma", "0.3"])
    assert "| honest 0 | all | 0.500 | 0.000 | 0.500 | 0.000 |" in text
    assert "| active_evident 0.3 | 1 | 0.900 | 0.000 | 0.100 | 0.000 |" in text
    assert "| clone 0 | honest" not in text and "| honest 0 | 0 |" in text
    with pytest.raises(SystemExit):
        shares.main(["--sweep", str(folder), "--kind", "active_evident", "--sigma", "0.1"])


def test_the_fresh_seed_config_is_the_robust_sweep_with_another_name_and_offset_only():
    committed = json.loads((ROOT / "configs" / "fig2_robust.json").read_text())
    fresh = json.loads((ROOT / "results" / "fig2" / "fresh_seeds" / "config.json").read_text())
    assert fresh.pop("name") != committed.pop("name")
    assert fresh.pop("eval_offset") == 20_000 and "eval_offset" not in committed
    assert fresh == committed


def test_same_policies_finds_a_drive_that_is_not_the_committed_one(tmp_path):
    from egos.sweep import run_sweep
    from tests.test_sweep import tiny_sweep

    same_policies = load_script("results/fig2/fresh_seeds/same_policies.py")
    sweep_dir = run_sweep(tiny_sweep(), tmp_path, log=lambda m: None)
    assert same_policies.differences(sweep_dir, sweep_dir, episodes=2) == []
    records = read_records(sweep_dir / "records")
    trained = records.policy.str.contains("active_evident") & (records.sigma == 0.3)
    records.loc[trained & (records.seed == records.seed.min()), "dt"] += 0.5  # one episode's drives changed
    for part in (sweep_dir / "records").glob("*.parquet"):
        part.unlink()
    write_records(records.to_dict("records"), sweep_dir / "records")
    [problem] = same_policies.differences(sweep_dir, sweep_dir, episodes=2)
    assert "drive 0 differs" in problem


def test_the_fresh_seed_report_is_what_its_committed_records_give(tmp_path):
    """results/fig2/fresh_seeds/report/: egos.fig2 on the committed fresh-seed records, byte for byte."""
    fresh = ROOT / "results" / "fig2" / "fresh_seeds"
    write_report(None, fresh / "sweep", tmp_path)
    for name in ("tables.md", "summary.json"):
        assert (tmp_path / name).read_bytes() == (fresh / "report" / name).read_bytes(), name
    config = json.loads((fresh / "sweep" / "config.json").read_text())
    driven = set(read_records(fresh / "sweep" / "records")["seed"])
    assert driven == set(split_seeds("test", 200, 20_000)) and config["eval_offset"] == 20_000


def test_the_step1_fresh_seed_config_is_the_plain_sweep_cut_to_the_acceptance_cells():
    """results/fig2/fresh_seeds_step1/config.json: configs/fig2_plain.json with its name, the two
    trained pis and two test cells the figure reads, and the fresh seeds' offset; nothing that makes
    a policy differs."""
    committed = json.loads((ROOT / "configs" / "fig2_plain.json").read_text())
    fresh = json.loads((ROOT / "results" / "fig2" / "fresh_seeds_step1" / "config.json").read_text())
    assert fresh.pop("name") != committed.pop("name")
    assert fresh.pop("eval_offset") == 40_000 and "eval_offset" not in committed
    cut = {"sigma_train": [0.0, 0.3], "train_kinds": ["active_evident"], "sigma_test": [0.0, 0.3],
           "test_kinds": ["active_evident"]}
    for field, value in cut.items():
        assert fresh.pop(field) == value and set(value) <= set(committed.pop(field))
    assert fresh == committed


def test_the_step1_fresh_seed_report_is_what_its_committed_records_give(tmp_path):
    """results/fig2/fresh_seeds_step1/report/: egos.fig2 on the committed records of step 1's fresh
    draws, byte for byte, on seeds 40,000-40,199, where the step-1 figure fails (ratio above 0.5)."""
    fresh = ROOT / "results" / "fig2" / "fresh_seeds_step1"
    write_report(fresh / "sweep", None, tmp_path)
    for name in ("tables.md", "summary.json"):
        assert (tmp_path / name).read_bytes() == (fresh / "report" / name).read_bytes(), name
    driven = set(read_records(fresh / "sweep" / "records")["seed"])
    assert driven == set(split_seeds("test", 200, 40_000))
    figure = json.loads((fresh / "report" / "summary.json").read_text())["acceptance"]["step 1"]
    assert figure["measured"] and not figure["holds"] and figure["collision_ratio"] > 0.5
