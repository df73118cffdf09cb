"""A faster aircraft directly behind, noise-free (issue 26): the advisories a policy gives
and the closest approach, for own/intruder speeds 10/20, 12/20, 15/20 and 10/15 m/s from
1500 m behind on the same track.
Run: .venv/bin/python docs/results/overtaking/scripts/noise_free_behind.py [POLICY_FILE]
"""
import sys

import numpy as np

from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import default_weights_path, load_policy_file
from acas_dqn_ros.core.rollouts import simulate


def main(path: str) -> None:
    policy = load_policy_file(path)
    model, advisor = EncounterModel(policy.model_config), Advisor(policy)
    for v_own, v_int in ((10, 20), (12, 20), (15, 20), (10, 15)):
        start = np.array([[1500.0, np.pi, 0.0, v_own, v_int]])
        r = simulate(advisor, model, start, np.zeros((3, 1, 60)), record=True)
        codes = [ACTION_NAMES[a] for a in r.actions[:, 0]]
        first = next((t for t, a in enumerate(codes) if a != "COC"), None)
        at = "never" if first is None else f"{r.states[first, 0, 0]:.0f} m"
        print(f"own {v_own} / intruder {v_int} m/s: closest {r.min_separation_m[0]:.0f} m, first alert at {at}; "
              + " ".join("." if a == "COC" else a for a in codes[:30]))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(default_weights_path("coherent")))
