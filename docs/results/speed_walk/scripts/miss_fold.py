"""A study (issue 26, the shortfall exactly behind): a network that sees one side of the mirror,
the side chosen by which way the intruder passes (the sign of the straight-line miss,
core.network.closest_approach_raw) rather than by its bearing.

Exactly behind on the ownship's heading is the mirror's fixed point in both the bearing and the
relative heading: the value of each turn steps across the mirror line in both (the turn away
from the side the intruder passes is good, toward it bad), and every network rounds the two
steps off, so both turns come out below STRAIGHT there (margins_by_heading.py). The fold by the
bearing (docs/results/mirror_fold/scripts/fold.py) leaves the step in the relative heading; the
side of the miss flips exactly where the better turn does, in either coordinate. Folded, the
network is fitted only on states whose miss is >= 0 (every drawn state with a negative miss is
mirrored before the table is looked up) and answers a state with a negative miss as the mirror
of its mirror image.

distill: `acas-distill` with its draws folded (the same config, recipe and seed).
  .venv/bin/python docs/results/speed_walk/scripts/miss_fold.py distill --config CONFIG --out RUN [acas-distill args]
behind: noise-free from behind (noise_free_behind.py's four cases, off_axis_behind.py's offsets and
  margins_by_heading.py's margins), the folded network flown through its fold.
  .venv/bin/python docs/results/speed_walk/scripts/miss_fold.py behind FOLDED
eval: the folded network on the tuning sets (co-altitude, the track seen 3 periods before).
  .venv/bin/python docs/results/speed_walk/scripts/miss_fold.py eval N SEED OUT.json FOLDED [POLICY ...]
"""
import json
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.network import mirror_fold_rows

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "mirror_fold" / "scripts"))
import fold as bearing_fold  # noqa: E402  (the bearing fold's wrapper, with this fold's side)


def passes_right(states: np.ndarray) -> np.ndarray:
    """Rows whose straight-line miss is negative (the mirror of a miss >= 0): the core's
    mirror_fold_rows, which acas-distill's `mirror_fold: miss` now uses itself."""
    return mirror_fold_rows(states)


def fold_states(states: np.ndarray) -> np.ndarray:
    """Rows with a negative miss mirrored (in place)."""
    return bearing_fold.fold_states(states, passes_right)


def folded_advisor(path: str) -> Advisor:
    return bearing_fold.folded_advisor(path, passes_right, "+missfold")


def run_distill(argv: list[str]) -> int:
    return bearing_fold.run_distill(argv, passes_right)


def run_behind(folded: str) -> None:
    sys.path.insert(0, str(HERE.parents[1] / "envelope" / "scripts"))
    sys.path.insert(0, str(HERE))
    from noise_free_behind import fly_behind
    from off_axis_behind import OFFSETS_DEG, closest_m
    advisor = folded_advisor(folded)
    print(f"== {advisor.name}")
    fly_behind(advisor)
    for v_own, v_int in ((10.0, 20.0), (12.0, 20.0)):
        row = " / ".join(f"{closest_m(advisor, v_own, v_int, o):.0f}" for o in OFFSETS_DEG)
        print(f"off the axis by {' / '.join(f'{o:g}' for o in OFFSETS_DEG)} deg, own {v_own:g} / intruder "
              f"{v_int:g} m/s: {row} m")
    from margins_by_heading import show
    show([advisor])


def run_eval(n: int, seed: int, out: str, folded: str, others: list[str]) -> None:
    from acas_dqn_ros.core.encounter_sets import default_sets
    from acas_dqn_ros.core.evaluate import evaluate_policies, format_report
    from acas_dqn_ros.core.model import EncounterModel
    from acas_trainer.evaluate_cli import intruder_models, load_advisor
    advisors = [load_advisor(Path(p)) for p in others] + [folded_advisor(folded)]
    model = EncounterModel(advisors[0].model_config)
    sets = default_sets(n, seed, flat=True, track_history_periods=3)
    report = evaluate_policies(advisors, model, sets, intruder_models(["straight", "random_turn_10deg", "manoeuvre"]))
    print(format_report(report))
    Path(out).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    command, rest = sys.argv[1], sys.argv[2:]
    if command == "distill":
        sys.exit(run_distill(rest))
    if command == "behind":
        run_behind(rest[0])
    elif command == "eval":
        run_eval(int(rest[0]), int(rest[1]), rest[2], rest[3], rest[4:])
    else:
        sys.exit(__doc__)
