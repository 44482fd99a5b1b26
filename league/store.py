"""The run directory's store: SQLite, one transaction per committed phase.

A league run directory holds

* ``league.sqlite``: the config, players, committed phases, match results, the decayed payoff
  table and ratings (with their history), and each phase's provenance (``egos.provenance``:
  versions, host, git revision, and how many Ray actors were restarted during it; a meta row
  per phase, so stores written before it was recorded read as they are);
* ``checkpoints/<player>/``: one immutable checkpoint per snapshot (``egos.checkpoint``: written
  atomically, safe to load);
* ``records/``: every evaluation drive (``arena.records`` Parquet parts, one per match, named
  after the phase and pair, so a phase redone after a kill replaces its parts);
* ``tensorboard/``: training logs.

A phase (train a learner, snapshot it, evaluate the snapshot) is committed by one SQLite
transaction that adds the snapshot player, the matches, the payoff and rating updates and the
phase row together. A kill (even ``kill -9``) before the commit leaves the store as it was at
the last commit: a resumed run redoes the phase from its start, so nothing committed is lost
and nothing is counted twice. SQLite's journal makes the commit itself atomic.
"""
from __future__ import annotations

import json
import math
import sqlite3
import time
from pathlib import Path

from league import payoff as payoff_table
from league.players import Player
from league.ratings import INITIAL_RATING, elo_update

DB_NAME = "league.sqlite"
SCHEMA_VERSION = 1
PROVENANCE_KEY = "provenance:phase"  # meta key of a phase's provenance record, then its index

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS players (
    name TEXT PRIMARY KEY, role TEXT NOT NULL, kind TEXT NOT NULL, spec TEXT NOT NULL,
    generation INTEGER NOT NULL, phase INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS phases (
    phase INTEGER PRIMARY KEY, generation INTEGER NOT NULL, role TEXT NOT NULL, snapshot TEXT NOT NULL,
    agent_steps INTEGER NOT NULL, train_s REAL NOT NULL, evaluate_s REAL NOT NULL, committed_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS matches (
    phase INTEGER NOT NULL, ego TEXT NOT NULL, attacker TEXT NOT NULL, drives INTEGER NOT NULL,
    successes INTEGER NOT NULL, collisions INTEGER NOT NULL, near_misses INTEGER NOT NULL, mean_dt REAL,
    PRIMARY KEY (phase, ego, attacker));
CREATE TABLE IF NOT EXISTS payoff (
    ego TEXT NOT NULL, attacker TEXT NOT NULL, successes REAL NOT NULL, drives REAL NOT NULL,
    PRIMARY KEY (ego, attacker));
CREATE TABLE IF NOT EXISTS ratings (player TEXT PRIMARY KEY, rating REAL NOT NULL);
CREATE TABLE IF NOT EXISTS rating_history (phase INTEGER NOT NULL, player TEXT NOT NULL, rating REAL NOT NULL,
    PRIMARY KEY (phase, player));
"""


EXECUTION_KEYS = ("runtime",)  # how a run executes, not what it computes


def _identity(config: dict) -> dict:
    return {k: v for k, v in config.items() if k not in EXECUTION_KEYS}


class StoreError(ValueError):
    """A run directory that is not one, or a store that does not fit the run."""


class LeagueStore:
    """The run directory's SQLite store (see the module docstring)."""

    def __init__(self, run_dir: str | Path, *, create: bool = False) -> None:
        self.run_dir = Path(run_dir)
        path = self.run_dir / DB_NAME
        if not create and not path.is_file():
            raise StoreError(f"{self.run_dir}: not a league run directory (no {DB_NAME})")
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(path, isolation_level=None)  # explicit transactions only
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=FULL")
        try:
            self.db.executescript(SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{path}: not a league store ({exc})") from None
        version = self.meta("schema_version")
        if version is None:
            self._put_meta("schema_version", str(SCHEMA_VERSION))
        elif int(version) != SCHEMA_VERSION:
            raise StoreError(f"{path}: store schema {version}, this code reads {SCHEMA_VERSION}")

    def close(self) -> None:
        self.db.close()

    # -- meta ------------------------------------------------------------------------------------------
    def meta(self, key: str) -> str | None:
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return row[0] if row else None

    def _put_meta(self, key: str, value: str) -> None:
        self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, value))

    def init_run(self, config: dict, fixed: list[Player]) -> None:
        """Record the config and the fixed members once; a resumed run must bring the same config."""
        stored = self.meta("config")
        if stored is not None:
            if _identity(json.loads(stored)) != _identity(config):
                raise StoreError(f"{self.run_dir}: holds a run of another config; resume it with its own "
                                 f"(config.json there) or start a new run directory")
            return
        self.db.execute("BEGIN IMMEDIATE")
        self._put_meta("config", json.dumps(config, sort_keys=True))
        for p in fixed:
            self._insert_player(p, phase=-1)
            self.db.execute("INSERT OR IGNORE INTO ratings VALUES (?, ?)", (p.name, INITIAL_RATING))
        self.db.execute("COMMIT")

    def extend_generations(self, generations: int) -> None:
        """Raise the run's stored ``generations`` to ``generations`` (never lower). The phases run so
        far are the first phases of the longer run, as each phase's seed depends on its index alone
        (``league.run.phase_seed``) and its opponents on the phases before it, so a resumed run goes on
        as the longer run would have from the start."""
        config = self.config()
        if generations < config["generations"]:
            raise StoreError(f"--generations: {self.run_dir} has {config['generations']} generations; "
                             f"a run can be extended, not cut to {generations}")
        self.db.execute("BEGIN IMMEDIATE")
        self._put_meta("config", json.dumps({**config, "generations": generations}, sort_keys=True))
        self.db.execute("COMMIT")

    # -- reading -----------------------------------------------------------------------------------------
    def config(self) -> dict:
        stored = self.meta("config")
        if stored is None:
            raise StoreError(f"{self.run_dir}: the store holds no config")
        return json.loads(stored)

    def players(self, role: str | None = None) -> list[Player]:
        sql = "SELECT name, role, kind, spec, generation FROM players"
        rows = self.db.execute(sql + (" WHERE role = ?" if role else "") + " ORDER BY phase, name",
                               (role,) if role else ()).fetchall()
        return [Player(*row) for row in rows]

    def player(self, name: str) -> Player:
        for p in self.players():
            if p.name == name:
                return p
        raise StoreError(f"unknown player {name!r}; players: {[p.name for p in self.players()]}")

    def committed_phases(self) -> int:
        return int(self.db.execute("SELECT COUNT(*) FROM phases").fetchone()[0])

    def phases(self) -> list[dict]:
        cur = self.db.execute("SELECT * FROM phases ORDER BY phase")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, row)) for row in cur.fetchall()]

    def payoff(self) -> dict[tuple[str, str], tuple[float, float]]:
        return {(e, a): (s, n) for e, a, s, n in self.db.execute("SELECT ego, attacker, successes, drives FROM payoff")}

    def ratings(self) -> dict[str, float]:
        return dict(self.db.execute("SELECT player, rating FROM ratings").fetchall())

    def rating_history(self) -> list[tuple[int, str, float]]:
        return self.db.execute("SELECT phase, player, rating FROM rating_history ORDER BY phase, player").fetchall()

    def phase_provenance(self) -> dict[int, dict]:
        """Each committed phase's provenance record (phases committed before it was recorded have none)."""
        rows = self.db.execute("SELECT key, value FROM meta WHERE key LIKE ?", (PROVENANCE_KEY + "%",)).fetchall()
        return {int(key[len(PROVENANCE_KEY):]): json.loads(value) for key, value in rows}

    def matches(self) -> list[dict]:
        cur = self.db.execute("SELECT * FROM matches ORDER BY phase, ego, attacker")
        names = [d[0] for d in cur.description]
        rows = [dict(zip(names, row)) for row in cur.fetchall()]
        for row in rows:  # a match without drives has no mean DT: NULL in the store, NaN here
            row["mean_dt"] = math.nan if row["mean_dt"] is None else row["mean_dt"]
        return rows

    # -- the commit ----------------------------------------------------------------------------------------
    def commit_phase(self, *, phase: int, generation: int, role: str, snapshot: Player, agent_steps: int,
                     train_s: float, evaluate_s: float, matches: list[dict], decay: float, elo_k: float,
                     provenance: dict | None = None) -> None:
        """Add the snapshot, its matches, the payoff and rating updates, the phase row and its
        ``provenance`` record (JSON-able; see the module docstring), atomically.

        ``matches``: dicts with ego, attacker, drives, successes, collisions, near_misses, mean_dt.
        """
        if phase != self.committed_phases():
            raise StoreError(f"phase {phase}: the store has {self.committed_phases()} committed phases; "
                             "phases commit in order, once")
        table = self.payoff()
        ratings = self.ratings()
        ratings.setdefault(snapshot.name, INITIAL_RATING)
        for m in matches:
            table = payoff_table.add_match(table, m["ego"], m["attacker"], m["successes"], m["drives"], decay)
            ego_score = 1.0 - m["successes"] / m["drives"]
            ratings[m["ego"]], ratings[m["attacker"]] = elo_update(
                ratings.get(m["ego"], INITIAL_RATING), ratings.get(m["attacker"], INITIAL_RATING), ego_score, elo_k)
        self.db.execute("BEGIN IMMEDIATE")
        try:
            self._insert_player(snapshot, phase=phase)
            for m in matches:
                self.db.execute("INSERT INTO matches VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                                (phase, m["ego"], m["attacker"], m["drives"], m["successes"], m["collisions"],
                                 m["near_misses"], None if math.isnan(m["mean_dt"]) else m["mean_dt"]))  # NULL: no drives
            for (ego, attacker), (s, n) in table.items():
                self.db.execute("INSERT OR REPLACE INTO payoff VALUES (?, ?, ?, ?)", (ego, attacker, s, n))
            for name, rating in ratings.items():
                self.db.execute("INSERT OR REPLACE INTO ratings VALUES (?, ?)", (name, rating))
                self.db.execute("INSERT INTO rating_history VALUES (?, ?, ?)", (phase, name, rating))
            self.db.execute("INSERT INTO phases VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                            (phase, generation, role, snapshot.name, agent_steps, train_s, evaluate_s, time.time()))
            if provenance is not None:
                self._put_meta(f"{PROVENANCE_KEY}{phase}", json.dumps(provenance, sort_keys=True))
            self.db.execute("COMMIT")
        except BaseException:
            self.db.execute("ROLLBACK")
            raise

    def _insert_player(self, p: Player, *, phase: int) -> None:
        self.db.execute("INSERT INTO players VALUES (?, ?, ?, ?, ?, ?)",
                        (p.name, p.role, p.kind, p.spec, p.generation, phase))
