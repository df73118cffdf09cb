"""The values exactly behind and just off the axis: Q of RIGHT_10 and LEFT_10 minus STRAIGHT's
(own 10 / intruder 20 m/s on the same heading, mode COC/none, the bearing pi - off), for the
default's table, the shipped network and the folded network (fold.py).
Run: .venv/bin/python docs/results/mirror_fold/scripts/q_behind.py [TABLE NETWORK FOLDED]
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.advisor import INITIAL_MODE
from acas_trainer.evaluate_cli import load_advisor

sys.path.insert(0, str(Path(__file__).parent))
from fold import folded_advisor  # noqa: E402

PATHS = ["runs/table_coherent/table.npz", "acas_dqn_ros/acas_dqn_ros/weights/acas_dqn_coherent.pt",
         "runs/mf/fold/weights.pt"]
R10, S, L10 = (ACTION_NAMES.index(n) for n in ("RIGHT_10", "STRAIGHT", "LEFT_10"))


def main(paths: list[str]) -> None:
    advisors = [load_advisor(Path(paths[0])), load_advisor(Path(paths[1])), folded_advisor(paths[2])]
    for r in (700, 500, 300):
        for off in (0.0, 0.03, 0.1):
            s = np.array([[r, np.pi - off, 0.0, 10.0, 20.0]])
            row = []
            for a in advisors:
                q = a.q_values(s, np.array([INITIAL_MODE]))[0]
                row.append(f"{a.name}: R {q[R10] - q[S]:+.2f} L {q[L10] - q[S]:+.2f}")
            print(f"{r} m off {off}: " + " | ".join(row))


if __name__ == "__main__":
    main(sys.argv[1:] or PATHS)
