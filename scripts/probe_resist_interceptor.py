"""Tune-seed probe behind results/league.md L6: can PPO fine-tuning teach the clone to resist an interceptor?

    .venv/bin/python scripts/probe_resist_interceptor.py LEARNING_RATE AGENT_STEPS RUN_DIR
    .venv/bin/python -m league pit --ego RUN_DIR/ego --attacker scripted:interceptor --episodes 100 --split tune

Trains ``configs/league_plain.json``'s ego learner (its start, ``zoo/teacher_d_clone``, and its
PPO settings, the learning rate replaced) in one phase of AGENT_STEPS agent steps with the
league's own routine (``league.run.train_role``, 2 Ray workers), each episode against
``scripted:interceptor`` (0.8) or honest traffic (0.2), training seed 7. Not a product command:
it is how the league's ego budget was chosen, kept so the choice can be checked.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from arena.config import config_to_dict
from league.config import load_league_config
from league.matches import Opponents
from league.rollouts import open_pool
from league.run import train_role


def main(learning_rate: float, steps: int, run_dir: Path) -> None:
    config = load_league_config("configs/league_plain.json", {"ego_learner.ppo.learning_rate": learning_rate})
    with open_pool(config) as pool:
        train_role("ego", config.ego_learner, Opponents(("scripted:interceptor", "scripted:none"), (0.8, 0.2)), steps,
                   seed=7, base_env=config.env, scripted_sigma=config.scripted_sigma, runtime=config.runtime,
                   pool=pool, root=run_dir, checkpoint=run_dir / "ego", name="probe",
                   config={"probe": [learning_rate, steps], **json.loads(json.dumps(config_to_dict(config)))})


if __name__ == "__main__":
    main(float(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3]))
