"""The confirmation draw of docs/results/speed_walk/rule.md (seed 4711, 100,000 per set, the
evaluator's default sets with the vertical ones, straight / random_turn_10deg / manoeuvre / equipped,
the track seen 3 periods before) for a miss-folded network (miss_fold.py) beside the shipped one.
Run: .venv/bin/python docs/results/speed_walk/scripts/confirm_miss_fold.py FOLDED_WEIGHTS OUT.json
"""
import json
import sys
from pathlib import Path

from acas_dqn_ros.core.encounter_sets import default_sets
from acas_dqn_ros.core.evaluate import evaluate_policies, format_report
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.evaluate_cli import intruder_models, load_advisor

sys.path.insert(0, str(Path(__file__).resolve().parent))
from miss_fold import folded_advisor  # noqa: E402

SHIPPED = "acas_dqn_ros/acas_dqn_ros/weights/acas_dqn_coherent.pt"


def main(folded: str, out: str) -> None:
    advisors = [load_advisor(Path(SHIPPED)), folded_advisor(folded)]
    model = EncounterModel(advisors[0].model_config)
    sets = default_sets(100_000, 4711, track_history_periods=3)
    report = evaluate_policies(advisors, model, sets,
                               intruder_models(["straight", "random_turn_10deg", "manoeuvre", "equipped"]))
    print(format_report(report))
    Path(out).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
