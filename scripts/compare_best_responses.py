"""Two best-response instruments on the same egos, paired drive by drive, from their records.

    python scripts/compare_best_responses.py --pair NAME A_EXPLOIT_DIR B_EXPLOIT_DIR [--pair ...] \
        [--labels "from scratch" "from the rule clone"]

Each ``--pair`` names one ego and two ``league exploit`` run folders (``exploit.json`` and
``records/``) measured against it on the same seeds, e.g. a best response trained from scratch
and one started from ``zoo/interceptor_clone``. Prints one Markdown row per ego: each best
response's attack success, the interceptor's (from B's run), and B - A and B - interceptor with
95 % intervals clustered by episode (``arena.stats.paired_difference``). Drives that do not pair
(other seeds, other egos) are an error, not a silent drop.
"""
from __future__ import annotations

import argparse

from arena.records import read_records
from arena.stats import paired_difference
from league.matches import INTERCEPTOR


def drives(run: str, attacker: str):
    records = read_records(f"{run}/records")
    return records[records.attacker == attacker].sort_values(["seed", "agent"]).reset_index(drop=True)


def interval(figure: dict) -> str:
    return f"{figure['difference']:+.3f} [{figure['low']:+.3f}, {figure['high']:+.3f}]"


def compare(name: str, a_run: str, b_run: str) -> dict:
    a, b, rule = drives(a_run, "best_response"), drives(b_run, "best_response"), drives(b_run, f"scripted:{INTERCEPTOR}")
    keys = [list(zip(d.seed, d.agent)) for d in (a, b, rule)]
    if not keys[0] or keys[0] != keys[1] or keys[1] != keys[2]:
        raise SystemExit(f"{name}: {a_run} and {b_run} did not drive the same (seed, ego) drives")
    if set(a.policy) != set(b.policy):
        raise SystemExit(f"{name}: {a_run} measured {sorted(set(a.policy))}, {b_run} {sorted(set(b.policy))}")
    paired = lambda x, y: paired_difference(x.attack_success.tolist(), y.attack_success.tolist(),  # noqa: E731
                                            x.seed.tolist())
    return {"ego": name, "drives": len(a), "a": float(a.attack_success.mean()), "b": float(b.attack_success.mean()),
            "rule": float(rule.attack_success.mean()), "b_minus_a": paired(b, a), "b_minus_rule": paired(b, rule)}


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pair", nargs=3, action="append", required=True, metavar=("NAME", "A_DIR", "B_DIR"))
    parser.add_argument("--labels", nargs=2, default=("A", "B"), metavar=("A", "B"))
    args = parser.parse_args(argv)
    a, b = args.labels
    print(f"| ego | drives | {a} | {b} | the interceptor rule | {b} minus {a} (paired) | {b} minus the rule (paired) |")
    print("|---|---|---|---|---|---|---|")
    rows = [compare(*pair) for pair in args.pair]
    for r in rows:
        print(f"| {r['ego']} | {r['drives']} | {r['a']:.3f} | {r['b']:.3f} | {r['rule']:.3f} | "
              f"{interval(r['b_minus_a'])} | {interval(r['b_minus_rule'])} |")
    return rows


if __name__ == "__main__":
    main()
