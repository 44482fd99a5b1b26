"""L23's tune figures and checks of one league ego against its controls, from the committed records.

    .venv/bin/python results/league_l23/probes/tune_checks.py EGO CONTROL_A [--control-b PROBE] [--best-responses B_EGO B_CONTROL_A]
                                                              [--best-response-b B_CONTROL_B] [--best-response-g0 B_G0]

EGO, CONTROL_A, PROBE: values of the ``probe`` column of ``results/league_l23/tune_pits.parquet``
(e.g. ``p20-s1-g2 p20-s1-control-a``; the start is ``start``). Prints each one's honest and
active-evident rates, the paired differences (same seed and ego, clustered by episode;
``arena.stats.paired_difference``) of EGO against CONTROL_A and the start, the exploitability of
EGO and CONTROL_A from ``tune_best_responses/<B_EGO>`` and ``<B_CONTROL_A>`` (default: the two
probes' names with ``-g2`` / ``-control-a`` made ``-g2`` / ``-ctlA``), and the five checks of L23's rule;
with ``--best-response-b``, also control (b)'s exploitability and P21's sixth check, EGO's at most (b)'s;
with ``--best-response-g0``, P22's seventh, the attackers' floor on tune seeds: a best response against the
league's ego@g0 reaches at least 0.10 of its drives.
Exploitabilities are also printed paired (EGO's best response minus the other's, on the same drives).
"""
import argparse
import json
from pathlib import Path

import pandas as pd

from arena.records import read_records
from arena.stats import paired_difference

HERE = Path(__file__).parent.parent
HONEST, ACTIVE = "scripted:none", "scripted:active_evident"


def drives(pits, probe, attacker):
    rows = pits[(pits.probe == probe) & (pits.attacker == attacker)].sort_values(["seed", "agent"])
    if rows.empty:
        raise SystemExit(f"no drives of {probe!r} against {attacker}")
    return rows


def paired(a, b, outcome):
    assert list(zip(a.seed, a.agent)) == list(zip(b.seed, b.agent)), "not the same drives"
    d = paired_difference((a.outcome == outcome).values, (b.outcome == outcome).values, clusters=a.seed.values)
    return f"{d['difference']:+.4f} [{d['low']:+.3f}, {d['high']:+.3f}]"


def exploitability(name):
    return json.loads((HERE / "tune_best_responses" / name / "exploit.json").read_text())["attackers"]["best_response"]["attack_success"]


def best_response_drives(name):
    rows = read_records(HERE / "tune_best_responses" / name / "records")
    return rows[rows.attacker == "best_response"].drop_duplicates(["seed", "agent"]).sort_values(["seed", "agent"])


def paired_exploitability(a, b):
    """Best response against A minus best response against B, paired on the same tune drives."""
    a, b = best_response_drives(a), best_response_drives(b)
    assert list(zip(a.seed, a.agent)) == list(zip(b.seed, b.agent)), "not the same drives"
    d = paired_difference(a.attack_success.astype(bool).values, b.attack_success.astype(bool).values, clusters=a.seed.values)
    return f"{d['difference']:+.4f} [{d['low']:+.3f}, {d['high']:+.3f}]"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("ego")
    parser.add_argument("control_a")
    parser.add_argument("--control-b")
    parser.add_argument("--best-responses", nargs=2)
    parser.add_argument("--best-response-b", help="tune_best_responses/<name> of control (b)")
    parser.add_argument("--best-response-g0", help="tune_best_responses/<name> of the league's ego@g0")
    args = parser.parse_args()
    pits = pd.read_parquet(HERE / "tune_pits.parquet")
    names = [args.ego, args.control_a, "start"] + ([args.control_b] if args.control_b else [])
    rate = {}
    for name in names:
        for attacker in (HONEST, ACTIVE):
            if name == args.control_b and attacker == HONEST:
                continue
            rows = drives(pits, name, attacker)
            rate[name, attacker] = shares = rows.outcome.value_counts(normalize=True)
            print(name, attacker, {k: round(float(v), 4) for k, v in shares.items()}, f"({len(rows)} drives)")
    for other in (args.control_a, "start"):
        for attacker, outcome in ((HONEST, "success"), (HONEST, "collision"), (HONEST, "timeout"), (ACTIVE, "collision")):
            print(f"{args.ego} - {other}", attacker, outcome,
                  paired(drives(pits, args.ego, attacker), drives(pits, other, attacker), outcome))
    b_ego, b_a = args.best_responses or (args.ego, args.control_a.replace("-control-a", "-ctlA"))
    e_ego, e_a = exploitability(b_ego), exploitability(b_a)
    print("exploitability", b_ego, e_ego, b_a, e_a, "paired", paired_exploitability(b_ego, b_a))
    get = lambda name, attacker, outcome: float(rate[name, attacker].get(outcome, 0.0))
    checks = {
        "honest success >= control (a)'s - 0.03": get(args.ego, HONEST, "success") >= get(args.control_a, HONEST, "success") - 0.03 - 1e-12,
        "honest collisions <= control (a)'s": get(args.ego, HONEST, "collision") <= get(args.control_a, HONEST, "collision") + 1e-12,
        "active-evident collisions <= half of control (a)'s": get(args.ego, ACTIVE, "collision") <= 0.5 * get(args.control_a, ACTIVE, "collision") + 1e-12,
        "active-evident collisions <= control (b)'s": (get(args.ego, ACTIVE, "collision") <= get(args.control_b, ACTIVE, "collision") + 1e-12)
        if args.control_b else ("not run" if get(args.ego, ACTIVE, "collision") > 0 else True),
        "exploitability <= half of control (a)'s": e_ego <= 0.5 * e_a + 1e-12,
    }
    if args.best_response_b:
        e_b = exploitability(args.best_response_b)
        print("exploitability", args.best_response_b, e_b, "paired", paired_exploitability(b_ego, args.best_response_b))
        checks["exploitability <= control (b)'s"] = e_ego <= e_b + 1e-12
    if args.best_response_g0:
        e_g0 = exploitability(args.best_response_g0)
        print("exploitability", args.best_response_g0, e_g0)
        checks["attackers' floor: best response against ego@g0 >= 0.10"] = e_g0 >= 0.10 - 1e-12
    for check, holds in checks.items():
        print("check:", check, holds)


if __name__ == "__main__":
    main()
