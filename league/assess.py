"""A league run assessed on test seeds, beside its controls: did the attackers learn, did the egos resist?

    python -m league assess RUN_DIR --control-honest DIR --control-scripted DIR
                            [--config configs/exploit.json] [--workers 2]

The league's own matches steer matchmaking on tune seeds; this command measures what a run
claims, on the seeds of the exploit config's ``split`` (test by default), every ego on the same
seeds so that every comparison pairs drive by drive. The egos assessed:

* ``start``: the league's generation-0 start (``ego_learner.init``, e.g. the warm start's clone),
  when it has one;
* every ego snapshot ``ego@g<g>`` (``RUN_DIR/checkpoints``), the last one the final league ego;
* ``control_honest`` and ``control_scripted``: the same start fine-tuned for the same ego steps
  in honest traffic and against the scripted adversaries only (``league control``).

For each of them

1. its exploitability (ego@g0, the final ego and the controls, the ones issue 19 compares; every
   snapshot with ``every_snapshot``, ``--every-snapshot``): fresh
   best-response attackers trained against it alone with the same budget for every ego
   (``league.exploit``: the config's ``attacker_steps``, and with ``best_responses`` > 1 the mean
   of that many, the comparisons between egos then pooled too, ``league.exploit.pooled_difference``),
   on the same seeds as one scripted active-evident adversary and the interceptor
   (``RUN_DIR/assessment/exploit-<ego>``);
2. each scripted adversary kind of the league at its ``scripted_sigma``;
3. honest traffic (``scripted:none``).

And every learned attacker snapshot of the league (``attacker@g<g>``) against ego@g0.

Every drive goes to ``RUN_DIR/assessment/records`` (column ``policy``: the assessed ego's name,
``attacker``: the opponent's; ``arena.records.read_records``), and the figures, computed from
those records alone (:func:`summarize`), to ``RUN_DIR/assessment/assessment.json``, which
``league report`` shows. Killed, it resumes: an exploit run with its ``exploit.json`` and a
match with its records part are not redone; resuming with another exploit config (episodes,
split, budget, ...) or with an ego or attacker checkpoint whose weights differ from the one the
records were made with is refused, so two assessments' records never mix.

A probe that changes only the later generations of a league (its attacker phases, its
matchmaking) leaves ego@g0 and the controls as they were, and measuring them again costs most of
an assessment. ``reuse`` (``--reuse OTHER_RUN/assessment``) takes those measurements from an
earlier assessment instead: every ego whose checkpoint has the same weights hash there (from that
assessment's ``config.json``, or for older ones the checkpoints it names or its run's own
snapshots) gets its match records and its best responses copied, every league attacker snapshot
with the same hash its match against ego@g0; the exploit config must be the same. The same seeds
and checkpoints give the same drives bit for bit (``tests/test_determinism.py``), so a reused
record is the record the match would make. ``config.json`` says what was reused and from where.
"""
from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

from tqdm import tqdm

from arena.config import AttackerConfig, ConfigError, config_from_dict
from arena.records import read_records, write_records
from arena.splits import split_seeds
from arena.stats import paired_difference, rate_interval
from egos.checkpoint import read_meta
from league.exploit import (ExploitConfig, best_response_names, exploitability, pooled_difference, pooled_success,
                            require_same_exploit_config)
from league.matches import LEAGUE_COLUMNS, match_base_env, part_name
from league.players import HONEST
from league.rollouts import play_jobs

ONE_ADVERSARY = "scripted:active_evident"  # the exploit runs' one-adversary baseline, as league exploit names it
CONTROL_HONEST, CONTROL_SCRIPTED = "control_honest", "control_scripted"


def _part(ego: str, opponent: str) -> str:
    return part_name(ego, "vs", opponent)


def assessed_egos(run_dir: Path, config: dict, controls: dict[str, str | Path]) -> dict[str, Path]:
    """Name -> checkpoint folder of every ego assessed (see the module docstring); ``config`` is
    the league run's resolved config."""
    egos: dict[str, Path] = {}
    init = config["ego_learner"].get("init")
    if init:
        egos["start"] = Path(init).resolve()
    for generation in range(config["generations"]):
        egos[f"ego@g{generation}"] = (run_dir / "checkpoints" / f"ego@g{generation}").resolve()
    for name, path in controls.items():
        egos[name] = Path(path).resolve()
    for name, path in egos.items():
        read_meta(path)  # a clear error for a missing or broken checkpoint before anything runs
    return egos


def assess(run_dir: str | Path, controls: dict[str, str | Path], config: ExploitConfig, pool=None,
           reuse: str | Path | None = None, every_snapshot: bool = False) -> dict:
    """Run the assessment of the league in ``run_dir`` (see the module docstring); returns the
    summary. ``reuse``: an earlier assessment folder whose measurements of the same checkpoints
    are copied instead of made again (into a new assessment only; a resumed one keeps its own).
    ``every_snapshot``: the exploitability of every ego snapshot, not only ego@g0's and the
    final one's (a league's hardening need not be monotonic in generations, results/league.md L29)."""
    run_dir = Path(run_dir)
    league = json.loads((run_dir / "config.json").read_text())
    out = run_dir / "assessment"
    records = out / "records"
    egos = assessed_egos(run_dir, league, controls)
    require_same_attacker_body(league, config)
    attackers = sorted((run_dir / "checkpoints").glob("attacker@g*"), key=lambda p: int(p.name.split("@g")[1]))
    settings = json.loads(json.dumps({"egos": {k: str(v) for k, v in egos.items()},
                                      "weights": {k: read_meta(v)["weights_sha256"] for k, v in egos.items()},
                                      "attacker_weights": {p.name: read_meta(p)["weights_sha256"] for p in attackers},
                                      "exploit": dataclasses.asdict(config)}, default=list))
    if (out / "config.json").is_file():  # resuming: the records there must have been made the same way
        before = json.loads((out / "config.json").read_text())
        require_same_measurements(before, settings, out)
        settings["reused"] = before.get("reused")
    elif reuse is not None:  # a fresh folder only: a resumed one keeps what it has
        settings["reused"] = reuse_measurements(Path(reuse), out, settings)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(settings, indent=2))
    seeds = split_seeds(config.split, config.episodes, config.offset)
    sigma = league["scripted_sigma"]
    opponents = {f"scripted:{kind}": f"scripted:{kind}" for kind in league["scripted_attackers"]}
    opponents[HONEST] = HONEST
    jobs = []
    for name, path in egos.items():
        for opponent, spec in opponents.items():
            jobs.append((name, opponent, dict(ego_spec=str(path), attacker_spec=spec, seeds=seeds,
                                              base_env=match_base_env(str(path)), scripted_sigma=sigma,
                                              ego_name=name, attacker_name=opponent, run="assess")))
    for path in attackers:
        ego = egos["ego@g0"]
        jobs.append(("ego@g0", path.name, dict(ego_spec=str(ego), attacker_spec=str(path.resolve()), seeds=seeds,
                                              base_env=dataclasses.replace(match_base_env(str(ego)),
                                                                           attackers=config.attackers),
                                              scripted_sigma=sigma, ego_name="ego@g0", attacker_name=path.name,
                                              run="assess")))
    todo = [(e, o, job) for e, o, job in jobs if not (records / f"part-{_part(e, o)}.parquet").is_file()]
    with tqdm(total=len(todo), desc="assess: matches", unit="match") as bar:
        for ego in dict.fromkeys(e for e, _, _ in todo):  # one batch per ego: a kill loses at most one batch
            batch = [(e, o, job) for e, o, job in todo if e == ego]
            results = play_jobs([job for *_, job in batch], pool, progress=bar)
            for (_, opponent, _), rows in zip(batch, results):
                write_records(rows, records, part=_part(ego, opponent), extra_columns=LEAGUE_COLUMNS)
    final = f"ego@g{league['generations'] - 1}"
    for name, path in egos.items():
        if name == "start" or (name.startswith("ego@g") and name not in ("ego@g0", final) and not every_snapshot):
            continue  # the start and the snapshots in between: scripted kinds and honest traffic only
        folder = out / f"exploit-{name.replace('@', '_')}"
        if not (folder / "exploit.json").is_file():
            exploitability(str(path), config, folder, pool=pool)
        rows = read_records(folder / "records").to_dict("records")
        for opponent in sorted({r["attacker"] for r in rows}):
            mine = [{**r, "policy": name, "attacker": f"exploit-{opponent}"} for r in rows if r["attacker"] == opponent]
            write_records(mine, records, part=_part(name, f"exploit-{opponent}"), extra_columns=LEAGUE_COLUMNS)
    inputs = dict(egos=list(egos), final=final, attackers=[p.name for p in attackers],
                  sigma=sigma, split=config.split, seeds=[int(s) for s in seeds], attacker_steps=config.attacker_steps)
    (out / "summarize.json").write_text(json.dumps(inputs, indent=2))
    return load_assessment(run_dir)


def require_same_measurements(before: dict, now: dict, folder: Path,
                              remedy: str = "assess again with the same config or move it away") -> None:
    """A ValueError (ending in ``remedy``) unless the records of the assessment whose
    ``config.json`` is ``before`` were made as ``now`` would make them: the same exploit config
    (``runtime`` aside; a field added since had its default) and, where both name a checkpoint,
    the same weights."""
    require_same_exploit_config(before["exploit"], config_from_dict(ExploitConfig, now["exploit"]), folder, remedy)
    for kind in ("weights", "attacker_weights"):
        for name, digest in now[kind].items():
            if before.get(kind, {}).get(name, digest) != digest:
                raise ValueError(f"{name}: {folder} measured a checkpoint with other weights "
                                 f"({before[kind][name][:12]}..., now {digest[:12]}...); move it away to assess this one")


def _known_weights(source: Path, settings: dict, kind: str) -> dict[str, str]:
    """Name -> weights hash of what the assessment in ``source`` measured: its ``config.json``'s
    record, else (assessments made before it kept one) the checkpoints it names, else its run's
    own snapshots (``source/../checkpoints``); a checkpoint found nowhere is left out."""
    known = dict(settings.get(kind, {}))
    named = settings.get("egos", {}) if kind == "weights" else {}
    snapshots = sorted((source.parent / "checkpoints").glob("*@g*"))
    for name, folder in [*named.items(), *((p.name, p) for p in snapshots)]:
        if name not in known and (Path(folder) / "meta.json").is_file():
            known[name] = read_meta(folder)["weights_sha256"]
    return known


def reuse_measurements(source: Path, out: Path, settings: dict) -> dict:
    """Copy into the new assessment folder ``out`` every measurement of ``source`` (an earlier
    assessment folder) that this one would make again: the match records and best responses of
    each ego with the same weights hash, and ego@g0's matches against each league attacker snapshot
    with the same hash when ego@g0 is the same too. Returns what was reused, for ``config.json``."""
    if not (source / "config.json").is_file():
        raise ValueError(f"--reuse: {source} is not an assessment folder (no config.json)")
    before = json.loads((source / "config.json").read_text())
    try:  # only the exploit config: which checkpoints are the same is sorted out below
        require_same_measurements({**before, "weights": {}, "attacker_weights": {}}, settings, source,
                                  remedy="reuse an assessment made with this config")
    except ValueError as error:
        raise ValueError(f"--reuse: {error}") from None
    ego_weights = _known_weights(source, before, "weights")
    egos = [n for n, d in settings["weights"].items() if ego_weights.get(n) == d]
    attacker_weights = _known_weights(source, before, "attacker_weights") if "ego@g0" in egos else {}
    attackers = [n for n, d in settings["attacker_weights"].items() if attacker_weights.get(n) == d]
    (out / "records").mkdir(parents=True, exist_ok=True)
    prefixes = tuple(part_name(e, "vs") + "-" for e in egos)  # every part of a reused ego ...
    attacker_matches = part_name("ego@g0", "vs", "attacker@g")  # ... but its matches against attacker snapshots,
    reused_attacker_matches = {f"{_part('ego@g0', a)}.parquet" for a in attackers}  # reused per attacker
    for part in sorted((source / "records").glob("part-*.parquet")):
        name = part.name[len("part-"):]
        if (name.startswith(prefixes) and not name.startswith(attacker_matches)) or name in reused_attacker_matches:
            shutil.copy2(part, out / "records" / part.name)
    for name in egos:
        folder = source / f"exploit-{name.replace('@', '_')}"
        if (folder / "exploit.json").is_file():
            shutil.copytree(folder, out / folder.name)
    return {"from": str(source.resolve()), "egos": egos, "attackers": attackers}


def require_same_attacker_body(league: dict, config: ExploitConfig) -> None:
    """A ConfigError unless the best responses and the replayed league attackers get the body the
    league's attackers trained in: ``config.attackers`` equal to the league's ``env.attackers``
    (the count aside), as an attacker checkpoint acts in its own action space."""
    trained = config_from_dict(AttackerConfig, {**league["env"].get("attackers", {}), "count": 0})
    for field in dataclasses.fields(AttackerConfig):
        if field.name != "count" and getattr(trained, field.name) != getattr(config.attackers, field.name):
            raise ConfigError(f"attackers.{field.name}: the league's attackers trained with "
                              f"{getattr(trained, field.name)!r}, the assessment's config says "
                              f"{getattr(config.attackers, field.name)!r}; give it the league's attacker body")


def recompute_assessment(run_dir: str | Path) -> dict | None:
    """The assessment's figures, recomputed from ``RUN_DIR/assessment``'s records and its
    ``summarize.json``, writing nothing; None for a run that has not been assessed."""
    out = Path(run_dir) / "assessment"
    if not (out / "summarize.json").is_file():
        return None
    return summarize(read_records(out / "records"), **json.loads((out / "summarize.json").read_text()))


def load_assessment(run_dir: str | Path) -> dict | None:
    """:func:`recompute_assessment`, also written to ``RUN_DIR/assessment/assessment.json``."""
    summary = recompute_assessment(run_dir)
    if summary is not None:
        (Path(run_dir) / "assessment" / "assessment.json").write_text(json.dumps(summary, indent=2))
    return summary


def _rows(records, ego: str, attacker: str):
    mine = records[(records.policy == ego) & (records.attacker == attacker)].drop_duplicates(["seed", "agent"])
    return mine.sort_values(["seed", "agent"])


def _values(rows, outcome: str | None) -> list[bool]:
    """Per drive: attack success, or whether it ended in ``outcome``."""
    return (rows.outcome == outcome).tolist() if outcome else rows.attack_success.astype(bool).tolist()


def _rate(records, ego: str, attacker: str, outcome: str | None = None) -> dict | None:
    rows = _rows(records, ego, attacker)
    if rows.empty:
        return None
    rate, low, high = rate_interval(_values(rows, outcome), rows.seed.tolist())
    return {"rate": rate, "low": low, "high": high, "drives": len(rows)}


def _paired(records, a: tuple[str, str], b: tuple[str, str], outcome: str | None = None) -> dict | None:
    """Paired difference A - B of attack success (or of ``outcome``) over the drives both made."""
    rows_a, rows_b = _rows(records, *a).set_index(["seed", "agent"]), _rows(records, *b).set_index(["seed", "agent"])
    shared = rows_a.index.intersection(rows_b.index)
    if not len(shared):
        return None
    return paired_difference(_values(rows_a.loc[shared], outcome), _values(rows_b.loc[shared], outcome),
                             [s for s, _ in shared])


def _best_responses(records, ego: str) -> list[str]:
    """The records names of ``ego``'s best responses: ``exploit-best_response``, or
    ``exploit-best_response@s<seed>`` for each of a pooled measurement."""
    return best_response_names(set(records.attacker[records.policy == ego]), prefix="exploit-")


def _exploitability(records, ego: str) -> dict | None:
    """``ego``'s exploitability: its best response's rate, or the mean of several (with the
    crossed bootstrap's interval, ``league.exploit.pooled_success``, and each one's rate)."""
    names = _best_responses(records, ego)
    if len(names) <= 1:
        return _rate(records, ego, names[0]) if names else None
    figure = pooled_success(records[records.policy == ego], names)
    return {"rate": figure["attack_success"], "low": figure["low"], "high": figure["high"],
            "drives": figure["drives"], "best_responses": figure["best_responses"]}


def _paired_attackers(records, a: tuple[str, list[str]], b: tuple[str, list[str]]) -> dict | None:
    """Attack success of ego A's attackers minus ego B's, each side ``(ego, [attackers])``
    (``league.exploit.pooled_difference``: drive by drive for one attacker a side, else pooled)."""
    (ego_a, names_a), (ego_b, names_b) = a, b
    if not names_a or not names_b:
        return None
    return pooled_difference(records[records.policy == ego_a], names_a, records[records.policy == ego_b], names_b)


def summarize(records, *, egos: list[str], final: str, attackers: list[str], sigma: float, split: str,
              seeds: list[int], attacker_steps: int) -> dict:
    """The assessment's figures and issue 19's acceptance checks, from the assessment's records."""
    kinds = sorted(a for a in set(records.attacker) if a.startswith("scripted:") and a != HONEST)
    per_ego = {}
    for ego in egos:
        per_ego[ego] = {"exploitability": _exploitability(records, ego),
                        "one_active_evident": _rate(records, ego, f"exploit-{ONE_ADVERSARY}"),
                        "interceptor": _rate(records, ego, "exploit-scripted:interceptor"),
                        "honest_success": _rate(records, ego, HONEST, outcome="success"),
                        "honest_collision": _rate(records, ego, HONEST, outcome="collision"),
                        **{f"collision_vs_{k.split(':')[1]}": _rate(records, ego, k, outcome="collision") for k in kinds}}
    learned = {a: _rate(records, "ego@g0", a) for a in attackers}
    learned["best_response"] = per_ego["ego@g0"]["exploitability"]
    strongest = max((a for a in learned if learned[a] is not None), key=lambda a: learned[a]["rate"])
    g0_best_responses = _best_responses(records, "ego@g0")
    strongest_attackers = g0_best_responses if strongest == "best_response" else [strongest]
    summary = {"split": split, "seeds": [seeds[0], seeds[-1]], "episodes": len(seeds), "scripted_sigma": sigma,
               "best_response_steps": attacker_steps, "egos": per_ego, "learned_attackers_vs_ego@g0": learned,
               "strongest_learned_attacker": strongest, "paired": {}, "checks": {}}
    if len(g0_best_responses) > 1:  # a pooled measurement (old single-run summaries unchanged)
        summary["best_responses"] = len(g0_best_responses)
    paired = summary["paired"]
    paired["strongest_minus_one_active_evident"] = _paired_attackers(records, ("ego@g0", strongest_attackers),
                                                                     ("ego@g0", [f"exploit-{ONE_ADVERSARY}"]))
    checks = summary["checks"]
    s, one = learned[strongest], per_ego["ego@g0"]["one_active_evident"]
    d = paired["strongest_minus_one_active_evident"]
    checks["attackers_learn"] = bool(s and one and d and s["rate"] >= 0.10 and d["low"] > 0)
    control = per_ego.get(CONTROL_HONEST)
    if control is None:
        return summary
    for base in (CONTROL_HONEST, CONTROL_SCRIPTED, "ego@g0"):
        if base not in per_ego:
            continue
        paired[f"final_minus_{base}"] = {
            "exploitability": _paired_attackers(records, (final, _best_responses(records, final)),
                                                (base, _best_responses(records, base))),
            "honest_success": _paired(records, (final, HONEST), (base, HONEST), outcome="success"),
            "honest_collision": _paired(records, (final, HONEST), (base, HONEST), outcome="collision"),
            **{f"collision_vs_{k.split(':')[1]}": _paired(records, (final, k), (base, k), outcome="collision")
               for k in kinds}}
    mine = per_ego[final]
    active = "collision_vs_active_evident"
    checks["exploitability_at_most_half_of_control_honest"] = bool(
        mine["exploitability"]["rate"] <= 0.5 * control["exploitability"]["rate"])
    if active in mine:
        checks["active_evident_collisions_at_most_half_of_control_honest"] = bool(
            mine[active]["rate"] <= 0.5 * control[active]["rate"])
        if CONTROL_SCRIPTED in per_ego:
            checks["active_evident_collisions_no_worse_than_control_scripted"] = bool(
                mine[active]["rate"] <= per_ego[CONTROL_SCRIPTED][active]["rate"])
    honest = paired[f"final_minus_{CONTROL_HONEST}"]
    checks["honest_success_at_least_control_honest_minus_0.03"] = bool(honest["honest_success"]["difference"] >= -0.03)
    checks["honest_collisions_no_more_than_control_honest"] = bool(honest["honest_collision"]["difference"] <= 0.0)
    return summary


def _cell(figure: dict | None) -> str:
    return "–" if figure is None else f"{figure['rate']:.3f} [{figure['low']:.3f}, {figure['high']:.3f}]"


def _diff(figure: dict | None) -> str:
    return "–" if figure is None else f"{figure['difference']:+.3f} [{figure['low']:+.3f}, {figure['high']:+.3f}]"


def _exploitability_words(summary: dict) -> str:
    pooled = summary.get("best_responses", 1)
    if pooled == 1:
        return "a best response"
    return (f"the mean attack success of {pooled} best responses (training seeds apart; the interval, a crossed "
            f"bootstrap, carries their spread as well as the episodes'), each")


def assessment_lines(summary: dict) -> list[str]:
    """The assessment as Markdown tables (what ``league assess`` prints and ``league report`` shows)."""
    egos = summary["egos"]
    columns = list(next(iter(egos.values()))) if egos else []
    lines = [f"{summary['episodes']} episodes per cell on the **{summary['split']}** split (seeds "
             f"{summary['seeds'][0]}-{summary['seeds'][1]}), every ego on the same seeds; rates of ego drives with "
             f"95 % intervals clustered by episode. Exploitability: {_exploitability_words(summary)} trained for "
             f"{summary['best_response_steps']:,} agent steps against that ego alone; scripted kinds at sigma "
             f"{summary['scripted_sigma']:g}; one_active_evident: exactly one scripted adversary.", "",
             "| ego | " + " | ".join(columns) + " |", "|---" * (1 + len(columns)) + "|"]
    lines += [f"| {ego} | " + " | ".join(_cell(figures[c]) for c in columns) + " |" for ego, figures in egos.items()]
    pooled = {ego: f["exploitability"]["best_responses"] for ego, f in egos.items()
              if f.get("exploitability") and "best_responses" in f["exploitability"]}
    if pooled:
        lines += ["", "Each best response alone (their mean is the exploitability above):", ""]
        lines += [f"- {ego}: " + ", ".join(f"{name.removeprefix('exploit-')} {rate:.4f}" for name, rate in runs.items())
                  for ego, runs in pooled.items()]
    lines += ["", "Learned attackers against ego@g0 (attack success):", "",
              "| attacker | attack success |", "|---|---|"]
    lines += [f"| {a} | {_cell(f)} |" for a, f in summary["learned_attackers_vs_ego@g0"].items()]
    lines += ["", "Paired differences (drive by drive on the shared seeds):", "",
              f"- strongest learned attacker ({summary['strongest_learned_attacker']}, picked on these seeds) minus "
              f"one scripted active-evident adversary, against ego@g0: "
              f"{_diff(summary['paired']['strongest_minus_one_active_evident'])}"]
    for name, figures in summary["paired"].items():
        if name.startswith("final_minus_"):
            lines.append(f"- final league ego minus {name[len('final_minus_'):]}: "
                         + "; ".join(f"{k} {_diff(v)}" for k, v in figures.items()))
    lines += ["", "Issue 19's acceptance checks, from these figures:", ""]
    lines += [f"- {name}: {'holds' if ok else 'fails'}" for name, ok in summary["checks"].items()]
    return lines


def summary_text(summary: dict) -> str:
    return "\n".join(assessment_lines(summary))
