"""The paper's sweep (eq. 7-8): train pi_i for each sigma_i, then drive every pi_i at every sigma_j.

    python -m egos.sweep --config configs/fig2_step1_active_evident.json [--out runs]

The sweep folder ``OUT/sweep-<name>/`` is fixed by the config's name, so running the same
command again resumes it: a policy whose final checkpoint exists is not retrained, an
evaluation cell (policy, kind, sigma_test) already recorded in ``progress.json`` is not driven
again, and a cell cut off by a kill is driven again from the start: its records are one part
named after the cell, written when the cell is complete, so a second drive replaces rather than
duplicates them. At the end the sigma_train x sigma_test tables are written (``tables.md``, heatmaps).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path

from arena.config import EnvConfig, _require, config_from_dict, config_to_dict
from arena.records import read_records
from arena.registry import require_visible_attacks
from arena.splits import EVALUATION_SPLITS, split_seeds
from egos.evaluate import cells, evaluate
from egos.tables import write_tables
from egos.train import TrainConfig, train


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    name: str
    """Names the sweep folder (so the same config resumes the same sweep)."""
    sigma_train: tuple[float, ...] = (0.0, 0.2, 0.4)
    train_kinds: tuple[str, ...] = ("active_evident",)
    """Adversary kinds (equal weights) that sigma_train brings into training."""
    sigma_test: tuple[float, ...] = (0.0, 0.2, 0.4)
    test_kinds: tuple[str, ...] = ("active_evident",)
    episodes: int = 200
    """Evaluation episodes per cell (the same seeds for every policy and cell)."""
    eval_split: str = "test"
    """The seed split the cells are driven on (``arena.splits``): "test" for the reported table,
    "tune" while choosing a recipe."""
    train: TrainConfig = TrainConfig()
    """Every pi_i's training config (its env's sigma and adversary mix are the sweep's); a shared
    warm start goes in ``train.learner.init``, so the policies share one clone."""

    def __post_init__(self) -> None:
        _require(bool(self.name) and "/" not in self.name, "name", "must be a non-empty folder name")
        _require(len(self.sigma_train) > 0, "sigma_train", "needs at least one value")
        _require(self.episodes > 0, "episodes", f"must be positive, got {self.episodes}")
        _require(self.eval_split in EVALUATION_SPLITS, "eval_split",
                 f"must be one of {EVALUATION_SPLITS}, got {self.eval_split!r}")


def _write_json(path: Path, data) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)


def _env_against(sweep: SweepConfig, sigma: float, kinds) -> EnvConfig:
    """The sweep's env with ``kinds`` (equal weights) at adversary share ``sigma``."""
    return dataclasses.replace(sweep.train.env, sigma=sigma,
                               adversaries=dataclasses.replace(sweep.train.env.adversaries, mix={k: 1.0 for k in kinds}))


def policy_config(sweep: SweepConfig, sigma: float) -> TrainConfig:
    return dataclasses.replace(sweep.train, env=_env_against(sweep, sigma, sweep.train_kinds))


def check_visible_attacks(sweep: SweepConfig) -> None:
    """Before anything trains: every lie of every training env and test cell changes a field of
    the policies' observation (``arena.registry.require_visible_attacks``), else a ConfigError."""
    for sigma in sweep.sigma_train:
        require_visible_attacks(policy_config(sweep, sigma).env)
    for kind, sigma in cells(list(sweep.sigma_test), list(sweep.test_kinds)):
        if kind != "honest":
            require_visible_attacks(_env_against(sweep, sigma, [kind]))


def final_checkpoint(run_dir: Path, budget: int) -> Path | None:
    latest = run_dir / "checkpoints" / "latest.json"
    if not latest.is_file():
        return None
    info = json.loads(latest.read_text())
    return run_dir / "checkpoints" / info["checkpoint"] if info["agent_steps"] >= budget else None


def run_sweep(sweep: SweepConfig, out: str | Path = "runs", log=print) -> Path:
    check_visible_attacks(sweep)
    sweep_dir = Path(out) / f"sweep-{sweep.name}"
    sweep_dir.mkdir(parents=True, exist_ok=True)
    _write_json(sweep_dir / "config.json", config_to_dict(sweep))
    progress_file = sweep_dir / "progress.json"
    progress = json.loads(progress_file.read_text()) if progress_file.is_file() else {"evaluated": []}
    policies = []
    for sigma in sweep.sigma_train:
        run_dir = sweep_dir / f"pi_sigma{sigma:g}"
        config = policy_config(sweep, sigma)
        checkpoint = final_checkpoint(run_dir, config.budget)
        if checkpoint is None:
            log(f"training pi for sigma_train {sigma:g}")
            train(config, run_dir=run_dir)
            checkpoint = final_checkpoint(run_dir, config.budget)
        else:
            log(f"pi for sigma_train {sigma:g}: trained ({checkpoint.name}), skipped")
        policies.append(str(checkpoint))
    seeds = split_seeds(sweep.eval_split, sweep.episodes)
    for policy in policies:
        for kind, sigma in cells(list(sweep.sigma_test), list(sweep.test_kinds)):
            key = f"{policy}|{kind}|{sigma:g}"
            if key in progress["evaluated"]:
                continue
            evaluate([policy], [sigma], [kind] if kind != "honest" else [], seeds,
                     scenario=sweep.train.env.scenario, records_dir=sweep_dir / "records", run=sweep_dir.name,
                     named_parts=True)
            progress["evaluated"].append(key)
            _write_json(progress_file, progress)
    tables = write_tables(read_records(sweep_dir / "records"), sweep_dir)
    log(f"sigma tables: {tables.resolve()}")
    return sweep_dir


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", required=True, help="JSON file of SweepConfig fields")
    parser.add_argument("--out", default="runs")
    args = parser.parse_args(argv)
    sweep = config_from_dict(SweepConfig, json.loads(Path(args.config).read_text()))
    return run_sweep(sweep, args.out)


if __name__ == "__main__":
    main()
