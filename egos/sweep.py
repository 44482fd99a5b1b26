"""The paper's sweep (eq. 7-8): train pi_i for each sigma_i, then drive every pi_i at every sigma_j.

    python -m egos.sweep --config configs/fig2_plain.json [--out runs]

Seed by seed (``seeds``), so that a sweep stopped part-way leaves whole seeds behind, it makes:

* the seed's warm start (``warm_start``: a warm-start config file, ``egos.warm_start``, made
  with that seed inside the sweep), which every pi of the seed starts from (and, with
  ``train.learner.cloning.weight`` > 0, whose stored demonstrations its cloning term draws from);
* pi_0 (sigma_train 0: honest traffic), shared by every adversary kind, and one pi per kind of
  ``train_kinds`` and sigma_train > 0, trained against that kind alone (with ``refit_teacher``,
  each from its own refit of the seed's clone to that teacher on its training traffic,
  ``<pi>-refit/``);
* every pi, and the seed's clone itself, driven at every test cell (``egos.evaluate.cells``: honest traffic, then each kind
  of ``test_kinds`` at each sigma_test > 0), on the same evaluation seeds for every pi and every
  training seed, so that any two policies compare drive by drive.

The sweep folder ``OUT/sweep-<name>/`` is fixed by the config's name, so running the same
command again resumes it: a warm start or policy whose final checkpoint exists is not made
again, an evaluation cell (policy, kind, sigma_test) already recorded in ``progress.json`` is
not driven again, and a cell cut off by a kill is driven again from the start: its records are
one part named after the cell, written when the cell is complete, so a second drive replaces
rather than duplicates them. A folder resumes only the recipe that started it: a config that
differs from its ``config.json`` (other than in how many processes and threads it uses) is
refused, naming the fields, and so is a warm start, refit or pi already in the folder whose own
``config.json`` is not what this config makes it with (pieces copied in from another sweep
included). ``policies.json`` says which training seed, kind and sigma_train
each recorded policy name stands for (``egos.fig2`` reads it). At the end the per-policy
sigma_train x sigma_test tables are written (``tables.md``, heatmaps).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

from arena.config import ConfigError, EnvConfig, _require, config_drift, config_from_dict, config_to_dict
from arena.records import read_records
from arena.registry import require_visible_attacks
from arena.splits import EVALUATION_SPLITS, split_seeds
from egos.evaluate import cells, evaluate
from egos.learner import check_labelled_states
from egos.policies import record_name, require_teacher
from egos.tables import write_tables
from egos.train import TrainConfig, train


@dataclasses.dataclass(frozen=True)
class SweepConfig:
    name: str
    """Names the sweep folder (so the same config resumes the same sweep)."""
    sigma_train: tuple[float, ...] = (0.0, 0.1, 0.3, 0.5)
    train_kinds: tuple[str, ...] = ("active_evident",)
    """Adversary kinds: one pi per kind and sigma_train > 0, trained against that kind alone;
    sigma_train 0 (honest traffic) gives one pi_0 that every kind shares."""
    sigma_test: tuple[float, ...] = (0.0, 0.1, 0.3, 0.5)
    test_kinds: tuple[str, ...] = ("active_evident",)
    episodes: int = 200
    """Evaluation episodes per cell (the same seeds for every policy, cell and training seed)."""
    eval_split: str = "test"
    """The seed split the cells are driven on (``arena.splits``): "test" for the reported table,
    "tune" while choosing a recipe."""
    eval_offset: int = 0
    """The first evaluation seed's offset in ``eval_split`` (``arena.splits.split_seeds``): 0 drives
    its first ``episodes`` seeds. Another offset drives policies already trained on seeds no
    earlier table used: a sweep of another name, into whose folder the trained sweep's warm
    starts, refits and pis are copied, skips making them and drives every cell there
    (results/fig2/fresh_seeds/)."""
    seeds: tuple[int, ...] = (0,)
    """Training seeds: each makes its own warm start and every pi once (``train.seed`` is
    replaced by it), so the spread between seeds is the learner's."""
    warm_start: str = ""
    """A warm-start config file (``egos.warm_start``, e.g. configs/warm_start.json), made once per
    training seed (its ``seed`` replaced) inside the sweep; every pi of that seed starts from
    its clone (``train.learner.init``). Its env's observation and misbehaviour checks must be
    the training env's. "": no warm start, ``train.learner.init`` as given."""
    train: TrainConfig = TrainConfig()
    """Every pi's training config (its env's sigma and adversary mix, and its seed, are the
    sweep's)."""
    eval_workers: int = 1
    """Processes that drive the evaluation cells side by side (speed only: each cell's records
    are the same whichever process drives it)."""
    refit_teacher: str = ""
    """"": every pi starts from its seed's clone. An ego policy name (e.g. a teacher that acts on
    the misbehaviour checks): before its PPO, each pi's start is that clone fitted again to this
    teacher's labels on the pi's own training traffic (``refit_episodes`` of the teacher's
    drives there, joined to the clone's stored demonstrations; the warm start's fit settings,
    its DAgger rounds included; ``egos.warm_start``'s refit), so a defence that needs more than
    PPO's small steps to learn is in the policy before PPO starts."""
    refit_episodes: int = 600
    """Teacher episodes of each pi's refit, on its training traffic (train-split seeds)."""

    def __post_init__(self) -> None:
        _require(bool(self.name) and "/" not in self.name, "name", "must be a non-empty folder name")
        _require(len(self.sigma_train) > 0, "sigma_train", "needs at least one value")
        _require(len(set(self.sigma_train)) == len(self.sigma_train), "sigma_train", f"has repeats: {self.sigma_train}")
        _require(self.episodes > 0, "episodes", f"must be positive, got {self.episodes}")
        _require(self.eval_split in EVALUATION_SPLITS, "eval_split",
                 f"must be one of {EVALUATION_SPLITS}, got {self.eval_split!r}")
        try:
            split_seeds(self.eval_split, self.episodes, self.eval_offset)
        except ValueError as exc:
            raise ConfigError(f"eval_offset: {exc}") from None
        _require(len(self.seeds) > 0 and len(set(self.seeds)) == len(self.seeds), "seeds",
                 f"needs at least one seed and no repeats, got {self.seeds}")
        _require(self.eval_workers >= 1, "eval_workers", f"must be at least 1, got {self.eval_workers}")
        _require(len(self.train_kinds) > 0 or set(self.sigma_train) == {0.0}, "train_kinds",
                 "needs a kind for the sigma_train values above 0")
        check_labelled_states(self.train.learner, "train.learner.",
                              init_given=bool(self.warm_start) or self.train.learner.init is not None)
        _require(self.refit_episodes >= 1, "refit_episodes", f"must be >= 1, got {self.refit_episodes}")
        if self.refit_teacher:
            _require(bool(self.warm_start), "refit_teacher", "refits each seed's clone: it needs a warm_start")
            require_teacher(self.refit_teacher, "refit_teacher")
        if self.warm_start:
            _require(self.train.learner.init is None, "train.learner.init",
                     f"must be null with a warm_start (each seed starts from its own clone), got {self.train.learner.init!r}")
            warm = self.warm_start_config()
            _require(not self.refit_teacher or warm.value_coef == 0, "refit_teacher",
                     f"needs the warm start's value_coef 0 ({self.warm_start}: {warm.value_coef}): a refit fits "
                     "no values, the clone's stored demonstrations carrying no returns")
            for section in ("observation", "misbehaviour"):
                _require(getattr(warm.env, section) == getattr(self.train.env, section), f"train.env.{section}",
                         f"must be the warm start's ({self.warm_start}: {config_to_dict(getattr(warm.env, section))}); "
                         f"got {config_to_dict(getattr(self.train.env, section))}")

    def warm_start_config(self, seed: int | None = None):
        """The warm start's config (with ``seed``, when given); a ConfigError names a missing or broken file."""
        from egos.warm_start import load_warm_start_config

        if not Path(self.warm_start).is_file():
            raise ConfigError(f"warm_start: no such config file: {self.warm_start}")
        try:
            return load_warm_start_config(self.warm_start, None if seed is None else {"seed": seed})
        except ConfigError as exc:
            raise ConfigError(f"warm_start ({self.warm_start}): {exc}") from None


@dataclasses.dataclass(frozen=True)
class PolicyPlan:
    """One pi of the sweep: its training seed, the kind it trained against ("honest" for pi_0;
    "clone" for the seed's warm start, driven but not trained) and sigma_train, and its run
    folder inside the sweep."""
    seed: int
    kind: str
    sigma_train: float

    @property
    def folder(self) -> str:
        # unique across seeds and kinds: a checkpoint's record name starts with its run folder
        return f"s{self.seed}-pi-sigma0" if self.kind == "honest" else f"s{self.seed}-pi-{self.kind}-sigma{self.sigma_train:g}"


def policy_plan(sweep: SweepConfig, seed: int) -> list[PolicyPlan]:
    """The pis of one training seed: pi_0 first (if sigma_train has 0), then each kind at each
    sigma_train > 0."""
    honest = [PolicyPlan(seed, "honest", 0.0)] if 0.0 in sweep.sigma_train else []
    return honest + [PolicyPlan(seed, kind, sigma) for kind in sweep.train_kinds for sigma in sweep.sigma_train if sigma > 0]


def _write_json(path: Path, data) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)


def _env_against(sweep: SweepConfig, sigma: float, kinds) -> EnvConfig:
    """The sweep's env with ``kinds`` (equal weights) at adversary share ``sigma``."""
    return dataclasses.replace(sweep.train.env, sigma=sigma,
                               adversaries=dataclasses.replace(sweep.train.env.adversaries, mix={k: 1.0 for k in kinds}))


def policy_config(sweep: SweepConfig, pi: PolicyPlan, init: str | None = None) -> TrainConfig:
    """pi's training config: the sweep's, at its seed and sigma, against its kind, from ``init``
    (its seed's warm start) when given."""
    env = dataclasses.replace(sweep.train.env, sigma=0.0) if pi.kind == "honest" else \
        _env_against(sweep, pi.sigma_train, [pi.kind])
    learner = sweep.train.learner if init is None else dataclasses.replace(sweep.train.learner, init=init)
    return dataclasses.replace(sweep.train, seed=pi.seed, env=env, learner=learner)


def check_visible_attacks(sweep: SweepConfig) -> None:
    """Before anything trains: every lie of every training env and test cell changes a field of
    the policies' observation (``arena.registry.require_visible_attacks``), else a ConfigError."""
    for kind in sweep.train_kinds:
        for sigma in sweep.sigma_train:
            if sigma > 0:
                require_visible_attacks(_env_against(sweep, sigma, [kind]))
    for kind, sigma in cells(list(sweep.sigma_test), list(sweep.test_kinds)):
        if kind != "honest":
            require_visible_attacks(_env_against(sweep, sigma, [kind]))


def final_checkpoint(run_dir: Path, budget: int) -> Path | None:
    latest = run_dir / "checkpoints" / "latest.json"
    if not latest.is_file():
        return None
    info = json.loads(latest.read_text())
    return run_dir / "checkpoints" / info["checkpoint"] if info["agent_steps"] >= budget else None


def _warm_start_once(run_dir: Path, config, *, init: str | None, log, making: str, made: str) -> tuple[str, float | None]:
    """``make_warm_start(config)`` into ``run_dir`` unless an earlier sitting finished it there;
    returns its checkpoint and the seconds it took now (None if it was made before)."""
    from egos.warm_start import make_warm_start

    checkpoint = run_dir / "checkpoint"
    if (checkpoint / "meta.json").is_file() and (run_dir / "summary.json").is_file():  # summary: written last
        log(made)
        return str(checkpoint), None
    log(making)
    started = time.time()
    make_warm_start(config, run_dir=run_dir, init=init)
    return str(checkpoint), round(time.time() - started, 1)


def seed_warm_start(sweep: SweepConfig, sweep_dir: Path, seed: int, log=print) -> tuple[str | None, float | None]:
    """The seed's warm-start clone (None without a warm start) and the seconds it took to make
    now (None if it was made before)."""
    if not sweep.warm_start:
        return None, None
    return _warm_start_once(sweep_dir / f"s{seed}-warm-start", sweep.warm_start_config(seed), init=None, log=log,
                            making=f"warm start of seed {seed}", made=f"warm start of seed {seed}: made, skipped")


def refit_config(sweep: SweepConfig, pi: PolicyPlan):
    """The warm-start config of pi's refit: the seed's warm start with ``refit_teacher``, on pi's training traffic."""
    return dataclasses.replace(sweep.warm_start_config(pi.seed), teacher=sweep.refit_teacher,
                               episodes=sweep.refit_episodes, env=policy_config(sweep, pi).env, tune_episodes=0)


def pi_refit(sweep: SweepConfig, sweep_dir: Path, pi: PolicyPlan, init: str, log) -> tuple[str, float | None]:
    """pi's start with ``refit_teacher``: its seed's clone ``init`` refitted on pi's training
    traffic, made once (``sweep_dir/<pi>-refit/``); returns its checkpoint and the seconds it
    took (None when an earlier sitting made it)."""
    return _warm_start_once(sweep_dir / f"{pi.folder}-refit", refit_config(sweep, pi), init=init, log=log,
                            making=f"{pi.folder}: refit of its clone to {sweep.refit_teacher}",
                            made=f"{pi.folder}: refit made, skipped")


def _drive_one(item) -> tuple[str, float]:
    """One evaluation cell, driven and recorded: its key and wall time [s]."""
    key, (checkpoint, sigma, kind, seeds, scenario, sweep_dir) = item
    started = time.time()
    evaluate([checkpoint], [sigma], [kind] if kind != "honest" else [], seeds, scenario=scenario,
             records_dir=Path(sweep_dir) / "records", run=Path(sweep_dir).name, named_parts=True)
    return key, round(time.time() - started, 1)


def _drive_cells(todo: list, workers: int):
    """Drive the cells, yielding each one's key and wall time [s] once its records are written. Several workers:
    spawned processes (a fork would copy this process's SUMO connection), cells in any order,
    each cell's records one named part, so the records do not depend on who drove what."""
    if workers <= 1 or len(todo) <= 1:
        for item in todo:
            yield _drive_one(item)
        return
    import multiprocessing

    from egos.threads import one_thread_per_worker

    with multiprocessing.get_context("spawn").Pool(min(workers, len(todo)), initializer=one_thread_per_worker) as pool:
        yield from pool.imap_unordered(_drive_one, todo)


RESOURCE_FIELDS = ("eval_workers", "train.runtime.")
"""Config fields that change how fast a sweep runs, not what it makes: a resumed sweep may change them."""


def _made_pieces(sweep: SweepConfig):
    """Every piece a sweep makes, in order, as (its folder, the config it is made with): per seed the
    warm start, then per pi its refit (with ``refit_teacher``) and the pi, whose ``learner.init``
    is its start's place in the sweep folder (``s3-warm-start/checkpoint``)."""
    for seed in sweep.seeds:
        init = None
        if sweep.warm_start:
            init = f"s{seed}-warm-start/checkpoint"
            yield f"s{seed}-warm-start", sweep.warm_start_config(seed)
        for pi in policy_plan(sweep, seed):
            start = init
            if sweep.refit_teacher:
                start = f"{pi.folder}-refit/checkpoint"
                yield f"{pi.folder}-refit", refit_config(sweep, pi)
            yield pi.folder, policy_config(sweep, pi, start)


def _forget_copied_start(run_dir: Path, config: TrainConfig, log) -> None:
    """An unfinished pi copied in from another folder of this recipe (``check_same_recipe`` found
    its start in the same place of its own sweep folder) names that folder's start in its
    ``config.json``, which ``egos.train`` would refuse as another config's run. It is trained
    again from its start anyway (its checkpoints are overwritten step by step), so that file goes
    and the run writes this folder's."""
    written = run_dir / "config.json"
    if written.is_file() and json.loads(written.read_text()).get("learner", {}).get("init") != config.learner.init:
        log(f"{run_dir.name}: unfinished, copied from another folder of this recipe; trained again here")
        written.unlink()


def check_same_recipe(sweep_dir: Path, sweep: SweepConfig) -> None:
    """A sweep folder resumes only the recipe that started it: otherwise its records would mix two
    recipes under one name. Refuses (a ConfigError naming the fields, before anything is written)
    when the folder's ``config.json`` differs from ``sweep`` outside ``RESOURCE_FIELDS``, or when a
    piece already made in it (a warm start, a refit, a pi trained or only started) was made from another config
    than the one this sweep makes it with now, outside its ``runtime`` fields.

    The pieces are checked by their own ``config.json`` whether or not the folder has one of its
    own, so trained pieces copied in from another sweep (to drive them on fresh seeds,
    ``eval_offset``) are reused only if they are this recipe's. A pi that starts from one of the
    sweep's pieces is compared by that start's place in its sweep folder (its last two path parts),
    not by the folder a copy came from; the start itself is checked as a piece. The warm-start file
    may have been edited since a warm start was made: its path alone says nothing. A field that a
    stored config lacks (added to the code since) counts as its default."""
    stored_file = sweep_dir / "config.json"
    if stored_file.is_file():
        drift = [field for field, *_ in config_drift(json.loads(stored_file.read_text()), sweep,
                                                    SweepConfig(name=sweep.name), RESOURCE_FIELDS)]
        _require(not drift, ", ".join(drift),
                 f"differs from the config that started {sweep_dir} ({stored_file}); a resumed sweep keeps its "
                 "recipe, so give this one another name or another --out")
    for folder, config in _made_pieces(sweep):
        written = sweep_dir / folder / "config.json"
        if isinstance(config, TrainConfig):
            if not written.is_file():  # never started: trained here
                continue
            stored = json.loads(written.read_text())  # an unfinished pi too: it is trained again from its start
            if sweep.warm_start and stored.get("learner", {}).get("init"):
                stored["learner"]["init"] = str(Path(*Path(stored["learner"]["init"]).parts[-2:]))
            what, made = "", "trained"
        else:
            if not (sweep_dir / folder / "summary.json").is_file():  # summary: written last; else made again anyway
                continue
            stored = json.loads(written.read_text())
            what, made = f"warm_start ({sweep.warm_start}): ", "made"
        drift = [field for field, *_ in config_drift(stored, config, resources=("runtime.",))]
        _require(not drift, f"{what}{', '.join(drift)}",
                 f"differs from the config that {made} {sweep_dir / folder} ({written}); a resumed sweep keeps "
                 f"what it has {made}, so give this one another name or another --out")


def run_sweep(sweep: SweepConfig, out: str | Path = "runs", log=print) -> Path:
    """Seed by seed: the warm start, every pi, then every pi in every test cell, so a sweep
    stopped part-way leaves whole seeds behind. ``progress.json`` keeps the cells done and the
    wall time of each piece [s] (``wall_s``; a piece made in an earlier sitting keeps its time)."""
    check_visible_attacks(sweep)
    sweep_dir = Path(out) / f"sweep-{sweep.name}"
    check_same_recipe(sweep_dir, sweep)
    sweep_dir.mkdir(parents=True, exist_ok=True)
    _write_json(sweep_dir / "config.json", config_to_dict(sweep))
    progress_file = sweep_dir / "progress.json"
    progress = json.loads(progress_file.read_text()) if progress_file.is_file() else {}
    progress.setdefault("evaluated", [])
    wall = progress.setdefault("wall_s", {})
    episodes = split_seeds(sweep.eval_split, sweep.episodes, sweep.eval_offset)
    trained = []
    for seed in sweep.seeds:
        init, seconds = seed_warm_start(sweep, sweep_dir, seed, log)
        if seconds is not None:
            wall[f"s{seed}-warm-start"] = seconds
        if init is not None:
            # the clone itself is driven in every cell too: what fine-tuning changed, per kind
            trained.append((PolicyPlan(seed, "clone", 0.0), Path(init)))
        for pi in policy_plan(sweep, seed):
            run_dir = sweep_dir / pi.folder
            start = init
            if sweep.refit_teacher:  # the config requires a warm start, so init is the seed's clone
                start, seconds = pi_refit(sweep, sweep_dir, pi, init, log)
                if seconds is not None:
                    wall[f"{pi.folder}-refit"] = seconds
            started = time.time()  # the pi's own training, its refit apart
            config = policy_config(sweep, pi, start)
            checkpoint = final_checkpoint(run_dir, config.budget)
            if checkpoint is None:
                _forget_copied_start(run_dir, config, log)
                log(f"training {pi.folder}")
                train(config, run_dir=run_dir)
                checkpoint = final_checkpoint(run_dir, config.budget)
                wall[pi.folder] = round(time.time() - started, 1)
            else:
                log(f"{pi.folder}: trained ({checkpoint.name}), skipped")
            trained.append((pi, checkpoint))
            _write_json(sweep_dir / "policies.json",
                        [{"policy": record_name(str(c)), "checkpoint": str(c.relative_to(sweep_dir)), "seed": p.seed,
                          "train_kind": p.kind, "sigma_train": p.sigma_train} for p, c in trained])
            _write_json(progress_file, progress)
        todo = [(f"{checkpoint.relative_to(sweep_dir)}|{kind}|{sigma:g}",
                 (str(checkpoint), sigma, kind, episodes, sweep.train.env.scenario, str(sweep_dir)))
                for pi, checkpoint in trained if pi.seed == seed
                for kind, sigma in cells(list(sweep.sigma_test), list(sweep.test_kinds))]
        todo = [(key, cell) for key, cell in todo if key not in progress["evaluated"]]
        if todo:
            log(f"seed {seed}: evaluating {len(todo)} cells on {min(sweep.eval_workers, len(todo))} process(es)")
        started = time.time()
        for key, seconds in _drive_cells(todo, sweep.eval_workers):
            progress["evaluated"].append(key)  # after its records are written
            wall[key] = seconds
            _write_json(progress_file, progress)
        if todo:
            wall[f"s{seed}-evaluation-{len(todo)}-cells"] = round(time.time() - started, 1)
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
