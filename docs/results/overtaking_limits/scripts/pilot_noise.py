"""How much of the overtaking class is the model's noise: a policy flown on the same conflicts
with the world's noise changed (FIELD=VALUE[,FIELD=VALUE] of EncounterModelConfig, e.g.
bank_noise_deg=0: the ownship pilot's bank noise under an alert, 4 deg in the shipped model;
speed_noise_mps=0: both aircraft's speed noise) in the evaluator's world only (the policy is not
re-made: it still expects the shipped noise). COC is flown in the same world.
Run: .venv/bin/python docs/results/overtaking_limits/scripts/pilot_noise.py POLICY N SEED SETTING [SETTING ...]
"""
import dataclasses
import sys
from pathlib import Path

from acas_dqn_ros.core.encounter_sets import default_sets
from acas_dqn_ros.core.evaluate import evaluate_policies
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.evaluate_cli import intruder_models, load_advisor


def main(path: str, n: int, seed: int, settings: list[str]) -> None:
    advisor = load_advisor(Path(path))
    sets = default_sets(n, seed, flat=True, track_history_periods=3)[:1]  # the conflicts
    print(f"{advisor.name}, {n} conflicts of seed {seed}, straight intruder; the world's noise:")
    for setting in settings:
        changes = {k: float(v) for k, v in (item.split("=") for item in setting.split(","))}
        model = EncounterModel(dataclasses.replace(advisor.model_config, **changes))
        report = evaluate_policies([advisor], model, sets, intruder_models(["straight"]))
        flown = report["intruder_models"]["straight"]["policies"]
        conflict, coc = flown[advisor.name]["conflict"], flown["COC"]["conflict"]
        geo = conflict["by_geometry"]
        print(f"  {setting}: NMACs {round(conflict['p_nmac'] * n)} (COC {round(coc['p_nmac'] * n)}), "
              f"risk ratio {conflict['nmac_risk_ratio']:.4f}; overtaking "
              f"{geo['overtaking']['nmac_risk_ratio']:.4f}, head-on {geo['head_on']['nmac_risk_ratio']:.4f}, "
              f"crossing {geo['crossing']['nmac_risk_ratio']:.4f}")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4:])
