"""The fold's cost on the advisory cycle's path: Advisor.decide_fused_rows of 20 intruders (the
node's per-cycle call, rows as Python lists), the shipped network against the network before the
fold, alternately, best of 5 runs of 2,000 calls each.
Run: .venv/bin/python docs/results/miss_fold/scripts/cycle_cost.py NETWORK_BEFORE.pt
"""
import sys
import time
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import QNetworkPolicy, default_weights_path


def per_call_us(advisor: Advisor, rows: list, calls: int = 2000) -> float:
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(calls):
            advisor.decide_fused_rows(rows, INITIAL_MODE)
        best = min(best, (time.perf_counter() - start) / calls * 1e6)
    return best


def main(before: str) -> None:
    shipped = Advisor(QNetworkPolicy.from_file(default_weights_path("coherent")))
    earlier = Advisor(QNetworkPolicy.from_file(Path(before)))
    model = EncounterModel(shipped.model_config)
    states = model.random_states(20, np.random.default_rng(0))
    states[:, 0] = np.linspace(300.0, 2500.0, 20)  # every intruder inside the range gate
    rows = states.tolist()
    for _ in range(2):
        for name, advisor in (("before the fold", earlier), ("shipped (folded)", shipped)):
            print(f"{name}: decide_fused_rows of 20 intruders {per_call_us(advisor, rows):.0f} us per call")


if __name__ == "__main__":
    main(sys.argv[1])
