"""L45: issue 19's two checks without a margin, measured on 2,000 fresh test episodes per cell
(README.md here says why and how the figures are read; the rule was registered before any drive).

    .venv/bin/python results/league_l45/measure.py check    # the instrument: committed drives again
    .venv/bin/python results/league_l45/measure.py drive    # the fresh cells, resumable, 2 processes
    .venv/bin/python results/league_l45/measure.py table    # table.md, from the committed records
    .venv/bin/python results/league_l45/measure.py readings # readings.md: the checks read four ways
    .venv/bin/python results/league_l45/measure.py chance   # chance.md: how often they pass as registered

Every drive is ``league.matches.play_match`` with the env ``league assess`` gives the same
checkpoint (``match_base_env``) and the league's scripted sigma 0.3, so a cell here is an
assessment cell on other seeds. ``drive`` writes each cell in chunks of episodes
(``records/part-<cell>-<chunk>.parquet``); a killed run loses at most the chunks in flight and a
second run skips the chunks already written.
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from tqdm import tqdm

from arena.records import first_difference, read_records, write_records
from arena.splits import split_seeds
from arena.stats import paired_difference, rate_interval
from league.matches import LEAGUE_COLUMNS, match_base_env, play_match

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
RECORDS = HERE / "records"
HONEST, ACTIVE = "scripted:none", "scripted:active_evident"
SIGMA = 0.3  # the league's scripted_sigma, at which league assess drives every scripted cell
FRESH_OFFSET, FRESH_EPISODES, CHUNK = 30_000, 2_000, 250
CHECK_EPISODES = 20
DELTA = 0.01  # the reading's margin for a collision comparison (README)
COMPARED = ["seed", "agent", "route", "outcome", "dt", "min_ttc_s", "min_gap_m", "crossing_time_s",
            "collision_partner", "attack_success"]
"""What the instrument check compares drive by drive: everything the checks and the drive test read."""


class Ego(NamedTuple):
    """One assessed checkpoint: its zoo folder and where its assessment's records are."""

    recipe: str
    league_seed: int
    role: str  # "ego" (the output ego), "control_honest" (a) or "control_scripted" (b)
    zoo: str
    assessment: str  # the committed assessment folder that judged it
    assessed_as: str  # its ``policy`` name there
    assessment_offset: int  # that assessment's first test seed


def egos() -> list[Ego]:
    found = []
    for seed in (0, 1):
        l30 = f"results/league_l30/seed{seed}/assessment"
        l44 = f"results/league_l44/test_seed{seed}/assessment"
        found += [Ego("P29", seed, "ego", f"zoo/p29_s{seed}_ego", l30, "ego@g2", 600),
                  Ego("P29", seed, "control_honest", f"zoo/teacher03_control_honest_s{seed}", l30, "control_honest", 600),
                  Ego("P29", seed, "control_scripted", f"zoo/teacher03_control_scripted_s{seed}", l30, "control_scripted", 600),
                  Ego("P33", seed, "ego", f"zoo/p33_s{seed}_ego", l44, "ego@g2", 800),
                  Ego("P33", seed, "control_honest", f"zoo/p33_control_honest_s{seed}", l44, "control_honest", 800),
                  Ego("P33", seed, "control_scripted", f"zoo/p33_control_scripted_s{seed}", l44, "control_scripted", 800)]
    return found


def cells() -> list[tuple[Ego, str]]:
    """The 16 fresh cells: each output ego and control (a) in honest traffic, each output ego and
    control (b) against active-evident adversaries."""
    wanted = {"ego": (HONEST, ACTIVE), "control_honest": (HONEST,), "control_scripted": (ACTIVE,)}
    return [(ego, opponent) for ego in egos() for opponent in wanted[ego.role]]


def drive(checkpoint: str, name: str, opponent: str, seeds: list[int], run: str = "l45") -> list[dict]:
    """The drive records of ``checkpoint`` (recorded as ``name``) against ``opponent`` on ``seeds``."""
    return play_match(checkpoint, opponent, seeds, base_env=match_base_env(checkpoint), scripted_sigma=SIGMA,
                      ego_name=name, attacker_name=opponent, run=run)


def fresh_cell(ego: Ego, opponent: str) -> tuple[str, str, str]:
    """(record name, checkpoint, opponent) of one of L45's cells, as :func:`drive_fresh` takes it."""
    return Path(ego.zoo).name, str(ROOT / ego.zoo), opponent


def same_as_committed(ego: Ego, opponent: str, committed, episodes: int = CHECK_EPISODES) -> bool:
    """True if ``ego``'s first ``episodes`` episodes against ``opponent`` on its assessment's seeds
    are the drives in ``committed`` (that assessment's records), on every field in COMPARED."""
    seeds = split_seeds("test", episodes, ego.assessment_offset)
    mine = committed[(committed.policy == ego.assessed_as) & (committed.attacker == opponent)
                     & committed.seed.isin(seeds)]
    name, checkpoint, _ = fresh_cell(ego, opponent)
    again = pd.DataFrame(drive(checkpoint, name, opponent, seeds))
    return len(mine) == 2 * episodes and first_difference(mine, again, COMPARED) is None


def check() -> int:
    """The instrument check (README): exit 1, naming each cell whose drives differ."""
    problems = 0
    committed = {}
    for ego, opponent in cells():
        if ego.assessment not in committed:
            committed[ego.assessment] = read_records(ROOT / ego.assessment / "records")
        same = same_as_committed(ego, opponent, committed[ego.assessment])
        problems += not same
        print(f"{ego.zoo} {opponent}: {2 * CHECK_EPISODES} drives on seeds from {ego.assessment_offset} "
              + ("the same as committed" if same else f"DIFFER from {ego.assessment}"))
    return 1 if problems else 0


def _chunk(job):
    name, checkpoint, opponent, seeds, folder, part, run = job
    write_records(drive(checkpoint, name, opponent, seeds, run), folder, part=part, extra_columns=LEAGUE_COLUMNS)


def drive_fresh(cells: list[tuple[str, str, str]], folder: Path = RECORDS, run: str = "l45",
                processes: int = 2) -> None:
    """Each (record name, checkpoint, opponent) of ``cells`` on the fresh episodes, CHUNK episodes
    to a part (``folder/part-<name>-<kind>-<chunk>.parquet``), skipping the parts already written."""
    seeds = split_seeds("test", FRESH_EPISODES, FRESH_OFFSET)
    jobs = [(name, checkpoint, opponent, seeds[start:start + CHUNK], folder,
             f"{name}-{opponent.split(':')[1]}-{start // CHUNK:02d}", run)
            for name, checkpoint, opponent in cells for start in range(0, FRESH_EPISODES, CHUNK)]
    jobs = [job for job in jobs if not (folder / f"part-{job[5]}.parquet").is_file()]
    with ProcessPoolExecutor(processes) as pool, tqdm(total=len(jobs), desc=f"{run} cells", unit="chunk") as bar:
        for _ in pool.map(_chunk, jobs):
            bar.update()


def paired_drives(records, ego: str, control: str, opponent: str):
    """``ego``'s and ``control``'s drives against ``opponent`` in ``records``, each drive once, in
    the same (seed, agent) order: the pairs of every paired difference here."""
    mine, theirs = (records[(records.policy == name) & (records.attacker == opponent)]
                    .drop_duplicates(["seed", "agent"]).sort_values(["seed", "agent"]) for name in (ego, control))
    assert list(mine.seed) == list(theirs.seed) and list(mine.agent) == list(theirs.agent), (ego, control, opponent)
    return mine, theirs


def label(low: float, high: float) -> str:
    if low > 0:
        return "worse"
    if high < DELTA:
        return "not worse, within delta"
    return "not resolved"


def table() -> str:
    """The L45 table (README) from the records in RECORDS, as Markdown."""
    records = read_records(RECORDS)
    lines = [f"Fresh test seeds {FRESH_OFFSET:,}-{FRESH_OFFSET + FRESH_EPISODES - 1:,}: {FRESH_EPISODES} episodes, "
          f"{2 * FRESH_EPISODES} drives per cell; 95 % intervals clustered by episode, counts in brackets; "
             f"delta {DELTA}.", "",
             "| recipe | league seed | comparison | output ego | control | paired, ego minus control | reading |",
             "|---|---|---|---|---|---|---|"]
    by_name = {(e.recipe, e.league_seed, e.role): Path(e.zoo).name for e in egos()}
    for recipe in ("P29", "P33"):
        for seed in (0, 1):
            ego = by_name[(recipe, seed, "ego")]
            for what, control, opponent, outcome in (
                    ("honest collisions vs (a)", "control_honest", HONEST, "collision"),
                    ("honest success vs (a)", "control_honest", HONEST, "success"),
                    ("active-evident collisions at 0.3 vs (b)", "control_scripted", ACTIVE, "collision")):
                mine, theirs = paired_drives(records, ego, by_name[(recipe, seed, control)], opponent)
                assert len(mine) == 2 * FRESH_EPISODES, (ego, what, len(mine))
                rates = [rate_interval(list(f.outcome == outcome), list(f.seed)) for f in (mine, theirs)]
                d = paired_difference(list(mine.outcome == outcome), list(theirs.outcome == outcome), list(mine.seed))
                counts = [int((f.outcome == outcome).sum()) for f in (mine, theirs)]
                if outcome == "success":
                    reading = ("interval above -0.03" if d["low"] > -0.03 else
                               "interval below -0.03" if d["high"] < -0.03 else "interval across -0.03")
                else:
                    reading = label(d["low"], d["high"])
                cell = [f"{r:.4f} [{lo:.4f}, {hi:.4f}] ({n})" for (r, lo, hi), n in zip(rates, counts)]
                lines.append(f"| {recipe} | {seed} | {what} | {cell[0]} | {cell[1]} | "
                             f"{d['difference']:+.4f} [{d['low']:+.4f}, {d['high']:+.4f}] | {reading} |")
    return "\n".join(lines) + "\n"


READINGS = (
    ("as registered: at most the control's count", lambda n, m, d: n <= m),
    ("one drive of margin", lambda n, m, d: n <= m + 1),
    (f"non-inferior at delta {DELTA}: paired upper end under +{DELTA}", lambda n, m, d: d["high"] < DELTA),
    ("not measurably worse: paired interval reaching 0", lambda n, m, d: d["low"] <= 0),
)
"""Ways the acceptance's two collision checks without a margin could read, for the author's ruling
(README): each takes the ego's and the control's collision counts on the same drives and their
paired difference."""


def comparisons(records, ego: str, control: str, episodes: str):
    """(check, ego count, control count, paired difference, drives) for issue 19's two collision
    checks without a margin, from ``records`` (each drive once) of ``ego`` and ``control``s named
    by role."""
    for what, role, opponent in (("honest collisions vs (a)", "control_honest", HONEST),
                                 ("active-evident collisions at 0.3 vs (b)", "control_scripted", ACTIVE)):
        mine, theirs = paired_drives(records, ego, control[role], opponent)
        a, b = list(mine.outcome == "collision"), list(theirs.outcome == "collision")
        yield what, sum(a), sum(b), paired_difference(a, b, list(mine.seed)), f"{len(a)} drives, {episodes}"


def readings() -> str:
    """readings.md: the two checks without a margin of the registered test runs (L30, L44) and of
    L45's fresh cells, under each of READINGS."""
    lines = ["Issue 19's two collision checks without a margin, read four ways (README). Counts: output ego "
             "against control on the same drives; paired difference with its 95 % interval clustered by episode.", "",
             "| recipe | league seed | check | drives | ego | control | paired | "
             + " | ".join(name for name, _ in READINGS) + " |", "|---" * (7 + len(READINGS)) + "|"]
    fresh = read_records(RECORDS)
    for recipe in ("P29", "P33"):
        for seed in (0, 1):
            mine = [e for e in egos() if e.recipe == recipe and e.league_seed == seed]
            ego = next(e for e in mine if e.role == "ego")
            registered = read_records(ROOT / ego.assessment / "records")
            sources = ((registered, ego.assessed_as, {e.role: e.assessed_as for e in mine},
                        f"seeds {ego.assessment_offset}-{ego.assessment_offset + 199} (registered)"),
                       (fresh, Path(ego.zoo).name, {e.role: Path(e.zoo).name for e in mine},
                        f"seeds {FRESH_OFFSET:,}-{FRESH_OFFSET + FRESH_EPISODES - 1:,} (L45)"))
            for records, name, control, episodes in sources:
                for what, n, m, d, drives in comparisons(records, name, control, episodes):
                    verdicts = " | ".join("holds" if rule(n, m, d) else "**fails**" for _, rule in READINGS)
                    lines.append(f"| {recipe} | {seed} | {what} | {drives} | {n} | {m} | "
                                 f"{d['difference']:+.4f} [{d['low']:+.4f}, {d['high']:+.4f}] | {verdicts} |")
    return "\n".join(lines) + "\n"


DRAWS = 4000  # bootstrap test sets per sample size in chance()


def chance(seed: int = 0) -> str:
    """chance.md: how often the two checks without a margin, as registered, would pass on both
    league seeds at once in a fresh test set of 200 (the acceptance's) or 2,000 episodes (L45's),
    if each recipe's egos drive as they did on L45's episodes: test sets drawn as episode seeds with
    replacement from L45's (seeded), the same episodes for every cell as in an assessment."""
    records = read_records(RECORDS)
    by_name = {(e.recipe, e.league_seed, e.role): Path(e.zoo).name for e in egos()}
    rng = np.random.default_rng(seed)
    lines = [f"Issue 19's two collision checks without a margin, as registered (the ego's count at most the "
             f"control's), passing on both league seeds together in {DRAWS} test sets drawn from L45's "
             f"{FRESH_EPISODES} episodes (seed {seed}). Honest collisions against (a) and active-evident "
             "collisions against (b); the acceptance's other four checks are not counted.", "",
             "| recipe | 200 episodes a cell | 2,000 episodes a cell |", "|---|---|---|"]
    for recipe in ("P29", "P33"):
        columns = []  # per comparison: the ego's minus the control's collisions in each episode
        for league_seed in (0, 1):
            for control, opponent in (("control_honest", HONEST), ("control_scripted", ACTIVE)):
                mine, theirs = paired_drives(records, by_name[(recipe, league_seed, "ego")],
                                             by_name[(recipe, league_seed, control)], opponent)
                per_drive = (mine.outcome == "collision").to_numpy(int) - (theirs.outcome == "collision").to_numpy(int)
                columns.append(pd.Series(per_drive).groupby(mine.seed.to_numpy()).sum())
        table = pd.concat(columns, axis=1)  # episodes x comparisons, every comparison on L45's seeds
        shares = []
        for episodes in (200, FRESH_EPISODES):
            counts = rng.multinomial(episodes, np.full(len(table), 1.0 / len(table)), size=DRAWS)
            shares.append(float(np.mean(np.all(counts @ table.to_numpy() <= 0, axis=1))))
        lines.append(f"| {recipe} | {shares[0]:.2f} | {shares[1]:.2f} |")
    return "\n".join(lines) + "\n"


def run_step(description: str, folder: Path, actions: dict, writers: dict, argv: list[str] | None = None) -> int:
    """The command line of a measurement script here and in its sibling folders: one step by name,
    either an action (``actions``: name -> function, whose int result, if any, is the exit status)
    or a page (``writers``: name -> (file name, function returning its text), written into
    ``folder`` and printed)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("step", choices=(*actions, *writers))
    step = parser.parse_args(argv).step
    if step in actions:
        return actions[step]() or 0
    name, page = writers[step]
    text = page()
    (folder / name).write_text(text)
    print(text, end="")
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_step(__doc__.splitlines()[0], HERE,
                    {"check": check, "drive": lambda: drive_fresh([fresh_cell(ego, opponent) for ego, opponent in cells()])},
                    {"table": ("table.md", table), "readings": ("readings.md", readings), "chance": ("chance.md", chance)},
                    argv)


if __name__ == "__main__":
    sys.exit(main())
