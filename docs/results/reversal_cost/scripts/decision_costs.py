"""Fly policy files with the coherence costs of their decision rule changed (online costs, as
ACAS X adds them at run time) on the evaluator's default co-altitude drone sets: how far a
cost charged only when deciding moves reversals and false alerts, against a table solved with
that cost (docs/results.md, "Reversals priced in the model").

Run: .venv/bin/python docs/results/reversal_cost/scripts/decision_costs.py [--seed S] N INTRUDERS SPEC ...
  S          seed of the sets and their noise (default 12345, acas-eval's; 999: the tuning sets)
  N          encounters per set
  INTRUDERS  comma-separated intruder models (straight,random_turn_10deg,manoeuvre)
  SPEC       PATH[@reversal=2,alert_onset=1.5][#NAME]: a policy file (acas-eval's A+B+C too),
             the costs its decision rule charges instead of the ones it was made with
"""
import dataclasses
import sys
import time
from pathlib import Path

from acas_dqn_ros.core.advisor import output_space
from acas_dqn_ros.core.encounter_sets import default_sets
from acas_dqn_ros.core.evaluate import evaluate_policies, format_report
from acas_dqn_ros.core.intruders import default_intruder_models
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.evaluate_cli import load_advisor


def advisor_of(spec: str):
    spec, _, name = spec.partition("#")
    path, _, changes = spec.partition("@")
    advisor = load_advisor(Path(path))
    if changes:
        costs = dict(item.split("=") for item in changes.split(","))
        advisor.space = output_space("coherent", dataclasses.replace(
            advisor.space.costs, **{key: float(value) for key, value in costs.items()}))
    advisor.name = name or spec
    return advisor


def main(argv: list[str]) -> None:
    seed = 12345
    if argv[0] == "--seed":
        seed, argv = int(argv[1]), argv[2:]
    n, intruder_names, specs = int(argv[0]), argv[1].split(","), argv[2:]
    advisors = [advisor_of(s) for s in specs]
    models = {m.name: m for m in default_intruder_models()}
    start = time.perf_counter()
    report = evaluate_policies(advisors, EncounterModel(advisors[0].model_config),
                               default_sets(n, seed, flat=True), [models[m] for m in intruder_names])
    print(format_report(report))
    print(f"sets of seed {seed}, {n:,} encounters each; {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
