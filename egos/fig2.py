"""Fig. 2 of the paper, steps 1-4, from the records of two sweeps, and its hypothesis answered.

    python -m egos.fig2 --plain DIR --robust DIR [--out results/fig2]

DIR is a sweep folder (``egos.sweep``: its ``records/`` and ``policies.json``) or a copy of
those two (``results/fig2/sweeps/<name>/``, committed so that anyone can regenerate the tables).
The paper's four steps are the two sweeps seen per adversary kind:

==== ========= ====================================
step variant   adversary kind (training and tests)
==== ========= ====================================
1    plain     active_evident
2    plain     passive_non_evident
3    robust    passive_non_evident (against step 2)
4    robust    active_evident (against step 1)
==== ========= ====================================

A variant's pi_0 (sigma_train 0, honest traffic) belongs to both of its steps. Every policy is
driven in every test cell, both kinds, so each step's table shows the other kind too.

Every figure is a mean over training seeds and evaluation episodes with the 95 % interval of the
crossed bootstrap (``arena.stats.crossed_bootstrap``): per (training seed, episode) a policy's
value is the mean over the episode's egos, and training seeds and episodes are resampled
independently. Comparisons pair: the same training seed (so the same warm start) on the same
episodes. A policy or cell with fewer seeds than the others is shown with its seed count and
compared only on the seeds both sides have.

The hypothesis (the paper, Sec. III): a robustified policy is more effective against
passive-non-evident adversaries than against active-evident ones. Measured as the difference of
the robust variant's gains, step 3's minus step 4's, at sigma_train = sigma_test = s:
(E(pi_s) - E(pi_0)) against passive-non-evident adversaries at s, minus the same against
active-evident adversaries at s, paired. Verdict at ``HEADLINE_SIGMA``: supported if its
interval lies above 0, contradicted if below, otherwise not resolved at this power.

Writes into ``--out``: ``tables.md`` (per step E(pi) = mean DT, the collision and success rates
for every sigma_train x test cell; the gains E(pi_s) - E(pi_0), and over the clone every pi
started from where it was driven; the hypothesis; the issue's acceptance figures; per training
seed, each policy's honest success and collisions and its collisions at sigma 0.3 of each kind,
the figures the zoo cites), ``summary.json`` (the same numbers) and ``mean_dt.png`` /
``collision_rate.png`` (one heatmap per step). The same records give the same files, byte for
byte (the bootstrap's draws are seeded).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib.pyplot as plt  # headless, matplotlib picks Agg by itself (as egos.tables)
import numpy as np
import pandas as pd

from arena.records import read_records
from arena.stats import crossed_bootstrap
from egos.tables import cell_of, draw_heatmap

KINDS = ("active_evident", "passive_non_evident")
STEPS = {1: ("plain", "active_evident"), 2: ("plain", "passive_non_evident"),
         3: ("robust", "passive_non_evident"), 4: ("robust", "active_evident")}
METRICS = {"mean_dt": "E(pi) = mean DT", "collision_rate": "collision rate", "success_rate": "success rate"}
HEADLINE_SIGMA = 0.3
"""The sigma of the verdict and of the issue's acceptance figure (pi_0.3 against pi_0)."""


def load_sweep(folder: str | Path, variant: str) -> pd.DataFrame:
    """One row per (policy, test cell, episode): the policy's training seed, kind and sigma_train
    (from ``policies.json``), the cell, and the episode's metrics averaged over its egos."""
    folder = Path(folder)
    for needed in ("policies.json", "records"):
        if not (folder / needed).exists():
            raise FileNotFoundError(f"{folder}: not a sweep folder (no {needed}; python -m egos.sweep makes one)")
    policies = pd.DataFrame(json.loads((folder / "policies.json").read_text()))
    records = read_records(folder / "records")
    unknown = sorted(set(records["policy"]) - set(policies["policy"]))
    if unknown:
        raise ValueError(f"{folder}: records of policies that policies.json does not name: {unknown[:3]}")
    drives = records.assign(test_kind=cell_of(records), sigma_test=records["sigma"],
                            dt=records["dt"].astype(float), collision=(records["outcome"] == "collision").astype(float),
                            success=(records["outcome"] == "success").astype(float),
                            near_miss=(records["outcome"] == "near_miss").astype(float),
                            timeout=(records["outcome"] == "timeout").astype(float))
    episodes = drives.groupby(["policy", "test_kind", "sigma_test", "seed"], as_index=False)[
        ["dt", "collision", "success", "near_miss", "timeout"]].mean()
    episodes = episodes.rename(columns={"seed": "episode", "dt": "mean_dt", "collision": "collision_rate",
                                        "success": "success_rate", "near_miss": "near_miss_rate",
                                        "timeout": "timeout_rate"})
    out = episodes.merge(policies[["policy", "seed", "train_kind", "sigma_train"]], on="policy")
    return out.assign(variant=variant)


def value_table(frame: pd.DataFrame, variant: str, train_kind: str, sigma_train: float, test_kind: str,
                sigma_test: float, metric: str) -> pd.DataFrame:
    """Training seeds x episodes of one policy in one cell (NaN where an episode is missing)."""
    rows = frame[(frame.variant == variant) & (frame.train_kind == train_kind) & np.isclose(frame.sigma_train, sigma_train)
                 & (frame.test_kind == test_kind) & np.isclose(frame.sigma_test, sigma_test)]
    return rows.pivot(index="seed", columns="episode", values=metric)


def _complete(table: pd.DataFrame) -> pd.DataFrame:
    """The seeds that have every episode."""
    return table[table.notna().all(axis=1)]


def estimate(table: pd.DataFrame) -> dict:
    table = _complete(table)
    if table.empty:
        return {"mean": math.nan, "low": math.nan, "high": math.nan, "seeds": 0, "episodes": 0}
    mean, low, high = crossed_bootstrap(table.to_numpy())
    return {"mean": mean, "low": low, "high": high, "seeds": len(table), "episodes": table.shape[1]}


def paired(a: pd.DataFrame, b: pd.DataFrame) -> dict:
    """A - B on the training seeds and episodes both have."""
    a, b = _complete(a), _complete(b)
    seeds = a.index.intersection(b.index)
    episodes = a.columns.intersection(b.columns)
    return estimate(a.loc[seeds, episodes] - b.loc[seeds, episodes])


def test_cells(frame: pd.DataFrame) -> list[tuple[str, float]]:
    """The cells driven: honest traffic first, then each kind by sigma_test."""
    cells = {(k, float(s)) for k, s in zip(frame.test_kind, frame.sigma_test)}
    return sorted(cells, key=lambda c: (c[0] != "honest", c[0], c[1]))


def step_policies(frame: pd.DataFrame, variant: str, kind: str) -> list[tuple[str, float]]:
    """(train_kind, sigma_train) of a step's policies: the variant's clone (the warm start every
    pi started from) and pi_0, where driven, then the kind's by sigma."""
    policies = frame[frame.variant == variant][["train_kind", "sigma_train"]].drop_duplicates()
    start = [(k, 0.0) for k in ("clone", "honest") if (policies.train_kind == k).any()]
    return start + sorted((kind, float(s)) for s in policies[policies.train_kind == kind].sigma_train)


KIND_LABELS = {"active_evident": "AE", "passive_non_evident": "PNE"}


def cell_label(kind: str, sigma: float) -> str:
    return "honest" if kind == "honest" else f"{KIND_LABELS[kind]} {sigma:g}"


def policy_label(train_kind: str, sigma: float) -> str:
    return {"honest": "pi_0", "clone": "clone"}.get(train_kind, f"pi_{sigma:g}")


def analyse(frame: pd.DataFrame) -> dict:
    """Every number of the report: per step the table and the gains, the hypothesis, the acceptance."""
    cells = test_cells(frame)
    steps = {}
    for step, (variant, kind) in STEPS.items():
        if not (frame.variant == variant).any():
            continue
        policies = step_policies(frame, variant, kind)
        if not any(train_kind == kind for train_kind, _ in policies):
            continue  # no pi of this kind yet (a pilot, or a sweep part-way)
        table = {metric: {policy_label(*p): {cell_label(*c): estimate(value_table(frame, variant, *p, *c, metric))
                                             for c in cells} for p in policies} for metric in METRICS}
        def gains_over(base: str) -> dict:
            return {policy_label(*p): {
                cell_label(*c): {metric: paired(value_table(frame, variant, *p, *c, metric),
                                                value_table(frame, variant, base, 0.0, *c, metric))
                                 for metric in ("mean_dt", "collision_rate")}
                for c in cells if c[0] in ("honest", kind)} for p in policies if p[0] == kind}

        # over pi_0, the paper's measure; over the clone, what fine-tuning bought from the start
        steps[step] = {"variant": variant, "kind": kind, "table": table, "gains": gains_over("honest"),
                       "gains_over_clone": gains_over("clone") if (policies[0][0] == "clone") else {}}
    return {"steps": steps, "hypothesis": hypothesis(frame), "acceptance": acceptance(frame), "per_seed": per_seed(frame)}


def _gain(frame, variant, kind, sigma, metric="mean_dt") -> pd.DataFrame:
    return value_table(frame, variant, kind, sigma, kind, sigma, metric) - \
        value_table(frame, variant, "honest", 0.0, kind, sigma, metric)


def hypothesis(frame: pd.DataFrame) -> dict:
    """Step 3's gain minus step 4's at each sigma both have, and the verdict at HEADLINE_SIGMA."""
    robust = frame[(frame.variant == "robust") & (frame.train_kind != "honest")]
    sigmas = sorted(set(robust[robust.train_kind == KINDS[0]].sigma_train) & set(robust[robust.train_kind == KINDS[1]].sigma_train))
    out = {"by_sigma": {}}
    for sigma in sigmas:
        passive, active = _gain(frame, "robust", KINDS[1], sigma), _gain(frame, "robust", KINDS[0], sigma)
        # the same in collisions, beside the verdict: E(pi) scores a drive that waits out its time
        # as a crash, so a gain in E(pi) and a fall in collisions can part ways
        hits_passive = _gain(frame, "robust", KINDS[1], sigma, "collision_rate")
        hits_active = _gain(frame, "robust", KINDS[0], sigma, "collision_rate")
        out["by_sigma"][f"{sigma:g}"] = {"gain_passive": estimate(passive), "gain_active": estimate(active),
                                        "difference": paired(passive, active),
                                        "collisions_passive": estimate(hits_passive),
                                        "collisions_active": estimate(hits_active),
                                        "collisions_difference": paired(hits_passive, hits_active)}
    headline = out["by_sigma"].get(f"{HEADLINE_SIGMA:g}")
    if headline is None:
        out["verdict"] = "not measured (no robust policies of both kinds at sigma %g)" % HEADLINE_SIGMA
    else:
        d = headline["difference"]
        out["verdict"] = ("supported" if d["low"] > 0 else "contradicted" if d["high"] < 0
                          else "not resolved at this power")
    return out


ACCEPTANCE_STEPS = {"step 1": "plain", "step 4": "robust"}
"""Where the issue's acceptance figure is read: the pi_0.3 trained against active-evident
adversaries of each variant, against that variant's pi_0 (step 1 is the plain reading, step 4
the robust one; the report gives both and says which holds)."""


def acceptance(frame: pd.DataFrame) -> dict:
    """Issue 20's figure per variant: its pi_0.3 trained against active-evident adversaries against
    its pi_0, at active-evident 0.3 and in honest traffic."""
    return {step: acceptance_of(frame, variant) for step, variant in ACCEPTANCE_STEPS.items()}


def acceptance_of(frame: pd.DataFrame, variant: str) -> dict:
    s = HEADLINE_SIGMA
    kind = KINDS[0]
    rows = frame[frame.variant == variant]
    if not ((rows.train_kind == kind) & np.isclose(rows.sigma_train, s)).any():
        return {"measured": False, "variant": variant}
    pi_03, pi_0 = value_table(rows, variant, kind, s, kind, s, "collision_rate"), \
        value_table(rows, variant, "honest", 0.0, kind, s, "collision_rate")
    hits = {"pi_0": estimate(pi_0), "pi_0.3": estimate(pi_03)}
    honest = paired(value_table(rows, variant, kind, s, "honest", 0.0, "success_rate"),
                    value_table(rows, variant, "honest", 0.0, "honest", 0.0, "success_rate"))
    difference = paired(pi_03, pi_0)
    ratio = hits["pi_0.3"]["mean"] / hits["pi_0"]["mean"] if hits["pi_0"]["mean"] > 0 else math.nan
    clone = {}
    if (rows.train_kind == "clone").any():  # context: what fine-tuning did to the start, each way
        start = value_table(rows, variant, "clone", 0.0, kind, s, "collision_rate")
        clone = {"collisions": estimate(start), "pi_0.3_minus_clone": paired(pi_03, start),
                 "pi_0_minus_clone": paired(pi_0, start)}
    return {"measured": True, "variant": variant, "collisions": hits, "collision_ratio": ratio,
            "collision_difference": difference, "honest_success_difference": honest, "clone": clone,
            "holds": bool(ratio <= 0.5 and difference["high"] < 0 and honest["mean"] >= -0.03)}


PER_SEED_COLUMNS = (("honest", 0.0, "success_rate"), ("honest", 0.0, "collision_rate"),
                    (KINDS[0], HEADLINE_SIGMA, "collision_rate"), (KINDS[1], HEADLINE_SIGMA, "collision_rate"))
"""The per-training-seed table's columns (cell kind, sigma_test, metric): what the zoo cites."""


def per_seed(frame: pd.DataFrame) -> dict:
    """Per variant, policy and training seed, the plain means over the episodes of the
    ``PER_SEED_COLUMNS`` cells (no interval: one seed), so the spread between seeds shows."""
    out = {}
    for variant in ("plain", "robust"):
        rows = frame[frame.variant == variant]
        policies = rows[["train_kind", "sigma_train"]].drop_duplicates()
        order = sorted(zip(policies.train_kind, policies.sigma_train),
                       key=lambda p: ({"clone": 0, "honest": 1}.get(p[0], 2), p[0], p[1]))
        table = {}
        for train_kind, sigma_train in order:
            name = policy_label(train_kind, sigma_train) + (f" ({KIND_LABELS[train_kind]})"
                                                             if train_kind in KIND_LABELS else "")
            means = {f"{metric} {cell_label(kind, sigma)}":
                     value_table(rows, variant, train_kind, sigma_train, kind, sigma, metric).mean(axis=1)
                     for kind, sigma, metric in PER_SEED_COLUMNS}  # per training seed
            seeds = sorted(set(rows[rows.train_kind == train_kind].seed))
            table[name] = {str(seed): {column: float(by_seed.get(seed, math.nan)) for column, by_seed in means.items()}
                           for seed in seeds}
        if table:
            out[variant] = table
    return out


def _fmt(e: dict, signed: bool = False) -> str:
    if e["seeds"] == 0:
        return "—"
    f = "{:+.3f}" if signed else "{:.3f}"
    return f"{f.format(e['mean'])} [{f.format(e['low'])}, {f.format(e['high'])}]"


def markdown(result: dict) -> str:
    lines = ["# Fig. 2, steps 1-4: the sigma_train x sigma_test tables", "",
             "Generated by `python -m egos.fig2` from the sweeps' records; do not edit. Means over training "
             "seeds and test episodes, [95 % crossed-bootstrap interval] (`arena.stats.crossed_bootstrap`). "
             "AE: active-evident adversaries, PNE: passive-non-evident, at sigma_test.", ""]
    for step, data in result["steps"].items():
        lines += [f"## Step {step}: {data['variant']} egos, trained against {data['kind']}", ""]
        for metric, title in METRICS.items():
            table = data["table"][metric]
            columns = list(next(iter(table.values())))
            lines += [f"### {title}", "", "| policy | seeds | " + " | ".join(columns) + " |",
                      "|" + "---|" * (len(columns) + 2)]
            for policy, row in table.items():
                seeds = sorted({e["seeds"] for e in row.values() if e["seeds"]})
                lines.append(f"| {policy} | {','.join(map(str, seeds)) or 0} | " +
                             " | ".join(_fmt(row[c]) for c in columns) + " |")
            lines.append("")
        for key, base in (("gains", "pi_0"), ("gains_over_clone", "the clone (the warm start)")):
            if not data[key]:
                continue
            lines += [f"### Gain over {base}, paired: E(pi) difference / collision-rate difference", ""]
            columns = list(next(iter(data[key].values())))
            lines += ["| policy | " + " | ".join(columns) + " |", "|" + "---|" * (len(columns) + 1)]
            for policy, row in data[key].items():
                lines.append(f"| {policy} | " + " | ".join(
                    f"{_fmt(row[c]['mean_dt'], True)} / {_fmt(row[c]['collision_rate'], True)}" for c in columns) + " |")
            lines.append("")
    h = result["hypothesis"]
    lines += ["## The hypothesis: robust gains against passive-non-evident minus against active-evident", "",
              "Step 3's gain E(pi_s) - E(pi_0) at PNE s minus step 4's at AE s (robust egos), paired.", ""]
    if h["by_sigma"]:  # a sweep without robust policies of both kinds (e.g. step 1 alone) has no rows
        lines += ["| s | gain vs PNE (step 3) | gain vs AE (step 4) | difference |", "|---|---|---|---|"]
        for sigma, row in h["by_sigma"].items():
            lines.append(f"| {sigma} | {_fmt(row['gain_passive'], True)} | {_fmt(row['gain_active'], True)} | "
                         f"{_fmt(row['difference'], True)} |")
        lines.append("")
    lines += [f"**Verdict at s = {HEADLINE_SIGMA:g}: {h['verdict']}.**", ""]
    if h["by_sigma"]:
        lines += ["The same in collisions (not the paper's measure; beside it because E(pi) scores a drive that "
                  "never crosses as a crash): each kind's change in collision rate, pi_s minus pi_0, and step 3's "
                  "minus step 4's. The hypothesis in these terms would have step 3's change below step 4's.", "",
                  "| s | collision change vs PNE (step 3) | vs AE (step 4) | difference |", "|---|---|---|---|"]
        for sigma, row in h["by_sigma"].items():
            lines.append(f"| {sigma} | {_fmt(row['collisions_passive'], True)} | "
                         f"{_fmt(row['collisions_active'], True)} | {_fmt(row['collisions_difference'], True)} |")
        lines.append("")
    lines += ["## Issue 20's acceptance figure: pi_0.3 trained against AE against its pi_0", "",
              "Read in each variant: step 1 (plain) and step 4 (robust).", ""]
    for step, a in result["acceptance"].items():
        if not a["measured"]:
            lines += [f"* {step} ({a['variant']}): not measured (no pi_0.3 against active-evident adversaries)"]
            continue
        c = a["collisions"]
        lines += [f"* {step} ({a['variant']}): **{'holds' if a['holds'] else 'fails'}**",
                  f"  * collisions at AE {HEADLINE_SIGMA:g}: pi_0 {_fmt(c['pi_0'])}, pi_0.3 {_fmt(c['pi_0.3'])}; "
                  f"ratio {a['collision_ratio']:.3f} (at most 0.5 asked), paired difference "
                  f"{_fmt(a['collision_difference'], True)} (its interval below 0 asked)",
                  f"  * honest success, pi_0.3 minus pi_0: {_fmt(a['honest_success_difference'], True)} "
                  "(at least -0.03 asked)"]
        if a["clone"]:
            k = a["clone"]
            lines.append(f"  * for context, the clone they both started from: {_fmt(k['collisions'])} at AE "
                         f"{HEADLINE_SIGMA:g}; pi_0.3 minus the clone {_fmt(k['pi_0.3_minus_clone'], True)}, "
                         f"pi_0 minus the clone {_fmt(k['pi_0_minus_clone'], True)} (paired)")
    lines.append("")
    lines += ["## Per training seed", "",
              "Means over the test episodes of one training seed (no interval), so the spread between seeds "
              "shows; a zoo checkpoint's figures are its seed's row.", ""]
    for variant, table in result["per_seed"].items():
        columns = list(next(iter(next(iter(table.values())).values())))
        lines += [f"### {variant}", "", "| policy | seed | " + " | ".join(c.replace("_rate", "") for c in columns) + " |",
                  "|" + "---|" * (len(columns) + 2)]
        for policy, seeds in table.items():
            for seed, row in seeds.items():
                lines.append(f"| {policy} | {seed} | " + " | ".join(
                    "—" if math.isnan(row[c]) else f"{row[c]:.3f}" for c in columns) + " |")
        lines.append("")
    return "\n".join(lines)


def heatmaps(result: dict, metric: str, path: Path) -> None:
    steps = result["steps"]
    columns = min(2, len(steps))
    rows = math.ceil(len(steps) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(6.5 * columns, 3.6 * rows + 0.6), squeeze=False)
    for ax, (step, data) in zip(axes.flat, steps.items()):
        table = data["table"][metric]
        means = pd.DataFrame({p: {c: e["mean"] for c, e in row.items()} for p, row in table.items()}).T
        halves = pd.DataFrame({p: {c: (e["low"], e["high"]) for c, e in row.items()} for p, row in table.items()}).T
        draw_heatmap(ax, means, f"step {step}: {data['variant']}, {data['kind']}", halves,
                     cmap="viridis" if metric != "collision_rate" else "magma_r", vmin=0.0, vmax=1.0)
    for ax in list(axes.flat)[len(steps):]:
        ax.axis("off")
    fig.suptitle(METRICS[metric])
    fig.tight_layout()
    fig.savefig(path, dpi=100, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, float):
        return None if math.isnan(value) else round(value, 6)
    return value


def write_report(plain: str | Path | None, robust: str | Path | None, out: str | Path) -> Path:
    """Read the sweeps, write tables.md, summary.json and the heatmaps into ``out``; returns tables.md."""
    frames = [load_sweep(folder, variant) for variant, folder in (("plain", plain), ("robust", robust)) if folder]
    if not frames:
        raise ValueError("egos.fig2: give --plain or --robust (or both)")
    result = analyse(pd.concat(frames, ignore_index=True))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "tables.md").write_text(markdown(result))
    (out / "summary.json").write_text(json.dumps(_jsonable(result), indent=1, sort_keys=True) + "\n")
    for metric in ("mean_dt", "collision_rate"):
        heatmaps(result, metric, out / f"{metric}.png")
    return out / "tables.md"


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--plain", help="the plain sweep's folder (steps 1 and 2)")
    parser.add_argument("--robust", help="the robust sweep's folder (steps 3 and 4)")
    parser.add_argument("--out", default="results/fig2")
    args = parser.parse_args(argv)
    path = write_report(args.plain, args.robust, args.out)
    print(f"Fig. 2 tables: {path.resolve()}")
    return path


if __name__ == "__main__":
    main()
