"""The straight kind's margin of the better 10-deg turn over STRAIGHT (mode COC/none), directly
behind at own 10 / intruder 20 m/s, by the relative heading psi (deg) and the range: is the turn's
margin exactly behind a ridge in the relative heading as well as in the bearing?
Run: .venv/bin/python docs/results/speed_walk/scripts/margins_by_heading.py TABLE_OR_NETWORK ...
(acas-eval's syntax; a kind solve's folder flies as its tables with the belief)
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.advisor import MODE_NAMES
from acas_trainer.evaluate_cli import load_advisor

STRAIGHT, R10, L10 = (ACTION_NAMES.index(n) for n in ("STRAIGHT", "RIGHT_10", "LEFT_10"))
PSI_DEG = (0.0, 2.5, 5.0, 10.0, 20.0)


def main(paths: list[str]) -> None:
    show([load_advisor(Path(p)) for p in paths])


def show(advisors: list) -> None:
    """Print the margins for these advisors (any Advisor: a wrapped policy too)."""
    mode = MODE_NAMES.index("COC/none")
    print("max(R10, L10) - STRAIGHT, straight kind, own 10 / intruder 20 m/s, bearing 180 deg; psi (deg): "
          + " / ".join(f"{p:g}" for p in PSI_DEG))
    for advisor in advisors:
        for r in (700, 500, 300):
            s = np.array([[r, np.pi, np.deg2rad(p), 10.0, 20.0] for p in PSI_DEG])
            q = advisor.q_values(s, np.full(len(s), mode), kind_share=np.ones(len(s)))
            margin = np.maximum(q[:, R10], q[:, L10]) - q[:, STRAIGHT]
            print(f"{advisor.name} {r} m: " + " / ".join(f"{m:+.2f}" for m in margin))


if __name__ == "__main__":
    main(sys.argv[1:])
