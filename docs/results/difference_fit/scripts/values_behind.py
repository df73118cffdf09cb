"""Each kind's values exactly behind and 0.05 rad off the axis (own 10 / intruder 20 m/s on the
same heading, mode COC/none): STRAIGHT's value and RIGHT_10's and LEFT_10's margins over it, for
the default's kind tables and each network given.
Run: .venv/bin/python docs/results/difference_fit/scripts/values_behind.py NETWORK [NETWORK ...]
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.advisor import MODE_NAMES
from acas_trainer.evaluate_cli import load_advisor

STRAIGHT, R10, L10 = (ACTION_NAMES.index(n) for n in ("STRAIGHT", "RIGHT_10", "LEFT_10"))


def main(paths: list[str]) -> None:
    show([load_advisor(Path("runs/table_coherent"))] + [load_advisor(Path(p)) for p in paths])


def show(advisors: list) -> None:
    """Print the values for these advisors (the first: the reference, the tables)."""
    print("columns: " + " | ".join(a.name for a in advisors))
    mode = MODE_NAMES.index("COC/none")
    for share, kind in ((1.0, "straight"), (0.0, "turning")):
        print(f"the {kind} kind's values (belief {share:g})")
        for r in (700, 500, 300):
            for off in (0.0, 0.05):
                s = np.array([[r, np.pi - off, 0.0, 10.0, 20.0]])
                row = []
                for a in advisors:
                    q = a.q_values(s, np.array([mode]), kind_share=np.array([share]))[0]
                    row.append(f"S {q[STRAIGHT]:+7.2f} R {q[R10] - q[STRAIGHT]:+.2f} L {q[L10] - q[STRAIGHT]:+.2f}")
                print(f"{r:4d} m, {off:.2f} rad: " + " | ".join(row))


if __name__ == "__main__":
    main(sys.argv[1:])
