"""A league run's report, from its records alone: ``python -m league report RUN_DIR``.

Writes ``RUN_DIR/report/report.md`` and its figures (``payoff.png``,
``attack_success_by_generation.png``), rebuilt from the run's store and drive records
(``league.results.load_run``), so running it again on the same run gives the same report:

* per generation g, the newest attacker's (``attacker@g``) attack success against the newest
  ego (``ego@g``) and against the generation-0 ego, with 95 % intervals clustered by episode;
* each ego snapshot against each scripted attacker-side member (the adversary kinds at the
  league's ``scripted_sigma``), with the paired difference to ego@g0 on the shared seeds;
* the payoff table and the attack success over generations as figures;
* where each phase was computed (host, commit) and the Ray actor restarts during it;
* when the run has been assessed (``league assess``), the assessment on the reporting split:
  every ego's and control's exploitability, scripted-kind collisions and honest traffic, paired.

These are the league's own evaluation matches, on the ``eval_split`` seeds (tune by default:
they steer matchmaking), and the report says so; figures to report come from test seeds
(``league pit``, ``league exploit``).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from arena.records import interval_text  # noqa: E402
from arena.stats import paired_difference, rate_interval  # noqa: E402
from league import plots  # noqa: E402
from league.assess import assessment_lines, load_assessment  # noqa: E402
from league.results import figure_saver, load_run  # noqa: E402


def _rate(records, ego: str, attacker: str) -> str:
    mine = records[(records.policy == ego) & (records.attacker == attacker)]
    if mine.empty:
        return "not played"
    rate, low, high = rate_interval(mine.attack_success.tolist(), mine.seed.tolist())
    return f"{interval_text(rate, low, high)} ({len(mine)})"


def _paired(records, ego: str, base: str, attacker: str) -> str:
    key = ["seed", "agent"]
    a = records[(records.policy == ego) & (records.attacker == attacker)].drop_duplicates(key).set_index(key)
    b = records[(records.policy == base) & (records.attacker == attacker)].drop_duplicates(key).set_index(key)
    shared = a.index.intersection(b.index)
    if ego == base or not len(shared):
        return "–"
    d = paired_difference(a.loc[shared].attack_success.tolist(), b.loc[shared].attack_success.tolist(),
                          [s for s, _ in shared])
    return interval_text(d["difference"], d["low"], d["high"])


def _provenance_lines(phases) -> list[str]:
    """Where the phases were computed and the Ray actor restarts during them: the same config gives
    other weights after a restart during training or on another host (``league.run``)."""
    lines = ["## Where it was computed", ""]
    known = phases[phases.host.notna()] if len(phases) else phases
    if not len(known):
        return lines + ["Not recorded: the store was written before phases recorded their provenance.", ""]
    for (host, revision), group in known.groupby(["host", "git_revision"], sort=False):
        lines.append(f"* phases {', '.join(str(p) for p in group.phase)}: {host}, commit {str(revision)[:12]}")
    restarts = known[known.actor_restarts > 0]
    lines.append("* Ray actor restarts: " + (", ".join(f"{r.actor_restarts} in phase {r.phase}"
                                                       for r in restarts.itertuples()) or "none"))
    if len(known) < len(phases):
        lines.append(f"* {len(phases) - len(known)} phase(s) committed before provenance was recorded")
    return lines + [""]


def write_report(run_dir: str | Path) -> Path:
    """Write the report of the league run in ``run_dir``; returns ``report.md``'s path."""
    run = load_run(run_dir)
    if run.records.empty:  # e.g. a results folder committed with its store and report, not its records
        raise ValueError(f"{run_dir}: no drive records under records/; the report is made from them, so it "
                         "is left as it is")
    out = Path(run_dir) / "report"
    save = figure_saver(out)
    records = run.records
    snaps = run.players[run.players.kind == "snapshot"]
    egos = snaps[snaps.role == "ego"].sort_values("generation").name.tolist()
    attackers = snaps[snaps.role == "attacker"].sort_values("generation").name.tolist()
    fixed_attackers = run.players[(run.players.role == "attacker") & (run.players.kind == "fixed")].name.tolist()
    split, sigma = run.config.get("eval_split", "tune"), run.config["scripted_sigma"]
    lines = [f"# League report: {Path(run_dir).name}", "",
             f"From the run's records alone (`python -m league report {run_dir}`). Every match here is one of "
             f"the league's own evaluation matches: {run.config['eval_episodes']} episodes on the **{split}** "
             "split (they steer matchmaking), so these figures describe the run; report figures from test "
             "seeds (`league pit`, `league exploit`). Attack success: share of ego drives in which the ego "
             "collided with the attacker (or a scripted adversary); 95 % intervals clustered by episode, "
             "drives in brackets.", "",
             "## The newest attacker per generation", "",
             "| generation | newest attacker | against the newest ego | against ego@g0 |", "|---|---|---|---|"]
    for attacker in attackers:
        g = attacker.split("@g")[1]
        newest_ego = f"ego@g{g}"
        lines.append(f"| {g} | {attacker} | {_rate(records, newest_ego, attacker)} | "
                     f"{_rate(records, egos[0], attacker) if egos else 'not played'} |")
    lines += ["", f"## Ego snapshots against the scripted adversaries (sigma {sigma:g})", "",
              "| ego | " + " | ".join(fixed_attackers) + " | " + " | ".join(f"minus ego@g0, {a}" for a in fixed_attackers)
              + " |", "|---" * (1 + 2 * len(fixed_attackers)) + "|"]
    for ego in egos:
        cells = [_rate(records, ego, a) for a in fixed_attackers]
        cells += [_paired(records, ego, egos[0], a) for a in fixed_attackers]
        lines.append(f"| {ego} | " + " | ".join(cells) + " |")
    fig, ax = plt.subplots(figsize=(7, 4))
    plots.payoff_heatmap(ax, run.payoff())
    save(fig, "payoff")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    plots.attack_success_over_generations(ax, run.attack_success_by_generation())
    save(fig, "attack_success_by_generation")
    plt.close(fig)
    lines += ["", "## Figures", "", "![payoff](payoff.png)", "",
              "![attack success by generation](attack_success_by_generation.png)", ""]
    lines += _provenance_lines(run.phases)
    assessment = load_assessment(run_dir)
    lines += ["## Assessment on the reporting split (`league assess`)", ""]
    if assessment is None:
        lines += ["Not assessed yet: `python -m league assess RUN_DIR --control-honest DIR --control-scripted DIR` "
                  "measures the egos and the controls (`league control`) on test seeds, with their exploitability "
                  "and honest traffic.", ""]
    else:
        lines += assessment_lines(assessment) + [""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
