"""The sweep: pi_i for each sigma_i, every pi_i at every sigma_j, resumable."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from arena.config import ConfigError, config_from_dict, config_to_dict
from arena.records import read_records
from egos.sweep import SweepConfig, run_sweep


def tiny_sweep():
    return config_from_dict(SweepConfig, {
        "name": "tiny", "sigma_train": [0.0, 0.3], "train_kinds": ["active_evident"],
        "sigma_test": [0.0, 0.3], "test_kinds": ["active_evident"], "episodes": 2,
        "train": {"budget": 128, "checkpoint_every": 128, "learner": {"ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1}}}})


def test_sweep_fills_the_table_and_resumes_without_redoing_work(tmp_path):
    messages = []
    sweep_dir = run_sweep(tiny_sweep(), tmp_path, log=messages.append)
    records = read_records(sweep_dir / "records")
    # 2 policies x 2 cells x 2 episodes x 2 egos
    assert len(records) == 16
    assert sorted(records["sigma_train"].unique()) == [0.0, 0.3]
    assert (sweep_dir / "tables.md").read_text().count("sigma_train") >= 2
    checkpoints = sorted(p.stat().st_mtime_ns for p in sweep_dir.rglob("weights.safetensors"))

    messages.clear()
    run_sweep(tiny_sweep(), tmp_path, log=messages.append)
    assert sum("skipped" in m for m in messages) == 2  # no policy retrained
    assert len(read_records(sweep_dir / "records")) == 16  # no cell driven twice
    assert sorted(p.stat().st_mtime_ns for p in sweep_dir.rglob("weights.safetensors")) == checkpoints

    # a changed recipe does not resume this sweep (its records would mix two recipes); resources may change
    progress = (sweep_dir / "progress.json").read_bytes()
    changed = config_to_dict(tiny_sweep())
    changed["train"]["budget"], changed["sigma_test"] = 256, [0.0, 0.5]
    with pytest.raises(ConfigError, match=r"sigma_test, train.budget: differs from the config that started"):
        run_sweep(config_from_dict(SweepConfig, changed), tmp_path, log=messages.append)
    assert (sweep_dir / "progress.json").read_bytes() == progress  # nothing lost
    faster = config_to_dict(tiny_sweep())
    faster["eval_workers"], faster["train"]["runtime"]["update_threads"] = 1, 2
    run_sweep(config_from_dict(SweepConfig, faster), tmp_path, log=messages.append)
    assert len(read_records(sweep_dir / "records")) == 16


def test_a_cell_killed_before_it_was_recorded_is_driven_again_without_duplicates(tmp_path):
    sweep_dir = run_sweep(tiny_sweep(), tmp_path, log=lambda m: None)
    progress = json.loads((sweep_dir / "progress.json").read_text())
    dropped = progress["evaluated"].pop()  # killed after its records were written, before it was marked done
    (sweep_dir / "progress.json").write_text(json.dumps(progress))
    run_sweep(tiny_sweep(), tmp_path, log=lambda m: None)
    assert dropped in json.loads((sweep_dir / "progress.json").read_text())["evaluated"]
    records = read_records(sweep_dir / "records")
    assert len(records) == 16
    assert not records.duplicated(["policy", "sigma", "adversary_mix", "seed", "agent"]).any()


def test_a_sweep_whose_lie_the_policy_cannot_see_fails_before_training(tmp_path):
    """fake_turn_signal changes only the blinker bits: for an observation without "signals" the
    passive kind's lie is no lie, so the sweep refuses to start (and says which field to add);
    with the field it passes the check."""
    import dataclasses

    import pytest

    from arena.config import ConfigError
    from arena.observation import observed_cam_fields
    from arena.registry import attack_changes
    from egos.sweep import check_visible_attacks

    assert attack_changes("fake_turn_signal") == {"signals"} and "signals" not in observed_cam_fields(
        tiny_sweep().train.env.observation)
    blind = dataclasses.replace(tiny_sweep(), train_kinds=("passive_non_evident",), test_kinds=("passive_non_evident",))
    with pytest.raises(ConfigError, match=r"adversaries.attacks.passive_non_evident: 'fake_turn_signal' changes only "
                                          r"\['signals'\].*observation.extra_fields"):
        run_sweep(blind, tmp_path, log=lambda m: None)
    assert not list(tmp_path.rglob("*.safetensors"))  # nothing trained
    seeing = config_from_dict(SweepConfig, {**json.loads(json.dumps(dataclasses.asdict(blind))),
                                            "train": {"env": {"observation": {"extra_fields": ["signals"]}}}})
    check_visible_attacks(seeing)


def test_an_evaluation_of_a_checkpoint_that_cannot_see_a_lie_fails_before_driving(tmp_path):
    import pytest

    from arena.config import ConfigError
    from egos.evaluate import evaluate

    sweep_dir = run_sweep(tiny_sweep(), tmp_path, log=lambda m: None)  # its policies observe no signals
    policy = next(sweep_dir.rglob("meta.json")).parent
    with pytest.raises(ConfigError, match="fake_turn_signal"):
        evaluate([str(policy)], [0.3], ["passive_non_evident"], [100_000], records_dir=tmp_path / "r", run="x")
    assert not (tmp_path / "r").exists()


OBSERVATION = {"extra_fields": ["heading", "signals", "present"]}


def seeded_sweep(tmp_path, warm_fields=None, **fields):
    """Two training seeds, two kinds, a tiny warm start per seed (``warm_fields`` added to its config)."""
    warm = tmp_path / "warm.json"
    warm.write_text(json.dumps({"teacher": "cam_trusting", "episodes": 2, "epochs": 1, "tune_episodes": 0,
                                "env": {"observation": OBSERVATION}, **(warm_fields or {})}))
    return config_from_dict(SweepConfig, {
        "name": "seeded", "sigma_train": [0.0, 0.3], "train_kinds": ["active_evident", "passive_non_evident"],
        "sigma_test": [0.0], "test_kinds": [], "episodes": 1, "seeds": [3, 4], "warm_start": str(warm),
        "train": {"budget": 64, "checkpoint_every": 64, "env": {"observation": OBSERVATION},
                  "learner": {"ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1}}}, **fields})


def test_each_seed_makes_its_warm_start_once_and_every_kind_shares_its_pi_0(tmp_path):
    from egos.checkpoint import read_meta

    messages = []
    sweep = seeded_sweep(tmp_path)
    sweep_dir = run_sweep(sweep, tmp_path, log=messages.append)
    policies = json.loads((sweep_dir / "policies.json").read_text())
    # per seed: its clone (driven, not trained), pi_0, and one pi per kind at sigma 0.3
    assert [(p["seed"], p["train_kind"], p["sigma_train"]) for p in policies] == [
        (s, k, sigma) for s in (3, 4) for k, sigma in
        (("clone", 0.0), ("honest", 0.0), ("active_evident", 0.3), ("passive_non_evident", 0.3))]
    records = read_records(sweep_dir / "records")
    assert sorted(records["policy"].unique()) == sorted(p["policy"] for p in policies)  # names tell seeds apart
    for entry in policies:
        if entry["train_kind"] == "clone":
            assert entry["checkpoint"] == f"s{entry['seed']}-warm-start/checkpoint"
            continue
        config = read_meta(sweep_dir / entry["checkpoint"])["config"]
        assert config["seed"] == entry["seed"]
        assert config["env"]["sigma"] == entry["sigma_train"]
        if entry["train_kind"] != "honest":
            assert config["env"]["adversaries"]["mix"] == {entry["train_kind"]: 1.0}
        warm = sweep_dir / f"s{entry['seed']}-warm-start"
        assert config["learner"]["init"] == str(warm / "checkpoint")  # its own seed's clone
        assert json.loads((warm / "config.json").read_text())["seed"] == entry["seed"]
    clones = sorted(p.stat().st_mtime_ns for p in sweep_dir.glob("s*-warm-start/checkpoint/weights.safetensors"))
    assert len(clones) == 2
    wall = json.loads((sweep_dir / "progress.json").read_text())["wall_s"]
    assert {"s3-warm-start", "s4-warm-start", "s3-pi-sigma0", "s4-pi-passive_non_evident-sigma0.3"} <= set(wall)
    # seed by seed: seed 3's cells were driven before seed 4's warm start was made
    assert min(p.stat().st_mtime_ns for p in (sweep_dir / "records").iterdir()) < \
        (sweep_dir / "s4-warm-start" / "config.json").stat().st_mtime_ns

    messages.clear()
    run_sweep(sweep, tmp_path, log=messages.append)
    assert sum("warm start" in m and "skipped" in m for m in messages) == 2
    assert sum("trained" in m and "skipped" in m for m in messages) == 6
    assert sorted(p.stat().st_mtime_ns for p in sweep_dir.glob("s*-warm-start/checkpoint/weights.safetensors")) == clones


def test_a_warm_start_that_is_missing_or_does_not_fit_the_training_env_is_refused(tmp_path):
    import pytest

    from arena.config import ConfigError

    with pytest.raises(ConfigError, match="warm_start: no such config file: .*nowhere.json"):
        seeded_sweep(tmp_path, warm_start=str(tmp_path / "nowhere.json"))
    with pytest.raises(ConfigError, match=r"train.env.observation: must be the warm start's"):
        seeded_sweep(tmp_path, train={"env": {"observation": {"extra_fields": ["signals"]}}})
    with pytest.raises(ConfigError, match="train.learner.init: must be null with a warm_start"):
        seeded_sweep(tmp_path, train={"env": {"observation": OBSERVATION}, "learner": {"init": "zoo/teacher_d_clone"}})
    cloning = {"env": {"observation": OBSERVATION}, "learner": {"cloning": {"weight": 0.1}}}
    assert seeded_sweep(tmp_path, train=cloning).train.learner.cloning.weight == 0.1  # the warm start's demonstrations
    with pytest.raises(ConfigError, match="train.learner.cloning.weight: needs labelled states"):
        seeded_sweep(tmp_path, warm_start="", train=cloning)
    (tmp_path / "broken.json").write_text('{"episodes": -1}')
    with pytest.raises(ConfigError, match=r"warm_start \(.*broken.json\): episodes"):
        seeded_sweep(tmp_path, warm_start=str(tmp_path / "broken.json"))
    assert not list(tmp_path.rglob("*.safetensors"))


def test_a_trained_sweep_copied_under_another_name_is_driven_on_fresh_seeds_without_training(tmp_path):
    import dataclasses
    import shutil

    first = run_sweep(tiny_sweep(), tmp_path, log=lambda m: None)
    fresh = dataclasses.replace(tiny_sweep(), name="tiny_fresh", eval_offset=500)
    fresh_dir = tmp_path / "sweep-tiny_fresh"
    for trained in first.glob("s*-*"):  # warm starts, refits and pis: not the records, progress or config
        shutil.copytree(trained, fresh_dir / trained.name)
    messages = []
    run_sweep(fresh, tmp_path, log=messages.append)
    assert sum("skipped" in m for m in messages) == 2 and not any(m.startswith("training") for m in messages)
    old, new = read_records(first / "records"), read_records(fresh_dir / "records")
    assert sorted(old["seed"].unique()) == [0, 1] and sorted(new["seed"].unique()) == [500, 501]
    assert sorted(new["policy"].unique()) == sorted(old["policy"].unique())  # the same names: egos.fig2 pairs them
    with pytest.raises(ConfigError, match="eval_offset: split 'test': 2 seeds from offset 99999"):
        dataclasses.replace(tiny_sweep(), eval_offset=99_999)


def test_pieces_copied_in_from_another_recipe_are_refused_before_anything_is_driven(tmp_path):
    """A folder without a config.json of its own (trained pieces copied in, as for fresh seeds) still
    reuses only pieces made by this recipe: each warm start and pi is checked by its own config.json
    (runtime fields may differ), a pi's start by its place in the sweep, not the folder it came from."""
    import dataclasses
    import shutil

    sweep = seeded_sweep(tmp_path, seeds=[3], train_kinds=["active_evident"])
    first = run_sweep(sweep, tmp_path / "first", log=lambda m: None)

    def copied(name, **fields):
        fresh = dataclasses.replace(sweep, name=name, eval_offset=500, **fields)
        for piece in first.glob("s3-*"):
            shutil.copytree(piece, tmp_path / f"sweep-{name}" / piece.name)
        return fresh

    slower = copied("slower", train=dataclasses.replace(sweep.train, learner=dataclasses.replace(
        sweep.train.learner, ppo=dataclasses.replace(sweep.train.learner.ppo, learning_rate=1e-5))))
    with pytest.raises(ConfigError, match=r"^learner.ppo.learning_rate: differs from the config that trained "
                                          r".*sweep-slower/s3-pi-sigma0 "):
        run_sweep(slower, tmp_path, log=lambda m: None)
    assert not (tmp_path / "sweep-slower" / "records").exists() and not (tmp_path / "sweep-slower" / "config.json").exists()

    warm = tmp_path / "warm.json"
    recipe = json.loads(warm.read_text())
    warm.write_text(json.dumps({**recipe, "epochs": 2}))
    other_clone = copied("other_clone")
    with pytest.raises(ConfigError, match=r"warm_start \(.*warm.json\): epochs: differs from the config that made "
                                          r".*sweep-other_clone/s3-warm-start"):
        run_sweep(other_clone, tmp_path, log=lambda m: None)
    warm.write_text(json.dumps(recipe))

    messages = []
    faster = copied("same", train=dataclasses.replace(sweep.train, runtime=dataclasses.replace(
        sweep.train.runtime, update_threads=2)))
    run_sweep(faster, tmp_path, log=messages.append)  # the same recipe, run faster: every piece reused
    assert sum("skipped" in m for m in messages) == 3 and not any(m.startswith("training") for m in messages)
    assert sorted(read_records(tmp_path / "sweep-same" / "records")["seed"].unique()) == [500]

    # a pi copied in unfinished (its run cut off where it came from) is this recipe's: trained again here
    copied("unfinished")
    unfinished = tmp_path / "sweep-unfinished" / "s3-pi-active_evident-sigma0.3"
    (unfinished / "checkpoints" / "latest.json").unlink()
    messages.clear()
    run_sweep(dataclasses.replace(sweep, name="unfinished", eval_offset=500), tmp_path, log=messages.append)
    assert "training s3-pi-active_evident-sigma0.3" in messages and sum("skipped" in m for m in messages) == 2
    written = json.loads((unfinished / "config.json").read_text())["learner"]["init"]
    assert Path(written).parts[-3:] == ("sweep-unfinished", "s3-warm-start", "checkpoint")
    # one of another recipe is refused like a finished one
    slower_unfinished = copied("slower_unfinished", train=slower.train)
    for piece in (tmp_path / "sweep-slower_unfinished").glob("s3-pi-*"):
        (piece / "checkpoints" / "latest.json").unlink()
    with pytest.raises(ConfigError, match=r"^learner.ppo.learning_rate: differs from the config that trained "):
        run_sweep(slower_unfinished, tmp_path, log=lambda m: None)


def test_cells_driven_by_two_processes_give_the_records_of_one(tmp_path):
    import dataclasses

    one = read_records(run_sweep(tiny_sweep(), tmp_path / "one", log=lambda m: None) / "records")
    two = read_records(run_sweep(dataclasses.replace(tiny_sweep(), eval_workers=2), tmp_path / "two",
                                 log=lambda m: None) / "records")
    key = ["policy", "sigma", "adversary_mix", "seed", "agent"]
    one, two = (r.drop(columns=["run"]).sort_values(key).reset_index(drop=True) for r in (one, two))
    assert len(one) == 16
    assert one.equals(two)


def test_a_refit_starts_each_pi_from_its_clone_fitted_again_on_its_own_traffic(tmp_path):
    import pytest

    from arena.config import ConfigError
    from egos.checkpoint import read_meta
    from egos.learner import load_demonstrations

    messages = []
    sweep = seeded_sweep(tmp_path, {"value_coef": 0.0}, seeds=[3], train_kinds=["active_evident"],
                         refit_teacher="cam_trusting@D", refit_episodes=2)
    sweep_dir = run_sweep(sweep, tmp_path, log=messages.append)
    clone = sweep_dir / "s3-warm-start" / "checkpoint"
    stored = len(load_demonstrations(clone)[1])
    for folder, sigma in (("s3-pi-sigma0", 0.0), ("s3-pi-active_evident-sigma0.3", 0.3)):
        refit = sweep_dir / f"{folder}-refit"
        summary = json.loads((refit / "summary.json").read_text())
        assert summary["refit_of"] == {"checkpoint": str(clone), "transitions": stored}
        assert summary["teacher"] == "cam_trusting@D" and summary["episodes"] == 2
        # the clone's states, then the teacher's two new drives on the pi's traffic, all kept
        assert len(load_demonstrations(refit / "checkpoint")[1]) == summary["transitions"] > stored
        config = json.loads((refit / "config.json").read_text())
        assert config["env"]["sigma"] == sigma and config["seed"] == 3 and config["tune_episodes"] == 0
        pi = sweep_dir / folder / "checkpoints" / "step-000000064"
        assert read_meta(pi)["config"]["learner"]["init"] == str(refit / "checkpoint")  # PPO starts from the refit
    policies = json.loads((sweep_dir / "policies.json").read_text())
    assert [p["checkpoint"] for p in policies if p["train_kind"] == "clone"] == ["s3-warm-start/checkpoint"]
    assert {"s3-pi-sigma0-refit", "s3-pi-active_evident-sigma0.3-refit"} <= set(
        json.loads((sweep_dir / "progress.json").read_text())["wall_s"])
    messages.clear()
    run_sweep(sweep, tmp_path, log=messages.append)
    assert sum("refit made, skipped" in m for m in messages) == 2
    with pytest.raises(ConfigError, match="refit_teacher: refits each seed's clone: it needs a warm_start"):
        seeded_sweep(tmp_path, warm_start="", refit_teacher="cam_trusting@D")
    with pytest.raises(ConfigError, match="refit_teacher: "):
        seeded_sweep(tmp_path, refit_teacher="no_such_policy")
    with pytest.raises(ConfigError, match="refit_episodes: must be >= 1"):
        seeded_sweep(tmp_path, refit_episodes=0)
    with pytest.raises(ConfigError, match=r"refit_teacher: needs the warm start's value_coef 0"):
        seeded_sweep(tmp_path, refit_teacher="cam_trusting@D")  # the clone's stored states carry no returns
    from egos.warm_start import load_warm_start_config, main, make_warm_start

    from pathlib import Path

    no_demonstrations = Path(__file__).resolve().parents[1] / "zoo" / "chosen_lies_s0_ego"
    refit = tmp_path / "refit.json"
    refit.write_text(json.dumps({**json.loads((tmp_path / "warm.json").read_text()), "value_coef": 0.0}))
    with pytest.raises(ConfigError, match="a refit needs a checkpoint with stored demonstrations"):
        main(["--config", str(refit), "--run-dir", str(tmp_path / "refused"), "--init", str(no_demonstrations)])
    with pytest.raises(ConfigError, match="value_coef: must be 0 for a refit"):
        make_warm_start(load_warm_start_config(tmp_path / "warm.json", {"value_coef": 0.5}),
                        run_dir=tmp_path / "refused", init=clone)
    assert not (tmp_path / "refused").exists()


def test_a_sweep_does_not_resume_over_a_warm_start_made_from_another_version_of_its_file(tmp_path):
    """The warm-start file is named by its path, so an edit to it would mix clones of two recipes in
    one sweep: a resume compares each finished warm start's own config with the file's contents now
    (its runtime fields may change), and refuses, naming the field, before anything is written."""
    sweep = seeded_sweep(tmp_path, seeds=[3], train_kinds=["active_evident"], sigma_train=[0.0])
    sweep_dir = run_sweep(sweep, tmp_path, log=lambda m: None)
    progress = (sweep_dir / "progress.json").read_bytes()
    warm = tmp_path / "warm.json"
    recipe = json.loads(warm.read_text())
    warm.write_text(json.dumps({**recipe, "episodes": 3}))
    with pytest.raises(ConfigError, match=r"warm_start \(.*warm.json\): episodes: differs from the config that made "
                                          r".*s3-warm-start"):
        run_sweep(sweep, tmp_path, log=lambda m: None)
    assert (sweep_dir / "progress.json").read_bytes() == progress  # nothing lost
    warm.write_text(json.dumps({**recipe, "runtime": {"workers": 1}}))  # how fast, not what
    messages = []
    run_sweep(sweep, tmp_path, log=messages.append)
    assert any("warm start of seed 3: made, skipped" in m for m in messages)
