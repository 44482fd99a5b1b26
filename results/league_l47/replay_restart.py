"""L47 addendum: does one Ray actor restart reproduce the original league seed 0's attacker@g0?

Replays P33's league seed 0 to generation 0 (phases 0 and 1) with the code the original ran
(2d9ed0b), with a restart simulated where a real one would leave its trace in the results: the
restarted actor's training episodes are reseeded from its restart count (`league/rollouts.py`),
so a restart is simulated by raising that count, nothing else. Three placements:

* ``--worker W --before-phase 1``: a restart of actor W at any time between the end of phase 0's
  training and the start of phase 1's (phase 0's evaluation chunks are redone whole, with the
  very drives, so phase 0's matches would still be the original's, as they are);
* ``--worker W --rollout K``: a restart of actor W during phase 1's rollout K (its fragment
  redone with new episodes, as a real restart does).

Run from a worktree of 2d9ed0b (``git worktree add ../l43 2d9ed0b``), with this project's venv:
    cd ../l43 && PYTHONPATH=. ../main/.venv/bin/python \
        ../main/results/league_l47/replay_restart.py --worker 0 --before-phase 1 --out /tmp/replay/w0
and compare ``checkpoints/attacker@g0/meta.json``'s ``weights_sha256`` with the original's
(``54353d12...``) and stop 56's fault-free remake's (``dce65760...``, which turned out to be the
AVX2-dispatch result: README.md).

Phase 0 is the same in every placement: ``--make-base DIR`` commits it once, and ``--from-base
DIR`` starts each placement from a copy of it (phase 1 only, its evaluation skipped: only the
weights are compared). Ran: the three placements before phase 1 (README.md); stopped there once
the cause was found.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import league.rollouts as rollouts
import league.run as league_run
from league.__main__ import main as league_main

CONFIG = Path(__file__).resolve().parents[1] / "league_l38" / "p33.json"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--worker", type=int, nargs="+")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--before-phase", type=int)
    where.add_argument("--rollout", type=int, help="phase 1's rollout index, from 0")
    where.add_argument("--make-base", action="store_true", help="commit phase 0 alone into --out/run")
    parser.add_argument("--from-base", help="a --make-base output folder: only phase 1 is trained")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    config = {**json.loads(CONFIG.read_text()), "generations": 1}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    config_path = Path(args.out) / "config.json"
    config_path.write_text(json.dumps(config))
    if args.make_base:
        league_run.phase_plan = lambda generations: [(0, "ego")]
        sys.exit(league_main(["train", "--config", str(config_path), "--seed", "0", "--out", args.out]))

    run_phase = league_run.League.run_phase
    evaluate = league_run.League.evaluate
    state = {"phase": None, "rollouts": 0}

    def patched_run_phase(self, phase, generation, role):
        state["phase"], state["rollouts"] = phase, 0
        if args.before_phase is not None and phase == args.before_phase:
            for w in args.worker:
                self.pool.restarts[w] += 1
        return run_phase(self, phase, generation, role)

    def patched_evaluate(self, snap, phase):
        return [] if args.from_base and phase == 1 else evaluate(self, snap, phase)

    pool_run = rollouts.WorkerPool.run

    def patched_pool_run(self, units, on_done=None):
        training = bool(units) and getattr(units[0], "__name__", "") == "fragment"
        if training and state["phase"] == 1:
            if args.rollout is not None and state["rollouts"] == args.rollout:
                for w in args.worker:
                    self.restarts[w] += 1
            state["rollouts"] += 1
        return pool_run(self, units, on_done)

    league_run.League.run_phase = patched_run_phase
    league_run.League.evaluate = patched_evaluate
    rollouts.WorkerPool.run = patched_pool_run
    if args.from_base:
        base = next(Path(args.from_base).glob("league-*"))
        shutil.copytree(base, Path(args.out) / "run")
        sys.exit(league_main(["train", "--resume", str(Path(args.out) / "run")]))
    sys.exit(league_main(["train", "--config", str(config_path), "--seed", "0", "--out", args.out]))


if __name__ == "__main__":
    main()
