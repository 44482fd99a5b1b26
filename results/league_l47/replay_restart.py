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

Run from the 2d9ed0b worktree:
    cd /work/l43 && PYTHONPATH=/work/l43 /work/main/.venv/bin/python \
        /work/main/results/league_l47/replay_restart.py --worker 0 --before-phase 1 --out /tmp/replay/w0
and compare ``checkpoints/attacker@g0/meta.json``'s ``weights_sha256`` with the original's
(``54353d12...``) and today's fault-free remake's (``dce65760...``).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import league.rollouts as rollouts
import league.run as league_run
from league.__main__ import main as league_main

CONFIG = Path("/work/main/results/league_l38/p33.json")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--worker", type=int, nargs="+", required=True)
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--before-phase", type=int)
    where.add_argument("--rollout", type=int, help="phase 1's rollout index, from 0")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    config = {**json.loads(CONFIG.read_text()), "generations": 1}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    config_path = Path(args.out) / "config.json"
    config_path.write_text(json.dumps(config))

    run_phase = league_run.League.run_phase
    state = {"phase": None, "rollouts": 0}

    def patched_run_phase(self, phase, generation, role):
        state["phase"], state["rollouts"] = phase, 0
        if args.before_phase is not None and phase == args.before_phase:
            for w in args.worker:
                self.pool.restarts[w] += 1
        return run_phase(self, phase, generation, role)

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
    rollouts.WorkerPool.run = patched_pool_run
    sys.exit(league_main(["train", "--config", str(config_path), "--seed", "0", "--out", args.out]))


if __name__ == "__main__":
    main()
