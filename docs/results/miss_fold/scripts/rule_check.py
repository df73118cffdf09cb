"""The figures docs/results/miss_fold/rule.md decides on, from acas-eval JSON reports.

tuning REPORT.json [...]: per policy, the conflict set's NMACs against each intruder model and
  the rule's selection figure (random turns + manoeuvres).
confirm REPORT.json SHIPPED_NAME PICK_NAME: clauses 1-5 (NMACs against straight drones, their
  reversals, random turns and manoeuvres with the exact McNemar p, equipped NMACs, false alerts).
Run: .venv/bin/python docs/results/miss_fold/scripts/rule_check.py tuning|confirm ...
"""
import json
import math
import sys


def exact_mcnemar_p(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar (binomial, p = 1/2) on the discordant pairs."""
    n, k = only_a + only_b, min(only_a, only_b)
    if n == 0:
        return 1.0
    return min(1.0, 2.0 * sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n)


def nmacs(report: dict, intruder: str, policy: str) -> int:
    conflict = report["intruder_models"][intruder]["policies"][policy]["conflict"]
    return round(conflict["p_nmac"] * conflict["encounters"])


def tuning(paths: list[str]) -> None:
    for path in paths:
        report = json.load(open(path))
        intruders = list(report["intruder_models"])
        for policy in report["intruder_models"][intruders[0]]["policies"]:
            if policy == "COC":
                continue
            counts = {i: nmacs(report, i, policy) for i in intruders}
            turning = counts.get("random_turn_10deg", 0) + counts.get("manoeuvre", 0)
            print(f"{path}: {policy}: " + ", ".join(f"{i} {n}" for i, n in counts.items())
                  + f"; random turns + manoeuvres {turning}")


def confirm(path: str, shipped: str, pick: str) -> None:
    report = json.load(open(path))
    models = report["intruder_models"]

    def figure(intruder, policy, key, which="conflict"):
        return models[intruder]["policies"][policy][which][key]

    ok = []
    a, b = nmacs(report, "straight", shipped), nmacs(report, "straight", pick)
    ok.append(b <= a)
    print(f"1. straight NMACs {b} against {a}: {'holds' if ok[-1] else 'fails'}")
    rev = figure("straight", pick, "reversal_rate")
    ok.append(rev <= 0.010)
    print(f"2. reversals against straight drones {rev:.4f} (<= 0.010): {'holds' if ok[-1] else 'fails'}")
    for intruder in ("random_turn_10deg", "manoeuvre"):
        pair = models[intruder]["paired_nmac"][f"{shipped} vs {pick}"]
        p = exact_mcnemar_p(pair["only_a"], pair["only_b"])
        change = pair["nmac_b"] / pair["nmac_a"] - 1.0
        ok.append(change <= 0.05 and (p > 0.05 or change <= 0))
        print(f"3. {intruder}: {pair['nmac_b']} against {pair['nmac_a']} ({change:+.1%}), only shipped {pair['only_a']}"
              f" / only pick {pair['only_b']}, exact McNemar p {p:.3g}: {'holds' if ok[-1] else 'fails'}")
    a, b = nmacs(report, "equipped", shipped), nmacs(report, "equipped", pick)
    ok.append(b <= a + 3)
    print(f"4. equipped NMACs {b} against {a} (+3 allowed): {'holds' if ok[-1] else 'fails'}")
    fa_a = figure("straight", shipped, "false_alert_rate", "benign")
    fa_b = figure("straight", pick, "false_alert_rate", "benign")
    ok.append(fa_b <= fa_a + 0.005)
    print(f"5. false alerts {fa_b:.4f} against {fa_a:.4f} (+0.005 allowed): {'holds' if ok[-1] else 'fails'}")
    print(f"clauses 1-5: {'all hold' if all(ok) else 'not all hold'}")


if __name__ == "__main__":
    if sys.argv[1] == "tuning":
        tuning(sys.argv[2:])
    elif sys.argv[1] == "confirm":
        confirm(*sys.argv[2:5])
    else:
        sys.exit(__doc__)
