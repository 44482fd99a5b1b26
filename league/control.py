"""Controls for a league's egos: the same start fine-tuned for the same agent steps without a learned attacker.

    python -m league control --config configs/league_medium.json --traffic honest|scripted
                             [--seed S] [--run-dir DIR] [--workers 2]

A league ego's robustness gain is only a gain if plain fine-tuning does not buy it too. A
control run takes a league config and trains its ego exactly as the league's ego phases do
(``league.run.train_role``: the same ``ego_learner`` section and ``init``, ``generations``
phases of ``ego_steps`` agent steps, each starting from the previous phase's weights with the
learner's clock carried on, the same phase seeds), against a fixed opponent mix instead of
the league's matchmaking:

* ``honest``: honest traffic only (``scripted:none``), control (a) of issue 19;
* ``scripted``: the league's scripted attacker-side members (``scripted_attackers`` at the
  ego's training sigma, ``train_sigma`` or else ``scripted_sigma``, drawn with equal weight),
  control (b).

It writes ``RUN_DIR/config.json`` (the league config, the traffic, the opponents),
``RUN_DIR/checkpoints/ego@g<g>`` after each phase, and ``RUN_DIR/ego`` (the last phase's
checkpoint, what ``league pit`` and ``league exploit`` take). A killed run resumes: a phase
whose checkpoint loads is not trained again. Resuming with a config that differs in what a control
reads (``CONTROL_READS``: its seed, ego learner, steps, env and scripted kinds) is refused; with
more ``generations`` it is not: the phases there are the longer control's first ones (each phase's seed
depends on its index alone), so it goes on as the longer control would have from the start, as
``league train --resume RUN --generations G`` carries a league on.
"""
from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

from arena.config import config_from_dict, config_to_dict
from egos.checkpoint import CheckpointError, read_meta
from league.config import LeagueConfig
from league.matches import Opponents
from league.players import HONEST
from league.run import phase_plan, phase_seed, train_role

CONTROL_TRAFFIC = ("honest", "scripted")
# The league config's fields a control's training reads (besides generations and the runtime):
# a resumed control must agree on these; the attacker side and matchmaking are not its business.
CONTROL_READS = ("seed", "ego_steps", "ego_learner", "env", "scripted_attackers", "scripted_sigma", "train_sigma")


def control_opponents(config: LeagueConfig, traffic: str) -> Opponents:
    """The fixed opponent mix of a control (see the module docstring)."""
    if traffic == "honest":
        return Opponents((HONEST,), (1.0,))
    if traffic == "scripted":
        if not config.scripted_attackers:
            raise ValueError("--traffic scripted: the league config has no scripted_attackers")
        kinds = config.scripted_attackers
        return Opponents(tuple(f"scripted:{k}" for k in kinds), tuple(1.0 / len(kinds) for _ in kinds))
    raise ValueError(f"--traffic: must be one of {CONTROL_TRAFFIC}, got {traffic!r}")


def _finished(checkpoint: Path) -> bool:
    try:
        read_meta(checkpoint)
    except (CheckpointError, OSError, ValueError):
        return False
    return True


def run_control(config: LeagueConfig, traffic: str, run_dir: str | Path, pool=None) -> Path:
    """Train the control into ``run_dir``; returns its final checkpoint ``run_dir/ego``."""
    opponents = control_opponents(config, traffic)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    resolved = json.loads(json.dumps({"control": traffic, "opponents": dataclasses.asdict(opponents),
                                      **config_to_dict(config)}))  # as config.json holds it: lists, not tuples
    if (run_dir / "config.json").is_file():  # resuming: the phases there must be this control's first ones
        stored = json.loads((run_dir / "config.json").read_text())
        league = config_from_dict(LeagueConfig, {k: v for k, v in stored.items() if k not in ("control", "opponents")})
        before = json.loads(json.dumps({"control": stored.get("control"), "opponents": stored.get("opponents"),
                                        **config_to_dict(league)}))  # fields added since then at their defaults
        for key in ("control", "opponents", *CONTROL_READS):
            if before.get(key) != resolved.get(key):
                raise ValueError(f"{key}: {run_dir} holds a control made with {before.get(key)!r}, not "
                                 f"{resolved.get(key)!r}; resume it with its own config or use another --run-dir")
        if config.generations < before["generations"]:
            raise ValueError(f"generations: {run_dir} holds {before['generations']} phases; a control can be "
                             f"extended, not cut to {config.generations}")
    (run_dir / "config.json").write_text(json.dumps(resolved, indent=2))
    previous = None
    for phase, (generation, role) in enumerate(phase_plan(config.generations)):
        if role != "ego":
            continue
        checkpoint = run_dir / "checkpoints" / f"ego@g{generation}"
        if not _finished(checkpoint):
            train_role("ego", config.ego_learner, opponents, config.ego_steps, seed=phase_seed(config.seed, phase),
                       base_env=config.env, scripted_sigma=config.ego_train_sigma, runtime=config.runtime, pool=pool,
                       root=run_dir, checkpoint=checkpoint, name=f"control_{traffic}@g{generation}",
                       config=json.loads(json.dumps(resolved)), steps_before=generation * config.ego_steps,
                       weights_from=previous, desc=f"control ({traffic}): train ego@g{generation}")
        previous = checkpoint
    final = run_dir / "ego"
    if final.exists():
        shutil.rmtree(final)
    shutil.copytree(previous, final)
    return final
