"""A trial's figures from its evaluation report, with the risk ratio's interval."""
from __future__ import annotations

import math


def _risk_ratio_ci(a: int, n_a: int, b: int, n_b: int) -> tuple[float, float]:
    """95 % interval of p_a / p_b (Katz log method, 0.5 added to empty counts). It treats the
    two sets as independent, which is conservative for the paired encounters flown here."""
    a_, b_ = max(a, 0.5), max(b, 0.5)
    ratio = (a_ / n_a) / (b_ / n_b)
    se = math.sqrt(max(1 / a_ - 1 / n_a + 1 / b_ - 1 / n_b, 0.0))
    return ratio * math.exp(-1.96 * se), ratio * math.exp(1.96 * se)


def metrics_of(eval_report: dict) -> dict:
    names = [n for n in eval_report["policies"] if n != "COC"]
    pol, coc = eval_report["policies"][names[0]], eval_report["policies"]["COC"]
    conflict, benign = pol["conflict"], pol["benign"]
    n = conflict["encounters"]
    a, b = round(conflict["p_nmac"] * n), round(coc["conflict"]["p_nmac"] * n)
    lo, hi = _risk_ratio_ci(a, n, b, n)
    return {"nmac_risk_ratio": conflict["nmac_risk_ratio"], "nmac_risk_ratio_ci_low": lo,
            "nmac_risk_ratio_ci_high": hi, "los_risk_ratio": conflict["los_risk_ratio"],
            "alert_rate": conflict["alert_rate"], "alerts_per_conflict": conflict["alerts_per_encounter"],
            "reversal_rate": conflict["reversal_rate"], "false_alert_rate": benign["false_alert_rate"],
            "mean_alert_duration_s": conflict["mean_alert_duration_s"], "nmac_count": a, "coc_nmac_count": b,
            **vertical_metrics(pol), **intruder_metrics(eval_report, names[0])}


def vertical_metrics(pol: dict) -> dict:
    """The 3-D sets' headline figures, when the report has them."""
    out = {}
    if "vertical_conflict" in pol:
        out["vertical_conflict.nmac_risk_ratio"] = pol["vertical_conflict"]["nmac_risk_ratio"]
        out["vertical_conflict.reversal_rate"] = pol["vertical_conflict"]["reversal_rate"]
    if "vertically_separated" in pol:
        out["vertically_separated.false_alert_rate"] = pol["vertically_separated"]["false_alert_rate"]
    return out


def intruder_metrics(eval_report: dict, name: str) -> dict:
    """The policy's figures against every intruder model but the first (the straight
    intruder, whose figures are the unprefixed ones), as `<model>.<figure>`."""
    out = {}
    for model_name, per_model in list(eval_report.get("intruder_models", {}).items())[1:]:
        conflict, benign = per_model["policies"][name]["conflict"], per_model["policies"][name]["benign"]
        out.update({f"{model_name}.nmac_risk_ratio": conflict["nmac_risk_ratio"],
                    f"{model_name}.reversal_rate": conflict["reversal_rate"],
                    f"{model_name}.alerts_per_conflict": conflict["alerts_per_encounter"],
                    f"{model_name}.false_alert_rate": benign["false_alert_rate"]})
    return out
