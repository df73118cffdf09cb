"""A network's fit to its table behind the ownship, by speed pair: the mean error of its 10
values (network minus table), its mean absolute error, and the mean absolute error of the
differences to STRAIGHT/none's value (what the decision reads), on 4,000 states 150-500 m
behind (bearing within 0.3 rad of 180 deg, relative heading within 0.3 rad of 0), co-altitude.
Run: .venv/bin/python docs/results/speed_edges/scripts/corner_errors.py TABLE NETWORK [NETWORK ...]
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.advisor import MODE_NAMES
from acas_trainer.evaluate_cli import load_advisor

PAIRS = ((10, 20), (11, 19), (12, 20), (12, 18), (15, 20), (10, 15), (13, 17), (10, 12))
STRAIGHT_NONE = MODE_NAMES.index("STRAIGHT/none")


def main(table_path: str, paths: list[str]) -> None:
    table = load_advisor(Path(table_path)).policy
    for path in paths:
        network = load_advisor(Path(path)).policy
        print(f"== {path} against {table_path}")
        rng = np.random.default_rng(0)
        for v_own, v_int in PAIRS:
            n = 4000
            states = np.column_stack([rng.uniform(150, 500, n), np.pi - rng.uniform(-0.3, 0.3, n),
                                      rng.uniform(-0.3, 0.3, n), np.full(n, v_own), np.full(n, v_int)])
            states[:, 1] = (states[:, 1] + np.pi) % (2 * np.pi) - np.pi
            err = network.values(states, 0.0) - table.values(states, 0.0)
            print(f"own {v_own} / intruder {v_int} m/s: mean error {err.mean():+.2f}, mean |error| "
                  f"{np.abs(err).mean():.2f}, of the differences to STRAIGHT/none {np.abs(err - err[:, [STRAIGHT_NONE]]).mean():.2f}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
