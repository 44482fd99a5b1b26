"""Per-episode drive-test records: one row per ego per episode, in a folder of Parquet files.

A results folder holds ``part-*.parquet`` files; each write adds a new part through a hidden
temporary file and an atomic rename, so concurrent or interrupted writers never leave a
half-written part where a reader sees it, and appending never rewrites earlier results.
``read_records(folder)`` loads the whole folder into one pandas DataFrame.

The row format (the same for the demo and ``egos.evaluate``): run, scenario, policy,
sigma_train (the sigma a learned policy trained at; NaN for scripted ones), sigma (the test sigma),
adversary_mix (the kinds and weights sigma drew from), n_adversaries, seed, episode, agent,
route, outcome, dt, min_ttc_s, min_gap_m, crossing_time_s, collision_partner,
collision_partner_kind, collision_partner_attack (the partner's CAM attack, if an adversary),
sumo_seed, split (the seed split of the episode's seed, ``arena.splits``).
"""
from __future__ import annotations

import math
import os
import uuid
from pathlib import Path
from typing import Iterable, Sequence

import pandas as pd

from arena.scoring import OUTCOMES
from arena.splits import split_of
from arena.stats import mean_interval, rate_interval

RECORD_COLUMNS = ("run", "scenario", "policy", "sigma_train", "sigma", "adversary_mix", "n_adversaries", "seed", "episode", "agent",
                  "route", "outcome", "dt", "min_ttc_s", "min_gap_m", "crossing_time_s", "collision_partner",
                  "collision_partner_kind", "collision_partner_attack", "sumo_seed", "split")


def episode_records(env, final_infos: dict[str, dict], *, run: str, policy: str, seed: int, episode: int,
                    sigma_train: float = math.nan) -> list[dict]:
    """Rows for one finished episode from each ego's final ``info`` (attackers' infos are skipped)."""
    rows = []
    specs = {v.vehicle_id: v for v in env.population.vehicles}
    mix = ",".join(f"{k}:{w:g}" for k, w in sorted(env.config.adversaries.mix.items())) if env.config.sigma > 0 else ""
    n_adversaries = sum(v.role == "adversary" for v in env.population.vehicles)
    for agent, info in sorted(final_infos.items()):
        if info.get("role", "ego") != "ego":
            continue  # an attacker's outcome is not a drive test
        partner = specs.get(info["collision_partner"])
        rows.append({
            "run": run, "scenario": env.scenario.name, "policy": policy, "sigma_train": sigma_train,
            "sigma": env.config.sigma,
            "adversary_mix": mix, "n_adversaries": n_adversaries,
            "seed": seed, "episode": episode, "agent": agent, "route": info["route"],
            "outcome": info["outcome"], "dt": info["dt"], "min_ttc_s": info["min_ttc_s"],
            "min_gap_m": info["min_gap_m"], "crossing_time_s": info["crossing_time_s"],
            "collision_partner": info["collision_partner"], "collision_partner_kind": info["collision_partner_kind"],
            "collision_partner_attack": partner.attack if partner is not None else None,
            "sumo_seed": env.sumo_seed, "split": split_of(seed),
        })
    return rows


def write_records(rows: Iterable[dict], folder: str | Path, *, part: str | None = None,
                  extra_columns: tuple[str, ...] = ()) -> Path:
    """Append ``rows`` to the results folder as one new Parquet part; returns the part's path.

    ``part`` names the part (``part-<part>.parquet``): writing the same part again replaces it,
    which is how a resumed job re-does a unit of work without counting it twice.
    ``extra_columns`` are kept after the standard ones (e.g. a league's ``attacker``).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    frame = pd.DataFrame(list(rows), columns=list(RECORD_COLUMNS) + list(extra_columns))
    name = f"part-{part or uuid.uuid4().hex}.parquet"
    tmp = folder / f".{name}.tmp"  # readers skip hidden files
    frame.to_parquet(tmp, index=False)
    os.replace(tmp, folder / name)
    return folder / name


def read_records(folder: str | Path) -> pd.DataFrame:
    """Every record in a results folder, as one DataFrame."""
    parts = sorted(Path(folder).glob("part-*.parquet"))
    if not parts:
        raise FileNotFoundError(f"{folder}: no record files (part-*.parquet) here")
    return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)


def first_difference(a: pd.DataFrame, b: pd.DataFrame, columns: Sequence[str]) -> int | None:
    """Where two sets of drive records (e.g. committed ones and the same drives made again) first
    differ on ``columns``: the row index in (seed, agent) order, the shorter one's length if one
    is the other's beginning, None if they are the same. Compared as text, because a part's dtypes
    depend on how it was written (a part without a collision has no partner strings) and its
    values do not."""
    a, b = (frame[list(columns)].astype(str).sort_values(["seed", "agent"]).reset_index(drop=True) for frame in (a, b))
    if a.equals(b):
        return None
    shorter = min(len(a), len(b))
    return next((i for i in range(shorter) if not a.iloc[i].equals(b.iloc[i])), shorter)


def outcome_table(records: pd.DataFrame, by: str | list[str] = "policy") -> pd.DataFrame:
    """Per group: drives, episodes, the seed splits, each outcome's rate with its 95 % interval
    (``<outcome>_rate``, ``_low``, ``_high``: Wilson, clustered by episode seed, ``arena.stats``)
    and mean DT with its clustered interval."""
    keys = [by] if isinstance(by, str) else list(by)
    rows = []
    for key, group in records.groupby(keys, sort=True):
        row = dict(zip(keys, key if isinstance(key, tuple) else (key,)))
        row["drives"], row["episodes"] = len(group), group["seed"].nunique()
        row["split"] = ",".join(sorted(group["split"].dropna().unique())) if "split" in group else ""
        episodes = group["seed"].to_numpy()
        for outcome in OUTCOMES:
            row[f"{outcome}_rate"], row[f"{outcome}_low"], row[f"{outcome}_high"] = rate_interval(
                (group["outcome"] == outcome).to_numpy(), episodes)
        row["mean_dt"], row["mean_dt_low"], row["mean_dt_high"] = mean_interval(group["dt"].to_numpy(), episodes)
        rows.append(row)
    return pd.DataFrame(rows)


def interval_text(rate: float, low: float, high: float, digits: int = 3) -> str:
    """"0.953 [0.929, 0.969]": a figure with its 95 % interval."""
    return f"{rate:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
