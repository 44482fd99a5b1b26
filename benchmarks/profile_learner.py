"""Where a learner's wall time goes: the warm start, PPO with the cloning loss, and plain PPO.

    python benchmarks/profile_learner.py [--episodes 100] [--steps 20000] [--json]

Each job runs once in this process under cProfile (the warm start with its episodes driven
here, ``runtime.workers`` 0, so that the driving is profiled too), and its time is split by the
inclusive time of the functions that mark each part:

* **SUMO**: every call into libsumo (its Python wrappers and the C library), the simulation
  steps and every read of vehicle state;
* **env Python**: ``arena``'s reset and step minus SUMO (observations, CAM channel, scoring,
  adversaries);
* **policy forward**: the learner's forward passes while driving: the actor at every step, the
  critic's batched pass over each rollout column after it, and the value of a truncated drive's
  last observation;
* **teacher**: the teacher's decisions (demonstrations, DAgger labels, the cloning loss's
  labels of every rollout state);
* **update** / **fit**: PPO's update (minus the cloning loss) or the warm start's fits;
* **cloning loss**: its batches, forward and backward passes inside the update;
* **collector Python**: the shared-policy collector's own work between env steps (stacking
  observations, tensors in and out, per-agent bookkeeping);
* **buffer**: filling SB3's rollout buffer and GAE;
* **other**: the rest (progress bars, checkpoints, logging, the profiler's own bookkeeping).

cProfile adds a fixed cost per Python call, so Python-heavy parts (env Python, the teacher, the
collector) read larger than they run without it. Each part is printed as its share of the job's
own wall time under the profiler (the baseline of the figures).
"""
from __future__ import annotations

import argparse
import contextlib
import cProfile
import json
import pstats
import sys
import tempfile
import time
from pathlib import Path

CONFIGS = Path(__file__).parent.parent / "configs"


def inclusive(stats: pstats.Stats, *names: tuple[str, str]) -> float:
    """Summed inclusive time of the functions named (path fragment, function name); recursion-safe
    as cProfile's cumulative time is."""
    total = 0.0
    for (path, _, name), (_, _, _, cumulative, _) in stats.stats.items():
        if any(fragment in path and name == wanted for fragment, wanted in names):
            total += cumulative
    return total


def called_from(stats: pstats.Stats, callee: tuple[str, str], caller: tuple[str, str]) -> float:
    """Inclusive time of ``callee`` in its calls from ``caller`` (path fragment, function name)."""
    total = 0.0
    for (path, _, name), (_, _, _, _, callers) in stats.stats.items():
        if callee[0] in path and name == callee[1]:
            total += sum(ct for (cpath, _, cname), (_, _, _, ct) in callers.items()
                         if caller[0] in cpath and cname == caller[1])
    return total


def sumo_time(stats: pstats.Stats) -> float:
    """Time spent inside libsumo (its wrappers' own time and its C functions')."""
    total = 0.0
    for (path, _, name), (_, _, own, _, _) in stats.stats.items():
        if "libsumo" in path or "_libsumo" in name:
            total += own
    return total


def profile(job) -> tuple[pstats.Stats, float]:
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    job()
    profiler.disable()
    return pstats.Stats(profiler), time.perf_counter() - start


def env_time(stats: pstats.Stats) -> float:
    return inclusive(stats, ("arena/env.py", "step"), ("arena/env.py", "reset"))


def split_warm_start(stats: pstats.Stats, total: float) -> dict:
    sumo = sumo_time(stats)
    teacher = inclusive(stats, ("egos/rule_based.py", "act"))
    forward = inclusive(stats, ("egos/checkpoint.py", "greedy_actions"))
    fit = inclusive(stats, ("egos/pretrain.py", "_fit"))
    parts = {"SUMO": sumo, "env Python": env_time(stats) - sumo, "teacher": teacher, "policy forward": forward,
             "fit": fit}
    return {**parts, "other": total - sum(parts.values())}


def split_ppo(stats: pstats.Stats, total: float) -> dict:
    sumo = sumo_time(stats)
    update = inclusive(stats, ("egos/marl.py", "_update"))
    cloning = inclusive(stats, ("egos/learner.py", "loss"))
    teacher = inclusive(stats, ("egos/rule_based.py", "act"))
    # the collector's own forward passes (those inside the update are the update's)
    forward = called_from(stats, ("egos/inference.py", "act"), ("egos/marl.py", "collect")) + \
        called_from(stats, ("egos/inference.py", "values"), ("egos/marl.py", "collect")) + \
        called_from(stats, ("torch/nn/modules/module.py", "_wrapped_call_impl"), ("egos/marl.py", "collect")) + \
        called_from(stats, ("stable_baselines3/common/policies.py", "predict_values"), ("egos/marl.py", "collect"))
    collector = inclusive(stats, ("egos/marl.py", "collect")) - called_from(
        stats, ("arena/env.py", "step"), ("egos/marl.py", "collect")) - forward
    buffer = inclusive(stats, ("egos/marl.py", "fill_rollout_buffer"))
    parts = {"SUMO": sumo, "env Python": env_time(stats) - sumo, "policy forward": forward,
             "collector Python": collector - called_from(stats, ("arena/env.py", "reset"), ("egos/marl.py", "_new_episode")),
             "teacher": teacher, "update": update - cloning - teacher, "cloning loss": cloning, "buffer": buffer}
    return {**parts, "other": total - sum(parts.values())}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100, help="teacher episodes of the profiled warm start")
    parser.add_argument("--steps", type=int, default=20_000, help="agent steps of each profiled PPO run")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    from egos.train import load_config, train
    from egos.warm_start import load_warm_start_config, make_warm_start

    out = Path(tempfile.mkdtemp(prefix="profile-learner-"))
    warm = load_warm_start_config(CONFIGS / "warm_start.json", {
        "episodes": args.episodes, "epochs": 5, "dagger_rounds": 1, "dagger_episodes": args.episodes // 2,
        "tune_episodes": 0, "runtime": {"workers": 0}})
    clone: list[Path] = []
    jobs = {
        "warm start": (lambda: clone.append(make_warm_start(warm, run_dir=out / "warm")), split_warm_start),
        "PPO with the cloning loss": (lambda: train(load_config(CONFIGS / "fine_tune.json", {
            "learner.init": str(clone[0]), "budget": args.steps, "checkpoint_every": args.steps,
            "learner.ppo.critic_warmup_steps": 0, "runtime.workers": 0}), out), split_ppo),
        "plain PPO": (lambda: train(load_config(CONFIGS / "train_scratch.json", {
            "budget": args.steps, "checkpoint_every": args.steps, "runtime.workers": 0}), out), split_ppo),
    }
    result = {"episodes": args.episodes, "steps": args.steps, "jobs": {}}
    for name, (job, split) in jobs.items():
        with contextlib.redirect_stdout(sys.stderr):  # the learners' own lines: stdout is the result's
            stats, total = profile(job)
        parts = split(stats, total)
        result["jobs"][name] = {"wall_s": round(total, 1), "share": {k: round(v / total, 3) for k, v in parts.items()}}
    if args.json:
        print(json.dumps(result))
    else:
        for name, job in result["jobs"].items():
            print(f"\n{name}: {job['wall_s']} s under the profiler")
            for part, share in job["share"].items():
                print(f"  {part:<16} {100 * share:5.1f} %")
    return result


if __name__ == "__main__":
    main()
