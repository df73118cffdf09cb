"""The figures of the kind-belief study from acas-eval reports: per intruder model, each
policy's NMACs / NMAC risk ratio / reversals / alerts per conflict / false alerts / overtaking
risk ratio on the co-altitude conflicts, and the paired NMAC tests.
Run: python docs/results/kind_belief/scripts/summary.py REPORT.json ...
"""
import json
import sys


def main(paths: list[str]) -> None:
    for path in paths:
        report = json.load(open(path))
        history = next(iter(report["sets"].values())).get("track_history_periods", 0)
        print(f"== {path} (track history {history} periods)")
        for name, model in report["intruder_models"].items():
            print(f"  {name}")
            for policy, sets in model["policies"].items():
                c, b = sets["conflict"], sets["benign"]
                n = round(c["p_nmac"] * c["encounters"])
                overtaking = c["by_geometry"]["overtaking"]["nmac_risk_ratio"] if "by_geometry" in c else float("nan")
                print(f"    {policy:<34} NMACs {n:4d}  RR {c['nmac_risk_ratio']:.4f}  reversals {c['reversal_rate']:.3f}  "
                      f"onsets {c['alerts_per_encounter']:.2f}  false alerts {b['alert_rate']:.3f}  "
                      f"overtaking RR {overtaking:.4f}")
            for pair, t in model["paired_nmac"].items():
                if not pair.startswith("COC"):
                    print(f"    {pair}: {t['nmac_a']} vs {t['nmac_b']} (only {t['only_a']} / {t['only_b']}), p = {t['p_value']:.3g}")


if __name__ == "__main__":
    main(sys.argv[1:])
