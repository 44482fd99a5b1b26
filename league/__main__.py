"""The league's commands.

    python -m league train --config configs/league_small.json [--out runs] [--workers 2] [--ray-address ADDR]
    python -m league train --resume RUN_DIR [--generations G]
    python -m league pit --ego CKPT|scripted:NAME --attacker CKPT|scripted:NAME --episodes N [--sigma S]
                         [--split test|tune] [--offset 0] [--results runs/pit/records]
    python -m league exploit --ego CKPT|scripted:NAME [--config configs/exploit.json] [--steps N] [--episodes N] [--best-responses K]
                             [--seed S] [--run-dir DIR] [--workers 2]
    python -m league control --config configs/league_medium.json --traffic honest|scripted [--seed S]
                             [--run-dir DIR] [--workers 2]
    python -m league assess RUN_DIR --control-honest DIR --control-scripted DIR [--config configs/exploit.json]
                            [--reuse OTHER_RUN/assessment] [--every-snapshot] [--workers 2]
    python -m league clone-rule [--config configs/attacker_warm_start.json] [--seed S] [--out runs | --run-dir DIR]
    python -m league status RUN_DIR
    python -m league report RUN_DIR

``train`` runs a league (``league.run``) in a new run directory, or continues one after a kill
from its last committed phase. ``pit`` drives one ego against one attacker and prints attack
success, collision, near-miss and success rates and mean DT with 95 % intervals (clustered by
episode, ``arena.stats``) on the seeds of one split (default test, ``arena.splits``), appending
the drives to a results store. ``exploit`` trains a fresh attacker against one frozen ego and
reports its attack success beside the scripted baselines', paired (``league.exploit``).
``control`` fine-tunes a league config's ego start for the league's ego steps in honest traffic or
against the scripted adversaries only, the yardsticks of a league's gain (``league.control``);
``assess`` measures a run's egos and controls on test seeds: exploitability, the scripted kinds,
honest traffic, paired (``league.assess``).
``clone-rule`` clones the interceptor rule into the learned attacker's body, a warm start for a
best response or a league's attackers (``attacker_learner.init``, ``league.rule_clone``).
``status`` prints a run's players, ratings and payoff table; ``report`` writes
``RUN_DIR/report/report.md`` and its figures from the run's records (``league.report``).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from arena.config import ConfigError, config_from_dict, read_config_file
from arena.records import interval_text, write_records
from arena.splits import EVALUATION_SPLITS, split_seeds
from arena.stats import mean_interval, rate_interval
from egos.checkpoint import CheckpointError
from league.config import LeagueConfig
from league.matches import LEAGUE_COLUMNS, check_spec, drives_attacker_agent, match_base_env, play_match
from league.players import scripted_name
from league.store import LeagueStore, StoreError
from league.status import status_text


def _with_runtime(data: dict, args) -> dict:
    """The config data with the command line's runtime flags (how it runs, not what it computes)."""
    flags = {"workers": args.workers, "ray_address": args.ray_address}
    runtime = {**data.get("runtime", {}), **{k: v for k, v in flags.items() if v is not None}}
    return {**data, "runtime": runtime} if runtime else data


def _config_data(args) -> dict:
    """The config file's data with the command line's --seed and runtime flags."""
    data = _with_runtime(read_config_file(args.config), args)
    return data if args.seed is None else {**data, "seed": args.seed}


def _train(args) -> Path:
    if args.resume and args.seed is not None:
        raise ValueError("--seed: a resumed run keeps the seed it started with")
    if args.generations is not None and not args.resume:
        raise ValueError("--generations: extends a run given with --resume; a new run takes generations from its config")
    if args.resume:
        run_dir = Path(args.resume)
        store = LeagueStore(run_dir)  # refuses a directory that is not a run
        if args.generations is not None:
            store.extend_generations(args.generations)
        stored = store.config()
        store.close()
        config = config_from_dict(LeagueConfig, _with_runtime(stored, args))
    else:
        config = config_from_dict(LeagueConfig, _config_data(args))
        run_dir = Path(args.out) / f"league-{time.strftime('%Y%m%d-%H%M%S')}"
    from league.rollouts import open_pool
    from league.run import League

    with open_pool(config) as pool:
        league = League(run_dir, config, pool=pool)
        try:
            league.run()
        finally:
            league.close()
    print()
    print(status_text(run_dir))
    print(f"\nLeague run: {run_dir.resolve()}")
    print(f"  drive records: {(run_dir / 'records').resolve()}  (arena.records.read_records)")
    print(f"  store:         {(run_dir / 'league.sqlite').resolve()}  (python -m league status {run_dir})")
    from league.report import write_report

    print(f"  report:        {write_report(run_dir).resolve()}  (python -m league report {run_dir})")
    return run_dir


def _pit(args) -> Path:
    if args.episodes < 1:
        raise ValueError("--episodes: must be at least 1")
    check_spec(args.ego, "ego")
    check_spec(args.attacker, "attacker")
    if drives_attacker_agent(args.attacker) and args.sigma is not None:
        raise ValueError("--sigma: sets the adversary share of a scripted adversary kind; a learned attacker "
                         "(or the interceptor) is one agent")
    sigma = 0.3 if args.sigma is None else args.sigma
    if not 0.0 <= sigma <= 1.0:
        raise ValueError(f"--sigma: the adversary share |M|/|N| must be in [0, 1], got {sigma}")
    base = match_base_env(args.ego, args.attacker)
    seeds = split_seeds(args.split, args.episodes, args.offset)
    rows = play_match(args.ego, args.attacker, seeds, base_env=base, scripted_sigma=sigma,
                      run=f"pit-{time.strftime('%Y%m%d-%H%M%S')}")
    part = write_records(rows, args.results, extra_columns=LEAGUE_COLUMNS)
    scripted_kind = not drives_attacker_agent(args.attacker) and scripted_name(args.attacker) != "none"
    print(f"{args.ego} against {args.attacker}" + (f" at sigma {sigma:g}" if scripted_kind else "")
          + f": {args.episodes} episodes ({args.split} split, seeds {seeds[0]}-{seeds[-1]}), {len(rows)} drives "
            "(95 % intervals clustered by episode)")
    episodes = [r["seed"] for r in rows]
    for label, values in (("attack success", [r["attack_success"] for r in rows]),
                          ("collision", [r["outcome"] == "collision" for r in rows]),
                          ("near miss", [r["outcome"] == "near_miss" for r in rows]),
                          ("success", [r["outcome"] == "success" for r in rows])):
        print(f"  {label:<15} {interval_text(*rate_interval(values, episodes))}")
    print(f"  {'mean DT':<15} {interval_text(*mean_interval([r['dt'] for r in rows], episodes))}")
    print(f"records appended to {Path(args.results).resolve()} ({part.name})")
    return part


def _exploit(args) -> dict:
    from league.exploit import exploitability, load_exploit_config, summary_text
    from league.rollouts import open_pool

    config = load_exploit_config(args.config, {"attacker_steps": args.steps, "episodes": args.episodes,
                                               "seed": args.seed, "best_responses": args.best_responses,
                                               "split": args.split, "runtime.workers": args.workers})
    run_dir = Path(args.run_dir) if args.run_dir else Path(args.out) / f"exploit-{time.strftime('%Y%m%d-%H%M%S')}"
    with open_pool(config) as pool:
        summary = exploitability(args.ego, config, run_dir, pool=pool)
    print(summary_text(summary))
    print(f"run folder: {run_dir.resolve()}  (exploit.json, records/, the attacker checkpoint"
          f"{'s attacker@s<seed>/' if config.best_responses > 1 else ' attacker/'})")
    return summary


def _control(args) -> Path:
    from league.control import run_control
    from league.rollouts import open_pool

    config = config_from_dict(LeagueConfig, _config_data(args))
    run_dir = Path(args.run_dir) if args.run_dir else Path(args.out) / f"control-{args.traffic}-{time.strftime('%Y%m%d-%H%M%S')}"
    with open_pool(config) as pool:
        final = run_control(config, args.traffic, run_dir, pool=pool)
    print(f"control ({args.traffic}): {config.generations} x {config.ego_steps} ego steps; checkpoint {final.resolve()}")
    return final


def _assess(args) -> dict:
    from league.assess import CONTROL_HONEST, CONTROL_SCRIPTED, assess, summary_text
    from league.exploit import load_exploit_config
    from league.rollouts import open_pool

    config = load_exploit_config(args.config, {"runtime.workers": args.workers})
    controls = {name: path for name, path in ((CONTROL_HONEST, args.control_honest),
                                              (CONTROL_SCRIPTED, args.control_scripted)) if path}
    for name, path in controls.items():
        check_spec(path, "ego")
    with open_pool(config) as pool:
        summary = assess(args.run_dir, controls, config, pool=pool, reuse=args.reuse, every_snapshot=args.every_snapshot)
    print(summary_text(summary))
    print(f"assessment: {(Path(args.run_dir) / 'assessment').resolve()}  (assessment.json, records/)")
    return summary


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m league", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    train = commands.add_parser("train", help="run a league, or resume one")
    source = train.add_mutually_exclusive_group(required=True)
    source.add_argument("--config", help="JSON file of LeagueConfig fields (configs/league_small.json)")
    source.add_argument("--resume", metavar="RUN_DIR", help="continue a run from its last committed phase")
    train.add_argument("--generations", type=int, help="with --resume: carry the run on to this many generations "
                                                       "(its phases so far are the longer run's first ones)")
    train.add_argument("--out", default="runs")
    train.add_argument("--seed", type=int, help="the league's seed instead of the config's")
    train.add_argument("--workers", type=int, help="Ray actors (0: everything in this process)")
    train.add_argument("--ray-address", help="join this Ray cluster instead of starting a local one")
    control = commands.add_parser("control", help="fine-tune a league config's ego start without learned attackers")
    control.add_argument("--config", required=True, help="the league's JSON config (configs/league_medium.json)")
    control.add_argument("--traffic", required=True, choices=("honest", "scripted"),
                         help="honest traffic only, or the league's scripted adversaries only")
    control.add_argument("--seed", type=int, help="the league's seed instead of the config's")
    control.add_argument("--out", default="runs", help="parent of a new control-<traffic>-<time> folder")
    control.add_argument("--run-dir", help="this folder instead (resumes a killed run)")
    control.add_argument("--workers", type=int, help="Ray actors (0: everything in this process)")
    control.add_argument("--ray-address", help="join this Ray cluster instead of starting a local one")
    pit = commands.add_parser("pit", help="drive one ego against one attacker")
    pit.add_argument("--ego", required=True, help="checkpoint folder or scripted:NAME (cam_trusting, keep_speed, ...)")
    pit.add_argument("--attacker", required=True,
                     help="checkpoint folder or scripted:NAME (passive_non_evident, active_evident, interceptor, none)")
    pit.add_argument("--episodes", type=int, default=50)
    pit.add_argument("--sigma", type=float, help="adversary share for a scripted attacker (default 0.3)")
    pit.add_argument("--split", default="test", choices=EVALUATION_SPLITS,
                     help="seed split (arena.splits): tune for choosing, test (default) for reporting")
    pit.add_argument("--offset", type=int, default=0, help="first seed's offset in the split")
    pit.add_argument("--results", default="runs/pit/records", help="results store the drives are appended to")
    exploit = commands.add_parser("exploit", help="train a fresh attacker against one frozen ego and measure it")
    exploit.add_argument("--ego", required=True, help="checkpoint folder (e.g. zoo/teacher_d_clone) or scripted:NAME")
    exploit.add_argument("--config", help="JSON file of ExploitConfig fields (configs/exploit.json)")
    exploit.add_argument("--steps", type=int, help="the attacker's budget [agent steps] (attacker_steps)")
    exploit.add_argument("--episodes", type=int, help="evaluation episodes")
    exploit.add_argument("--seed", type=int, help="the (first) best response's training seed")
    exploit.add_argument("--best-responses", type=int,
                         help="train this many (seeds --seed, --seed + 1, ...) and report their mean attack success")
    exploit.add_argument("--split", choices=EVALUATION_SPLITS, help="evaluation seeds (default test)")
    exploit.add_argument("--workers", type=int, help="Ray actors (0: everything in this process)")
    exploit.add_argument("--out", default="runs", help="parent of a new exploit-<time> folder")
    exploit.add_argument("--run-dir", help="this folder instead")
    assess_cmd = commands.add_parser("assess", help="measure a league run's egos and controls on test seeds")
    assess_cmd.add_argument("run_dir")
    assess_cmd.add_argument("--control-honest", help="league control --traffic honest's ego checkpoint")
    assess_cmd.add_argument("--control-scripted", help="league control --traffic scripted's ego checkpoint")
    assess_cmd.add_argument("--config", help="ExploitConfig JSON: best-response budget, episodes, split "
                                             "(configs/exploit.json)")
    assess_cmd.add_argument("--workers", type=int, help="Ray actors (0: everything in this process)")
    assess_cmd.add_argument("--reuse", metavar="ASSESSMENT_DIR",
                            help="an earlier assessment (OTHER_RUN/assessment) made with the same config: its "
                                 "measurements of checkpoints with the same weights are copied, not made again")
    assess_cmd.add_argument("--every-snapshot", action="store_true",
                            help="measure every ego snapshot's exploitability, not only ego@g0's and the final one's")
    clone_rule = commands.add_parser("clone-rule", help="clone the interceptor rule into the learned attacker's body")
    clone_rule.add_argument("--config", help="JSON file of RuleCloneConfig fields (configs/attacker_warm_start.json)")
    clone_rule.add_argument("--seed", type=int)
    clone_rule.add_argument("--out", default="runs", help="parent of a new rule-clone-<time>-seed<n> folder")
    clone_rule.add_argument("--run-dir", help="this folder instead")
    report = commands.add_parser("report", help="write a run's Markdown report and figures from its records")
    report.add_argument("run_dir")
    status = commands.add_parser("status", help="players, ratings and payoff of a run")
    status.add_argument("run_dir")
    args = parser.parse_args(argv)
    try:
        if args.command == "train":
            _train(args)
        elif args.command == "pit":
            _pit(args)
        elif args.command == "exploit":
            _exploit(args)
        elif args.command == "control":
            _control(args)
        elif args.command == "assess":
            _assess(args)
        elif args.command == "clone-rule":
            from league.rule_clone import load_rule_clone_config, make_rule_clone

            make_rule_clone(load_rule_clone_config(args.config, {"seed": args.seed}), args.out, run_dir=args.run_dir)
        elif args.command == "report":
            from league.report import write_report

            print(f"report: {write_report(args.run_dir).resolve()}")
        else:
            print(status_text(args.run_dir))
    except (ConfigError, CheckpointError, StoreError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
