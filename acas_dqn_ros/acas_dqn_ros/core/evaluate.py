"""Closed-loop Monte Carlo evaluation in the core encounter model: every policy against every
intruder model on the same encounter sets and noise, with COC as the reference.

The parts, one file each: encounter sets (core.encounter_sets), intruder models
(core.intruders), rollouts (core.rollouts), statistics (core.statistics).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .advisor import Advisor
from .encounter_sets import EncounterSetConfig, make_encounter_set, world_model
from .intruders import IntruderModel
from .model import EncounterModel
from .rollouts import PairRollout, fly
from .statistics import (GEOMETRY_CLASSES, alert_statistics, by_geometry, loss_of_separation, paired_nmac_test,
                         risk_ratio, summarize)


def evaluate_policies(advisors: list[Advisor], model: EncounterModel, sets: list[EncounterSetConfig],
                      intruders: list[IntruderModel] | None = None,
                      intruder_advisors: dict[str, Advisor] | None = None) -> dict:
    """Compare advisors on the same encounter sets, against each intruder model on the same
    encounters and noise; COC is always included as reference (against an equipped intruder
    the reference is the unequipped pair: both aircraft COC). report["policies"] and
    report["paired_nmac"] hold the first intruder model's figures (the straight intruder by
    default), report["intruder_models"] every model's. intruder_advisors: the advisors of
    equipped intruders whose policy is a file, by that IntruderModel.policy."""
    from .policy import CocPolicy

    intruders = intruders or [IntruderModel()]
    coc = Advisor(CocPolicy(model.config))
    policies = list(advisors)
    if not any(p.name == "COC" for p in policies):
        policies = [coc] + policies
    policies.sort(key=lambda p: p.name != "COC")  # COC first: the others' nuisance alerts read its flights
    report = {"model_config": model.config.to_dict(),
              "sets": {s.name: dataclasses.asdict(s) for s in sets}, "intruder_models": {}}
    worlds = {s.name: world_model(s, model) for s in sets}
    report["traffic"] = {s.name: worlds[s.name].config.envelope() for s in sets}
    encounter_sets = [make_encounter_set(set_cfg, worlds[set_cfg.name]) for set_cfg in sets]
    report["excluded_nmac_at_start"] = {e.config.name: e.excluded_nmac_at_start for e in encounter_sets}
    for intruder in intruders:
        per_model = {"intruder": intruder.to_dict(), "policies": {}, "paired_nmac": {}}
        for set_cfg, encounters in zip(sets, encounter_sets):
            world = worlds[set_cfg.name]
            separations = {}
            coc_clear = None
            for policy in policies:
                other = None
                if intruder.kind == "equipped":
                    if policy.name == "COC" or intruder.policy == "same":
                        other = policy
                    else:
                        other = (intruder_advisors or {}).get(intruder.policy)
                        if other is None:
                            raise ValueError(f"no advisor given for the equipped intruder's policy {intruder.policy}")
                rollout = fly(policy, world, encounters, intruder, other)
                separations[policy.name] = rollout.min_separation_m
                summary = summarize(rollout, world)
                if set_cfg.role == "nuisance":
                    # an alert on an encounter that the unequipped pair (COC, flown first on
                    # the same noise) flies clear of a loss of separation: a nuisance alert in
                    # DO-365's sense; the benign set's straight-line miss of 1.5-3 km does not
                    # hold while the pilots' bank noise turns both aircraft for minutes
                    los = loss_of_separation(rollout, world)
                    if policy.name == "COC":
                        coc_clear = ~los
                    alerted = alert_statistics(rollout.actions)["alerted"]
                    summary["coc_clear_share"] = float(np.mean(coc_clear))
                    summary["nuisance_alert_rate"] = float(np.mean(alerted[coc_clear])) if coc_clear.any() else 0.0
                summary["coherent"] = policy.space.kind == "coherent"
                summary["coc_margin"] = policy.coc_margin
                summary["reversal_margin"] = policy.reversal_margin
                if getattr(policy, "kind_belief", None) is not None:
                    summary["kind_belief"] = dataclasses.asdict(policy.kind_belief.config)
                if set_cfg.role == "conflict":
                    summary["by_geometry"] = by_geometry(rollout, encounters.initial_states, model.config.nmac_m)
                if isinstance(rollout, PairRollout) and intruder.kind == "equipped":
                    both = np.concatenate([rollout.actions, rollout.intruder_actions], axis=1)
                    stats = alert_statistics(both)
                    summary["pair_reversal_rate"] = float(np.mean(stats["reversal"].reshape(2, -1).any(axis=0)))
                    summary["intruder_reversal_rate"] = float(np.mean(stats["reversal"][len(rollout.actions[0]):]))
                per_model["policies"].setdefault(policy.name, {})[set_cfg.name] = summary
            if set_cfg.name == "conflict":
                names = [p.name for p in policies if p.name != "COC"]
                for i, a in enumerate(names):
                    for b in names[i + 1:]:
                        per_model["paired_nmac"][f"{a} vs {b}"] = paired_nmac_test(
                            separations[a], separations[b], model.config.nmac_m)
        reference = per_model["policies"]["COC"]
        roles = {c.name: c.role for c in sets}
        for name, per_set in per_model["policies"].items():
            for set_name, figures in per_set.items():
                if roles[set_name] == "nuisance":
                    figures["false_alert_rate"] = figures["alert_rate"]
                    continue
                ref = reference[set_name]
                figures["nmac_risk_ratio"] = risk_ratio(figures["p_nmac"], ref["p_nmac"])
                figures["los_risk_ratio"] = risk_ratio(figures["p_los"], ref["p_los"])
                for geometry, by in figures.get("by_geometry", {}).items():
                    ref_g = ref["by_geometry"][geometry]["p_nmac"]
                    by["nmac_risk_ratio"] = None if by["p_nmac"] is None or not ref_g else by["p_nmac"] / ref_g
        report["intruder_models"][intruder.name] = per_model
    first = report["intruder_models"][intruders[0].name]
    report["policies"] = first["policies"]
    report["paired_nmac"] = first["paired_nmac"]
    return report


def format_report(report: dict) -> str:
    names = list(report["policies"])
    rows = [("P(NMAC)", "conflict", "p_nmac", "{:.4f}"),
            ("NMAC risk ratio", "conflict", "nmac_risk_ratio", "{:.4f}"),
            ("P(sep < r_min)", "conflict", "p_los", "{:.4f}"),
            ("LoS risk ratio", "conflict", "los_risk_ratio", "{:.4f}"),
            ("alert rate", "conflict", "alert_rate", "{:.3f}"),
            ("alerts / encounter", "conflict", "alerts_per_encounter", "{:.2f}"),
            ("mean alert length (s)", "conflict", "mean_alert_duration_s", "{:.1f}"),
            ("reversal rate", "conflict", "reversal_rate", "{:.3f}"),
            ("mean min sep (m)", "conflict", "mean_min_separation_m", "{:.0f}"),
            ("false-alert rate", "benign", "false_alert_rate", "{:.3f}"),
            ("  nuisance (COC clear)", "benign", "nuisance_alert_rate", "{:.3f}"),
            ("benign P(NMAC)", "benign", "p_nmac", "{:.4f}"),
            ("vertical conflict NMAC RR", "vertical_conflict", "nmac_risk_ratio", "{:.4f}"),
            ("vertical conflict revers.", "vertical_conflict", "reversal_rate", "{:.3f}"),
            ("vert. separated alerts", "vertically_separated", "false_alert_rate", "{:.3f}")]
    present = {k for per in report["policies"].values() for k in per}
    rows = [r for r in rows if r[1] in present]
    width = max(12, *(len(n) for n in names))
    lines = ["metric".ljust(22) + " | " + " | ".join(n.rjust(width) for n in names)]
    lines.append("-" * len(lines[0]))
    for label, set_name, key, fmt in rows:
        cells = []
        for n in names:
            value = report["policies"][n].get(set_name, {}).get(key)
            cells.append(("n/a" if value is None else fmt.format(value)).rjust(width))
        lines.append(label.ljust(22) + " | " + " | ".join(cells))
    for geometry in GEOMETRY_CLASSES:
        cells = []
        for n in names:
            value = report["policies"][n].get("conflict", {}).get("by_geometry", {}).get(geometry, {}).get("nmac_risk_ratio")
            cells.append(("n/a" if value is None else f"{value:.4f}").rjust(width))
        lines.append(f"  {geometry} NMAC RR".ljust(22) + " | " + " | ".join(cells))
    models = report.get("intruder_models", {})
    if len(models) > 1:
        lines += ["", "against each intruder model (conflict set: NMAC risk ratio / reversal rate / alerts per "
                  "conflict; benign set: false-alert rate)"]
        head = "intruder model".ljust(22) + " | " + " | ".join(n.rjust(width + 12) for n in names if n != "COC")
        lines += [head, "-" * len(head)]
        for model_name, per_model in models.items():
            cells = []
            for n in names:
                if n == "COC":
                    continue
                conflict = per_model["policies"][n].get("conflict", {})
                benign = per_model["policies"][n].get("benign", {})
                rr = conflict.get("nmac_risk_ratio")
                cells.append((f"{'n/a' if rr is None else f'{rr:.3f}'} / {conflict.get('reversal_rate', 0):.3f} / "
                              f"{conflict.get('alerts_per_encounter', 0):.2f} ; "
                              f"{benign.get('false_alert_rate', float('nan')):.3f}").rjust(width + 12))
            lines.append(model_name.ljust(22) + " | " + " | ".join(cells))
    sets = report.get("sets", {})
    if sets:
        first = next(iter(sets.values()))
        excluded = report.get("excluded_nmac_at_start", {})
        lines += ["", f"sets: closing speed >= {first['min_closing_mps']:g} m/s, flown {first['post_cpa_s']:g} s past the "
                  "latest closest approach; redrawn as NMACs before the first advisory can act: "
                  + ", ".join(f"{name} {excluded.get(name, 0):,}" for name in sets)]
    return "\n".join(lines)


CLASS_SUMMARY_ROWS = (("NMAC risk ratio", "conflict", "nmac_risk_ratio", "{:.4f}"),
                      ("LoS risk ratio", "conflict", "los_risk_ratio", "{:.4f}"),
                      ("reversal rate", "conflict", "reversal_rate", "{:.3f}"),
                      ("alerts / conflict", "conflict", "alerts_per_encounter", "{:.2f}"),
                      ("vertical conflict NMAC RR", "vertical_conflict", "nmac_risk_ratio", "{:.4f}"),
                      ("false-alert rate", "benign", "false_alert_rate", "{:.3f}"),
                      ("vert. separated alerts", "vertically_separated", "false_alert_rate", "{:.3f}"))


def worst_geometry(figures: dict) -> tuple[str, float] | None:
    """The geometry class with the highest NMAC risk ratio in a conflict set's figures."""
    rated = [(g, by["nmac_risk_ratio"]) for g, by in figures.get("by_geometry", {}).items()
             if by.get("nmac_risk_ratio") is not None]
    return max(rated, key=lambda item: item[1]) if rated else None


def format_class_summary(reports: dict[str, dict]) -> str:
    """The reports of several traffic classes side by side (straight intruder): one block of
    rows per class, one column per policy."""
    names = [n for n in next(iter(reports.values()))["policies"] if n != "COC"]
    width = max(12, *(len(n) for n in names))
    lines = ["traffic / metric".ljust(30) + " | " + " | ".join(n.rjust(width) for n in names)]
    lines.append("-" * len(lines[0]))
    for traffic, report in reports.items():
        envelope = next(iter(report.get("traffic", {}).values()), {})
        speeds = envelope.get("intruder_speed_mps")
        lines.append(f"{traffic} (intruder {speeds[0]:g}-{speeds[1]:g} m/s)" if speeds else traffic)
        for label, set_name, key, fmt in CLASS_SUMMARY_ROWS:
            if not any(set_name in report["policies"][n] for n in names):
                continue
            cells = []
            for n in names:
                value = report["policies"][n].get(set_name, {}).get(key)
                cells.append(("n/a" if value is None else fmt.format(value)).rjust(width))
            lines.append(("  " + label).ljust(30) + " | " + " | ".join(cells))
        cells = []
        for n in names:
            worst = worst_geometry(report["policies"][n].get("conflict", {}))
            cells.append(("n/a" if worst is None else f"{worst[0]} {worst[1]:.4f}").rjust(width))
        lines.append("  worst geometry NMAC RR".ljust(30) + " | " + " | ".join(cells))
    return "\n".join(lines)
