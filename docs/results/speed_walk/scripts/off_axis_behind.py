"""A faster aircraft from behind, noise-free, directly behind and a little off the axis: the
closest approach for own/intruder speeds 10/20 and 12/20 m/s, from 80 s of closure behind on
the same heading, the intruder's bearing pi - offset (offset in degrees, the intruder on the
ownship's left), the track seen 3 periods before (the belief after them).
Run: .venv/bin/python docs/results/speed_walk/scripts/off_axis_behind.py POLICY [POLICY ...]
(acas-eval's syntax for each policy)
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.rollouts import simulate
from acas_trainer.evaluate_cli import load_advisor

OFFSETS_DEG = (0.0, 0.5, 1.0, 2.0, 4.0)


def closest_m(advisor, v_own: float, v_int: float, offset_deg: float) -> float:
    model = EncounterModel(advisor.model_config)
    start_m = 80.0 * (v_int - v_own) - 1.0
    start = np.array([[start_m, np.pi - np.deg2rad(offset_deg), 0.0, v_own, v_int]])
    share = None
    if advisor.kind_belief is not None:
        share = advisor.kind_belief.after_periods(np.zeros((1, 3)), np.array([v_int]))
    r = simulate(advisor, model, start, np.zeros((3, 1, 60)), initial_kind_share=share)
    return float(r.min_separation_m[0])


def main(paths: list[str]) -> None:
    print("closest approach (m), noise-free, the intruder this many degrees off the axis behind: "
          + " / ".join(f"{o:g}" for o in OFFSETS_DEG))
    for path in paths:
        advisor = load_advisor(Path(path))
        for v_own, v_int in ((10.0, 20.0), (12.0, 20.0)):
            row = " / ".join(f"{closest_m(advisor, v_own, v_int, o):.0f}" for o in OFFSETS_DEG)
            print(f"{path}: own {v_own:g} / intruder {v_int:g} m/s: {row}")


if __name__ == "__main__":
    main(sys.argv[1:])
