"""The league loop: the ego and the attacker train alternately, each against opponents drawn by
matchmaking, are snapshotted and evaluated; G generations; resumable at phase boundaries.

Phases, in order: for each generation g, (g, "ego") then (g, "attacker"). A phase

1. draws the learner's opponents from the other role's players (snapshots and the fixed
   scripted members) with PFSP or uniform matchmaking on the payoff table
   (``league.matchmaking``; each role with its own fixed share); the opponent of each training
   episode is drawn from that mix (a scripted member brings its adversaries at ``train_sigma``,
   by default ``scripted_sigma``), and ``honest_share`` of the ego's episodes are honest traffic;
2. trains the learner for ``ego_steps`` / ``attacker_steps`` agent steps, built from its
   ``ego_learner`` / ``attacker_learner`` section by ``egos.learner.make_learner`` (the factory
   ``egos.train`` uses, so a section means the same learner in both), starting from the weights
   of its latest snapshot, or in generation 0 from the section's ``init`` (e.g. a warm start's
   clone); the optimizer state starts fresh each phase (checkpoints carry weights only), while
   the critic warm-up and the cloning loss's schedule run on the learner's own clock across phases;
3. saves the learner as an immutable snapshot ``<role>@g<g>`` (``checkpoints/``, safe format);
4. evaluates the snapshot against every player of the other role on the same seeds
   (``eval_episodes`` each; phase 0 also plays the fixed members against each other once),
   writing each drive to ``records/``;
5. commits snapshot, matches, payoff and ratings in one transaction (``league.store``), with
   the phase's provenance (``egos.provenance``: versions, host, git revision, Ray actor
   restarts), as the snapshot's checkpoint carries its own.

A killed run resumes at the first uncommitted phase (``python -m league train --resume``); work
of the interrupted phase is redone from its start, its checkpoint and record parts overwritten.
With ``runtime.workers`` > 0 training fragments and evaluation episodes run on Ray actors
(``league.rollouts``); the numbers do not depend on it except through floating-point order.
Two things change a phase's numbers without any change of config: an actor restarted during
training (its fragment is redone with new episodes) and another host or software stack (other
kernels round differently). Both are recorded per phase; a run resumed where the committed
phases' record differs says what differs before it goes on.
"""
from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

import arena
from arena.config import config_to_dict
from arena.records import write_records
from arena.splits import split_seeds
from egos.checkpoint import save_checkpoint
from egos.learner import make_learner
from egos.policies import make_policy
from egos.provenance import changes_since, provenance
from egos.threads import torch_threads
from league import payoff as payoff_table
from league.config import LeagueConfig
from league.matches import LEAGUE_COLUMNS, Opponents, RoleView, part_name
from league.rollouts import RayPPO, play_jobs
from league.matchmaking import opponent_distribution
from league.players import HONEST, Player, fixed_members, snapshot
from league.store import LeagueStore


def phase_plan(generations: int) -> list[tuple[int, str]]:
    return [(g, role) for g in range(generations) for role in ("ego", "attacker")]


def phase_seed(seed: int, phase: int) -> int:
    return int(np.random.default_rng([seed, phase]).integers(0, 2**31 - 1))


def actor_restarts(pool) -> int:
    """Ray actor restarts ``pool`` has seen so far (0 without a pool)."""
    return 0 if pool is None else sum(pool.restarts)


def pool_record(pool, restarts_before: int) -> dict:
    """``rollout_workers`` and the ``actor_restarts`` since ``actor_restarts(pool)`` was
    ``restarts_before``: what a phase's and a checkpoint's provenance say of the Ray pool."""
    return {"rollout_workers": 0 if pool is None else len(pool),
            "actor_restarts": actor_restarts(pool) - restarts_before}


def summarize(rows: list[dict]) -> dict:
    """One match's counts from its drive records."""
    outcomes = [r["outcome"] for r in rows]
    return {"drives": len(rows), "successes": int(sum(r["attack_success"] for r in rows)),
            "collisions": outcomes.count("collision"), "near_misses": outcomes.count("near_miss"),
            "mean_dt": float(np.mean([r["dt"] for r in rows])) if rows else float("nan")}


class _Progress(BaseCallback):
    """Advances a tqdm bar (agent steps, rate, ETA) as the learner collects."""

    def __init__(self, bar: tqdm) -> None:
        super().__init__()
        self.bar = bar

    def _on_step(self) -> bool:
        self.bar.update(max(0, min(self.model.num_timesteps, self.bar.total) - self.bar.n))
        return True


class League:
    """One league run in ``run_dir`` (see the module docstring). ``pool``: a ``league.rollouts``
    worker pool, or None to run everything in this process."""

    def __init__(self, run_dir: str | Path, config: LeagueConfig, pool=None) -> None:
        self.run_dir = Path(run_dir)
        self.config = config
        self.pool = pool
        self.store = LeagueStore(self.run_dir, create=True)
        resolved = config_to_dict(config)
        self.store.init_run(json.loads(json.dumps(resolved)), fixed_members(config.scripted_egos,
                                                                            config.scripted_attackers))
        (self.run_dir / "config.json").write_text(json.dumps(resolved, indent=2))

    def close(self) -> None:
        self.store.close()

    # -- who plays whom ----------------------------------------------------------------------------------
    def latest_snapshot(self, role: str) -> Player | None:
        snaps = [p for p in self.store.players(role) if not p.fixed]
        return max(snaps, key=lambda p: p.generation) if snaps else None

    def opponents(self, role: str) -> Opponents:
        """The learner's opponent mix (matchmaking on the payoff of its latest snapshot)."""
        other = "attacker" if role == "ego" else "ego"
        players = self.store.players(other)
        if not players:
            raise ValueError(f"the {role} learner has no opponents: the league has no {other} players")
        me = self.latest_snapshot(role)
        table = self.store.payoff()
        rates = []
        for p in players:
            if me is None:
                rates.append(float("nan"))
            elif role == "ego":
                rates.append(1.0 - payoff_table.success_rate(table, me.name, p.name))
            else:
                rates.append(payoff_table.success_rate(table, p.name, me.name))
        probabilities = opponent_distribution([p.name for p in players], rates, {p.name for p in players if p.fixed},
                                              rule=self.config.matchmaking, fixed_share=self.config.role_fixed_share(role),
                                              power=self.config.pfsp_power)
        specs = tuple(p.spec for p in players)
        if role == "ego" and self.config.honest_share > 0:
            specs += (HONEST,)
            probabilities = np.append((1.0 - self.config.honest_share) * probabilities, self.config.honest_share)
        return Opponents(specs, tuple(float(x) for x in probabilities))

    # -- the loop ------------------------------------------------------------------------------------------
    def run(self) -> None:
        plan = phase_plan(self.config.generations)
        done = self.store.committed_phases()
        if done:
            print(f"resuming {self.run_dir}: {done} of {len(plan)} phases committed")
            last = self.store.phase_provenance().get(done - 1)
            changed = changes_since(last) if last is not None else ""
            if changed:
                print(f"warning: phase {done - 1} was computed elsewhere, so the phases to come need not be "
                      f"what one sitting would have given: {changed}")
        for phase in range(done, len(plan)):
            generation, role = plan[phase]
            self.run_phase(phase, generation, role)

    def run_phase(self, phase: int, generation: int, role: str) -> None:
        c = self.config
        opponents = self.opponents(role)
        restarts = actor_restarts(self.pool)
        start = time.time()
        snap = snapshot(role, generation, f"checkpoints/{role}@g{generation}")
        steps = c.ego_steps if role == "ego" else c.attacker_steps
        self.train(role, opponents, steps, phase, snap)
        train_s = time.time() - start
        start = time.time()
        matches = self.evaluate(snap, phase)
        evaluate_s = time.time() - start
        record = {**provenance(), **pool_record(self.pool, restarts)}
        self.store.commit_phase(phase=phase, generation=generation, role=role, snapshot=snap, agent_steps=steps,
                                train_s=train_s, evaluate_s=evaluate_s, matches=matches, decay=c.payoff_decay,
                                elo_k=c.elo_k, provenance=record)
        line = ", ".join(f"{m['ego']} vs {m['attacker']}: {m['successes']}/{m['drives']}" for m in matches)
        faults = f"; {record['actor_restarts']} Ray actor restart(s), recorded" if record["actor_restarts"] else ""
        print(f"phase {phase} committed: {snap.name} ({train_s:.0f} s training, {evaluate_s:.0f} s evaluation"
              f"{faults}); attack successes {line}")

    def train(self, role: str, opponents: Opponents, steps: int, phase: int, snap: Player) -> None:
        c = self.config
        previous = self.latest_snapshot(role)
        # (an attacker learner's opponents are egos: no scripted member brings adversaries there)
        train_role(role, c.ego_learner if role == "ego" else c.attacker_learner, opponents, steps,
                   seed=phase_seed(c.seed, phase), base_env=c.env, scripted_sigma=c.ego_train_sigma,
                   runtime=c.runtime, pool=self.pool, root=self.run_dir, checkpoint=self.run_dir / snap.spec,
                   name=snap.name, config=json.loads(json.dumps(config_to_dict(c))),
                   steps_before=snap.generation * steps,
                   weights_from=None if previous is None else self.run_dir / previous.spec,
                   desc=f"phase {phase}: train {snap.name}")

    def evaluate(self, snap: Player, phase: int) -> list[dict]:
        """The snapshot against every player of the other role, on the same seeds."""
        c = self.config
        other = "attacker" if snap.role == "ego" else "ego"
        pairs = [(snap, p) if snap.role == "ego" else (p, snap) for p in self.store.players(other)]
        if phase == 0:  # the fixed members' own matches, once, so the payoff table has them too
            pairs += [(e, a) for e in self.store.players("ego") if e.fixed for a in self.store.players("attacker")
                      if a.fixed]
        seeds = split_seeds(c.eval_split, c.eval_episodes)
        jobs = [dict(ego_spec=e.spec, attacker_spec=a.spec, seeds=seeds, base_env=c.env, scripted_sigma=c.scripted_sigma,
                     root=str(self.run_dir), ego_name=e.name, attacker_name=a.name, run=f"phase{phase}")
                for e, a in pairs]
        with tqdm(total=len(jobs), desc=f"phase {phase}: evaluate {snap.name}", unit="match") as bar:
            results = play_jobs(jobs, self.pool, progress=bar)
        matches = []
        for (e, a), rows in zip(pairs, results):
            for row in rows:
                row["phase"] = phase
            write_records(rows, self.run_dir / "records", part=part_name(f"phase{phase:03d}", e.name, "vs", a.name),
                          extra_columns=LEAGUE_COLUMNS)
            matches.append({"ego": e.name, "attacker": a.name, **summarize(rows)})
        return matches


def train_role(role: str, learner, opponents: Opponents, steps: int, *, seed: int, base_env, scripted_sigma: float,
               runtime, pool, root: str | Path, checkpoint: str | Path, name: str, config: dict,
               steps_before: int = 0, weights_from: str | Path | None = None, desc: str | None = None) -> Path:
    """Train ``role``'s ``learner`` (a ``LearnerConfig``) for ``steps`` agent steps against
    ``opponents`` (each episode's opponent drawn from the mix) and save it as ``checkpoint``
    (safe format, its meta naming ``name``, ``config`` and the opponents); returns the checkpoint.

    The one training routine of a league phase and of an exploitability run (``league.exploit``):
    built by ``egos.learner.make_learner`` (so a section means the same learner as in
    ``egos.train``), started from ``weights_from`` or else the section's ``init``, rolled out on
    ``pool``'s Ray actors when given. Opponent and checkpoint specs are relative to ``root``."""
    teacher = None
    if learner.cloning.weight > 0 and learner.cloning.teacher is not None:
        teacher_env = arena.parallel_env(config=base_env)  # for the map and layout only: no SUMO starts
        teacher = make_policy(learner.cloning.teacher, teacher_env, np.random.default_rng(seed))
        teacher_env.close()
    view_args = dict(base_env=base_env, scripted_sigma=scripted_sigma, root=str(root))
    # small MLPs drive on one thread (egos.train), leaving cores to the actors; scoped
    with torch_threads(1), tqdm(total=steps, desc=desc or f"train {name}", unit="step") as bar:
        view = RoleView(role, opponents, seed=seed, **view_args)  # its SUMO starts only if it drives here
        layout = view.layout
        ray_args = {} if pool is None else dict(learner_class=RayPPO, pool=pool, opponents=opponents,
                                                view_args=view_args)
        model = make_learner(learner, view, seed=seed, layout=layout, runtime=runtime,
                             tensorboard=Path(root) / "tensorboard", role=role, teacher=teacher,
                             steps_before=steps_before, weights_from=weights_from, **ray_args)
        restarts = actor_restarts(pool)
        try:
            model.learn(total_timesteps=steps, callback=_Progress(bar), tb_log_name=name)
        finally:
            view.close()
    # a restart during training redid a fragment with new episodes: the weights are not the ones a
    # fault-free run gives, so the checkpoint says so
    return save_checkpoint(model.policy, checkpoint, algorithm="ppo", observation_layout=layout, config=config,
                           extra={"role": role, "name": name, "agent_steps": int(model.num_timesteps),
                                  "opponents": dataclasses.asdict(opponents), **pool_record(pool, restarts)})
