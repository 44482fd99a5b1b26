"""L46: control (a)'s honest collisions over six training seeds per recipe, on L45's fresh test
episodes (README.md here says why and how it is read; registered before any control was trained).

    .venv/bin/python results/league_l46/spread.py drive   # the new controls' cells, resumable, 2 processes
    .venv/bin/python results/league_l46/spread.py table   # table.md, from the committed records

Control seeds 0 and 1 are L45's (their records are in results/league_l45/records); seeds 2-5 were
trained by the commands in README.md into ``runs/l46/`` (not committed: the commands remake them)
and drive here by L45's code, honest traffic, the same 2,000 episodes.
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd
from tqdm import tqdm

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "league_l45"))
import measure as l45  # noqa: E402  (L45's cells, seeds and pairing: one definition of each)

from arena.records import read_records, write_records  # noqa: E402
from arena.splits import split_seeds  # noqa: E402
from arena.stats import rate_interval  # noqa: E402
from league.matches import LEAGUE_COLUMNS, match_base_env, play_match  # noqa: E402

RECORDS = HERE / "records"
NEW_SEEDS = (2, 3, 4, 5)
RECIPES = {"P33": "p33_control_honest_s{seed}", "P29": "p29_control_honest_s{seed}"}
"""Record names of the new controls; seeds 0 and 1 keep L45's names (their zoo folders)."""


def new_controls() -> dict[str, Path]:
    """Record name -> checkpoint of every control trained for L46 (``runs/l46/<recipe>_ctlA_s<seed>``)."""
    return {RECIPES[recipe].format(seed=seed): l45.ROOT / "runs" / "l46" / f"{recipe.lower()}_ctlA_s{seed}" / "ego"
            for recipe in RECIPES for seed in NEW_SEEDS}


def _chunk(job):
    name, checkpoint, seeds, part = job
    rows = play_match(str(checkpoint), l45.HONEST, seeds, base_env=match_base_env(str(checkpoint)),
                      scripted_sigma=l45.SIGMA, ego_name=name, attacker_name=l45.HONEST, run="l46")
    write_records(rows, RECORDS, part=part, extra_columns=LEAGUE_COLUMNS)


def drive(processes: int = 2) -> None:
    seeds = split_seeds("test", l45.FRESH_EPISODES, l45.FRESH_OFFSET)
    jobs = [(name, checkpoint, seeds[start:start + l45.CHUNK], f"{name}-none-{start // l45.CHUNK:02d}")
            for name, checkpoint in new_controls().items()
            for start in range(0, l45.FRESH_EPISODES, l45.CHUNK)]
    jobs = [job for job in jobs if not (RECORDS / f"part-{job[3]}.parquet").is_file()]
    with ProcessPoolExecutor(processes) as pool, tqdm(total=len(jobs), desc="L46 cells", unit="chunk") as bar:
        for _ in pool.map(_chunk, jobs):
            bar.update()


def table() -> str:
    """table.md: each recipe's controls (a) and league egos in L45's honest cells."""
    records = pd.concat([read_records(l45.RECORDS), read_records(RECORDS)], ignore_index=True)
    records = records[records.attacker == l45.HONEST]
    lines = [f"Honest traffic, fresh test seeds {l45.FRESH_OFFSET:,}-{l45.FRESH_OFFSET + l45.FRESH_EPISODES - 1:,} "
             f"({2 * l45.FRESH_EPISODES} drives each, the same for every ego); 95 % intervals clustered by episode.", "",
             "| recipe | ego | honest collisions | rate | honest success |", "|---|---|---|---|---|"]
    for recipe, pattern in RECIPES.items():
        league = [Path(e.zoo).name for e in l45.egos() if e.recipe == recipe and e.role == "ego"]
        controls = {seed: Path(e.zoo).name for e in l45.egos()
                    if e.recipe == recipe and e.role == "control_honest" for seed in [e.league_seed]}
        controls.update({seed: pattern.format(seed=seed) for seed in NEW_SEEDS})
        counts = []
        for label, name in [*((f"league ego, league seed {i}", n) for i, n in enumerate(league)),
                            *((f"control (a), seed {s}", n) for s, n in sorted(controls.items()))]:
            drives = records[records.policy == name].drop_duplicates(["seed", "agent"])
            assert len(drives) == 2 * l45.FRESH_EPISODES, (name, len(drives))
            crashed = drives.outcome == "collision"
            rate, low, high = rate_interval(list(crashed), list(drives.seed))
            if label.startswith("control"):
                counts.append(int(crashed.sum()))
            lines.append(f"| {recipe} | {label} | {int(crashed.sum())} | {rate:.4f} [{low:.4f}, {high:.4f}] | "
                         f"{(drives.outcome == 'success').mean():.4f} |")
        lines.append(f"| {recipe} | control (a), six seeds: lowest-highest | {min(counts)}-{max(counts)} | | |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("step", choices=("drive", "table"))
    args = parser.parse_args(argv)
    if args.step == "drive":
        drive()
    else:
        text = table()
        (HERE / "table.md").write_text(text)
        print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
