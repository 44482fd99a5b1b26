"""The paper's sigma_train x sigma_test tables (eq. 7-8) from drive-test records.

Rows are policies (with the sigma they trained at), columns the test cells (adversary kind and
sigma_test). Three tables: E(pi) = mean DT, the collision rate and the near-miss rate, each
entry a mean with its 95 % interval (rates: Wilson, clustered by episode; mean DT: the
cluster-robust normal interval; ``arena.stats``). :func:`write_tables` writes them as Markdown
(``tables.md``) and as PNG heatmaps (``<metric>.png``).
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt  # headless, matplotlib picks Agg by itself; a notebook keeps its inline backend
import numpy as np
import pandas as pd

from arena.stats import mean_interval, rate_interval

METRICS = {"mean_dt": ("E(pi) = mean DT", lambda g: mean_interval(g["dt"].to_numpy(), g["seed"].to_numpy())),
           "collision_rate": ("collision rate",
                              lambda g: rate_interval((g["outcome"] == "collision").to_numpy(), g["seed"].to_numpy())),
           "near_miss_rate": ("near-miss rate",
                              lambda g: rate_interval((g["outcome"] == "near_miss").to_numpy(), g["seed"].to_numpy()))}


def cell_of(records: pd.DataFrame) -> np.ndarray:
    """Each record's test cell: its adversary kind, or "honest" at sigma 0."""
    kind = records["adversary_mix"].fillna("").str.split(":").str[0]
    return np.where(records["sigma"] > 0, kind, "honest")


def _row(records: pd.DataFrame) -> pd.Series:
    train = records["sigma_train"].map(lambda s: "" if s is None or (isinstance(s, float) and math.isnan(s))
                                       else f" (sigma_train {s:g})")
    return records["policy"] + train


def sigma_tables(records: pd.DataFrame) -> dict[str, tuple[pd.DataFrame, pd.DataFrame]]:
    """Per metric: (means, 95 % intervals as (low, high) pairs), rows policies, columns "kind sigma_test"."""
    frame = records.assign(row=_row(records), column=[f"{c} {s:g}" for c, s in zip(cell_of(records), records["sigma"])])
    out = {}
    for metric, (_, values) in METRICS.items():
        means, halves = {}, {}
        for (row, column), group in frame.groupby(["row", "column"], sort=True):
            mean, low, high = values(group)
            means[(row, column)], halves[(row, column)] = mean, (low, high)
        index = pd.MultiIndex.from_tuples(list(means))
        mean_table = pd.Series(means, index=index).unstack()
        half_table = pd.Series(halves, index=index).unstack()
        rows, columns = _row_order(frame, mean_table.index), _column_order(mean_table.columns)
        out[metric] = (mean_table.loc[rows, columns], half_table.loc[rows, columns])
    return out


def _row_order(frame: pd.DataFrame, rows) -> list[str]:
    """Policies by sigma_train (scripted ones, without one, last), then by name."""
    train = frame.groupby("row")["sigma_train"].first()
    return sorted(rows, key=lambda r: (math.isnan(train[r]) if isinstance(train[r], float) else True,
                                       train[r] if isinstance(train[r], float) and not math.isnan(train[r]) else 0.0, r))


def _column_order(columns) -> list[str]:
    """The honest cell first, then each adversary kind by sigma_test."""
    def key(column: str):
        kind, sigma = column.rsplit(" ", 1)
        return (kind != "honest", kind, float(sigma))
    return sorted(columns, key=key)


def markdown(tables: dict) -> str:
    parts = []
    for metric, (means, halves) in tables.items():
        parts.append(f"### {METRICS[metric][0]} (mean [95 % interval])\n")
        header = "| policy | " + " | ".join(means.columns) + " |"
        parts += [header, "|" + "---|" * (len(means.columns) + 1)]
        for row in means.index:
            cells = [f"{means.loc[row, c]:.3f} [{halves.loc[row, c][0]:.3f}, {halves.loc[row, c][1]:.3f}]"
                     if not math.isnan(means.loc[row, c]) else "—"
                     for c in means.columns]
            parts.append(f"| {row} | " + " | ".join(cells) + " |")
        parts.append("")
    return "\n".join(parts)


def draw_heatmap(ax, means: pd.DataFrame, title: str, halves: pd.DataFrame | None = None, *, cmap: str = "viridis",
                 vmin: float | None = None, vmax: float | None = None):
    """A table as a heatmap on ``ax``, each cell labelled with its value (and its 95 % interval,
    ``halves`` holding (low, high) pairs)."""
    values = means.to_numpy(dtype=float)
    image = ax.imshow(values, cmap=cmap, aspect="auto", vmin=vmin, vmax=vmax)
    ax.set_xticks(range(len(means.columns)), means.columns, rotation=30, ha="right")
    ax.set_yticks(range(len(means.index)), means.index)
    finite = values[np.isfinite(values)]
    low, high = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    for (i, j), value in np.ndenumerate(values):
        if not math.isnan(value):
            label = f"{value:.2f}" if halves is None else f"{value:.2f}\n[{halves.iloc[i, j][0]:.2f}, {halves.iloc[i, j][1]:.2f}]"
            light = value < (low + high) / 2 if cmap == "viridis" else value > (low + high) / 2
            ax.text(j, i, label, ha="center", va="center", fontsize=8, color="white" if light else "black")
    ax.set_title(title)
    return image


def heatmap(means: pd.DataFrame, title: str, path: Path) -> None:
    # room on the left for the row labels (checkpoint names are long): about 0.07 in per character
    label_in = 0.07 * max([8, *(len(str(row)) for row in means.index)])
    fig, ax = plt.subplots(figsize=(1.6 + label_in + 1.3 * len(means.columns), 1.2 + 0.6 * len(means.index)))
    fig.colorbar(draw_heatmap(ax, means, title), ax=ax)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def newest_records(root: str | Path = Path(__file__).resolve().parents[1] / "runs") -> Path:
    """The records folder of the most recent evaluation or sweep under ``root`` (the project's ``runs/``)."""
    folders = [p for pattern in ("evaluate-*/records", "sweep-*/records") for p in Path(root).glob(pattern)]
    if not folders:
        raise FileNotFoundError(f"{root}: no evaluation records here (python -m egos.evaluate ...)")
    return max(folders, key=lambda p: p.stat().st_mtime)


def write_tables(records: pd.DataFrame, out_dir: str | Path) -> Path:
    """Write ``tables.md`` and one heatmap PNG per metric into ``out_dir``; returns the Markdown path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tables = sigma_tables(records)
    (out_dir / "tables.md").write_text(markdown(tables))
    for metric, (means, _) in tables.items():
        heatmap(means, METRICS[metric][0], out_dir / f"{metric}.png")
    return out_dir / "tables.md"
