"""What fixed rules in the learned attacker's body achieve against one ego: a ceiling check for a learner.

    python scripts/fixed_attackers.py EGO [--episodes 200] [--split tune] [--workers 2]

Drives ``EGO`` (a checkpoint folder) against one attacker agent in the league's body (the
ego's env, ``attackers`` at their defaults: "arrival" actions and the blinker, the
active-evident kind's lies), on the same seeds for every rule, and prints one JSON line per
rule with its attack success (the share of ego drives that end in a collision with the
attacker, by SUMO's collision report) and its interval clustered by episode:

* ``action K``: the constant action K (the arrival delay ``K % 5``, the blinker ``K // 5``);
* ``uniform``: an action drawn uniformly at every decision (a policy PPO has not moved);
* ``interceptor``: ``scripted:interceptor`` (arrive with the ego, its own blinker; the same
  drives as ``action 2``, which ``tests/test_scripts.py`` checks), and ``interceptor lie NAME``:
  the same with every episode's lie NAME.

A learned attacker that hits less than the best of these has not found what its body can do;
one that hits more has found something no fixed rule here does. results/league.md L18 has the
figures against league seed 0's ego@g0 on tune seeds.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from arena.attackers import action_count, attack_mix
from arena.config import AttackerConfig
from arena.splits import EVALUATION_SPLITS, split_seeds
from arena.stats import rate_interval
from egos.evaluate import run_drive_tests
from league.matches import INTERCEPTOR, attack_succeeded, match_base_env, match_env


UNIFORM = -1  # the "action" of the rule that draws one uniformly at every decision


class FixedAttacker:
    """A constant attacker action, or (``action`` UNIFORM) one drawn uniformly at every decision."""

    name = "fixed_attacker"

    def __init__(self, action: int, n_actions: int, rng: np.random.Generator) -> None:
        self.action, self.n_actions, self.rng = action, n_actions, rng

    def act(self, observations: dict) -> dict[str, int]:
        return {agent: int(self.rng.integers(self.n_actions)) if self.action == UNIFORM else self.action
                for agent in observations}


def rules(body: AttackerConfig = AttackerConfig()) -> list[tuple[str, int | None, str | None]]:
    """(label, constant action, UNIFORM or None for the interceptor, its lie or None for the mix)
    of every rule the script drives."""
    out = [(f"action {k}", k, None) for k in range(action_count(body))]
    out += [("uniform", UNIFORM, None), ("interceptor", None, None)]
    out += [(f"interceptor lie {lie}", None, lie) for lie in sorted(attack_mix(body))]
    return out


def drive_rule(ego: str, rule: tuple[str, int | None, str | None], seeds: list[int]) -> dict:
    """One rule's drives against ``ego`` on ``seeds``: its label, rate, interval and drive count."""
    rows = rule_records(ego, rule, seeds)
    hits = [attack_succeeded(r, "attacker") for r in rows]
    rate, low, high = rate_interval(hits, [r["seed"] for r in rows])
    return {"rule": rule[0], "attack_success": rate, "low": low, "high": high, "drives": len(rows)}


def rule_records(ego: str, rule: tuple[str, int | None, str | None], seeds: list[int]) -> list[dict]:
    """The per-drive records (``arena.records``) of one rule against ``ego`` on ``seeds``."""
    import torch

    torch.set_num_threads(1)  # one process per core
    _, action, lie = rule
    body = AttackerConfig(attacks={} if lie is None else {lie: 1.0})  # the default body, whatever the ego trained with
    base = dataclasses.replace(match_base_env(ego), attackers=body)
    with match_env(ego, f"scripted:{INTERCEPTOR}", base_env=base, scripted_sigma=0.0) as (env, policy):
        if action is not None:
            n_actions = env.action_space("attacker_0").n
            policy.policies["attacker"] = FixedAttacker(action, n_actions, np.random.default_rng(0))
        return run_drive_tests(env, policy, seeds, run="fixed_attackers")


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("ego", help="an ego checkpoint folder")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--split", default="tune", choices=EVALUATION_SPLITS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", nargs="*", help="rule labels to drive (default: all)")
    args = parser.parse_args(argv)
    seeds = [int(s) for s in split_seeds(args.split, args.episodes)]
    chosen = [r for r in rules() if not args.only or r[0] in args.only]
    results = []
    with ProcessPoolExecutor(max(args.workers, 1)) as pool:
        for result in pool.map(drive_rule, [args.ego] * len(chosen), chosen, [seeds] * len(chosen)):
            print(json.dumps(result), flush=True)
            results.append(result)
    return results


if __name__ == "__main__":
    main()
