"""The sweep: pi_i for each sigma_i, every pi_i at every sigma_j, resumable."""
from __future__ import annotations

import json

from arena.config import config_from_dict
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
