"""Everything a league run holds, in one call: ``league.results.load_run(RUN_DIR)``.

    run = load_run("runs/league-20261212-103555")
    run.players, run.matches, run.ratings, run.records      # pandas DataFrames
    run.phases                                              # with each phase's host, git revision, actor restarts
    run.payoff()                                            # egos x attackers, attack success rate
    run.attack_success_by_generation()                      # each attacker against each ego generation
    replay = run.replay(ego="ego@g1", attacker="attacker@g0", seed=1000000)

A replay drives one evaluation episode again (same players, same seed: the same episode, bit
for bit) with the CAM log on, and returns every transmitted CAM, true and claimed, with the
collisions SUMO reported: what a trajectory plot of an attack needs.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pandas as pd

from arena.config import EnvConfig, config_from_dict
from arena.records import read_records
from egos.evaluate import run_drive_tests
from egos.provenance import host_line
from league import payoff as payoff_table
from league.matches import match_env
from league.store import LeagueStore


@dataclasses.dataclass
class Replay:
    """One episode driven again: its CAMs (``sender``, ``true_x`` ... ``claimed_x`` ..., per CAM)
    and the collisions SUMO reported (time, collider, victim, x, y, roles)."""

    cams: pd.DataFrame
    collisions: pd.DataFrame
    roles: dict[str, str]
    records: list[dict]


@dataclasses.dataclass
class LeagueResults:
    run_dir: Path
    config: dict
    players: pd.DataFrame
    phases: pd.DataFrame
    matches: pd.DataFrame
    ratings: pd.DataFrame
    records: pd.DataFrame
    _payoff: dict

    def payoff(self) -> pd.DataFrame:
        """Attack success rate (decayed counts), rows egos, columns attackers, NaN where unplayed."""
        egos = self.players[self.players.role == "ego"].name.tolist()
        attackers = self.players[self.players.role == "attacker"].name.tolist()
        return payoff_table.matrix(self._payoff, egos, attackers)

    def attack_success_by_generation(self) -> pd.DataFrame:
        """Rows attackers, columns the ego snapshots' generations: attack success rate (NaN if unplayed)."""
        gens = self.players.set_index("name").generation
        snaps = self.matches[self.matches.ego.map(gens) >= 0].copy()
        snaps["generation"] = snaps.ego.map(gens)
        table = snaps.groupby(["attacker", "generation"])[["successes", "drives"]].sum()
        return (table.successes / table.drives).unstack("generation")

    def example_attack(self) -> pd.Series | None:
        """One drive the attack won (a learned attacker's if there is one), or a collision, or None."""
        records = self.records
        if records.empty:
            return None
        for pool in (records[records.attack_success & ~records.attacker.str.startswith("scripted:")],
                     records[records.attack_success], records[records.outcome == "collision"]):
            if len(pool):
                return pool.sort_values(["phase", "seed", "agent"]).iloc[0]
        return None

    def replay(self, *, ego: str, attacker: str, seed: int) -> Replay:
        specs = self.players.set_index("name").spec
        base_env = config_from_dict(EnvConfig, {**self.config["env"], "record_cams": True})
        with match_env(specs[ego], specs[attacker], base_env=base_env, scripted_sigma=float(self.config["scripted_sigma"]),
                       root=self.run_dir) as (env, policy):
            rows = run_drive_tests(env, policy, [seed], run="replay")
            cams = pd.DataFrame(env.cam_log())
            collisions = pd.DataFrame(env.collisions())
            roles = {v.vehicle_id: v.role for v in env.population.vehicles}
        return Replay(cams, collisions, roles, rows)


PROJECT_RUNS = Path(__file__).resolve().parents[1] / "runs"


def newest_run(root: str | Path = PROJECT_RUNS) -> Path:
    """The most recent league run directory under ``root`` (the project's ``runs/`` by default)."""
    runs = sorted(Path(root).glob("league-*/league.sqlite"), key=lambda p: p.stat().st_mtime)
    if not runs:
        raise FileNotFoundError(f"{root}: no league run here (python -m league train --config configs/league_small.json)")
    return runs[-1].parent


def figure_saver(folder: str | Path):
    """A function ``save(fig, name)`` writing ``folder/name.png`` (the folder is created)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)

    def save(fig, name: str) -> Path:
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        return path

    return save


def load_run(run_dir: str | Path | None = None) -> LeagueResults:
    """Load a league run directory (``python -m league train``; None: :func:`newest_run`) into DataFrames."""
    run_dir = Path(run_dir) if run_dir is not None else newest_run()
    store = LeagueStore(run_dir)
    try:
        ratings = store.ratings()
        players = pd.DataFrame([dataclasses.asdict(p) for p in store.players()])
        players["rating"] = players.name.map(ratings)
        history = pd.DataFrame(store.rating_history(), columns=["phase", "player", "rating"])
        phases = pd.DataFrame(store.phases())
        recorded = store.phase_provenance()  # where each phase ran (None: not recorded, an older store)
        for column, value in (("host", host_line), ("git_revision", lambda r: r.get("git_revision")),
                              ("actor_restarts", lambda r: r.get("actor_restarts"))):
            phases[column] = [value(recorded[p]) if p in recorded else None for p in phases.get("phase", [])]
        matches = pd.DataFrame(store.matches())
        if len(matches):
            matches["success_rate"] = matches.successes / matches.drives
        results = LeagueResults(run_dir, store.config(), players, phases, matches, history,
                                read_records(run_dir / "records") if any((run_dir / "records").glob("part-*"))
                                else pd.DataFrame(), store.payoff())
    finally:
        store.close()
    return results
