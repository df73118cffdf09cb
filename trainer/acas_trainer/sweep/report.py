"""results.csv and results.md of a study."""
from __future__ import annotations

import csv
from pathlib import Path

from .plots import plot_study
from .study import Study

METRICS = ("nmac_risk_ratio", "los_risk_ratio", "alert_rate", "alerts_per_conflict", "reversal_rate",
           "false_alert_rate", "make_s")


INTRUDER_METRICS = ("nmac_risk_ratio", "reversal_rate", "alerts_per_conflict", "false_alert_rate")


def write_reports(study: Study, results: list[dict], out: Path) -> None:
    params = list(study.vary)
    others = [m for m in study.eval_intruders if m != "straight"]
    rows = []
    for r in results:
        row = {k: r["trial"]["point"][k] for k in params}
        row.update({"seed": r["trial"]["seed"], "status": r["status"]})
        for m in ("nmac_risk_ratio", "nmac_risk_ratio_ci_low", "nmac_risk_ratio_ci_high") + METRICS[1:]:
            row[m] = r.get(m, "")
        for model in others:
            for m in INTRUDER_METRICS:
                row[f"{model}.{m}"] = r.get(f"{model}.{m}", "")
        row["trial"] = r["id"]
        rows.append(row)
    if rows:
        with open(out / "results.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    header = params + ["seed", "NMAC risk ratio [95% CI]", "LoS risk ratio", "alert rate", "alerts/conflict",
                       "reversal rate", "false alert rate", "make time (s)"]
    header += [f"{model}: NMAC RR / reversals / false alerts" for model in others]
    lines = [f"| {' | '.join(header)} |", "|" + "---|" * len(header)]
    for r in results:
        cells = [str(r["trial"]["point"][k]) for k in params] + [str(r["trial"]["seed"])]
        if r["status"] == "ok":
            cells += [f"{r['nmac_risk_ratio']:.4f} [{r['nmac_risk_ratio_ci_low']:.4f}, {r['nmac_risk_ratio_ci_high']:.4f}]",
                      f"{r['los_risk_ratio']:.3f}", f"{r['alert_rate']:.3f}", f"{r['alerts_per_conflict']:.2f}",
                      f"{r['reversal_rate']:.3f}", f"{r['false_alert_rate']:.3f}", f"{r['make_s']:.0f}"]
            cells += [f"{r[f'{m}.nmac_risk_ratio']:.4f} / {r[f'{m}.reversal_rate']:.3f} / "
                      f"{r[f'{m}.false_alert_rate']:.3f}" for m in others]
        else:
            cells += [f"failed: {r.get('error', '')}"] + [""] * (6 + len(others))
        lines.append(f"| {' | '.join(cells)} |")
    (out / "results.md").write_text(f"# {study.name}\n\n{study.description}\n\n" + "\n".join(lines) + "\n")
    ok = [r for r in results if r["status"] == "ok"]
    if ok:
        plot_study(study, ok, out / "plots")
