"""A faster aircraft directly behind, noise-free (issue 26's targets): the closest approach and
the first alert for own/intruder speeds 10/20, 12/20, 15/30 and 15/60 m/s, from 80 s of closure
behind (at most the policy's range) on the same track.
Run: .venv/bin/python docs/results/envelope/scripts/noise_free_behind.py [POLICY[+BAND...]] ...
(acas-eval's syntax; default: the node's default, the network with its two band tables)
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.rollouts import simulate
from acas_trainer.evaluate_cli import load_advisor

W = "acas_dqn_ros/acas_dqn_ros/weights/"
DEFAULT = f"{W}acas_dqn_coherent.pt+{W}score_table_coherent_slow.npz+{W}score_table_coherent_fast.npz"


def fly_behind(advisor) -> None:
    """Print the four cases for one advisor (any Advisor: a wrapped policy too)."""
    model = EncounterModel(advisor.model_config)
    for v_own, v_int in ((10, 20), (12, 20), (15, 30), (15, 60)):
        v = np.array([v_int])
        start_m = float(min(80.0 * (v_int - v_own), advisor.policy.range_max_m_of(
            np.array([[0, 0, 0, v_own, v_int]]))[0] if hasattr(advisor.policy, "range_max_m_of")
            else advisor.range_max_m) - 1.0)
        start = np.array([[start_m, np.pi, 0.0, v_own, v[0]]])
        # a policy with a belief over the intruder's kind: from its prior (a track first seen
        # at the start), and with the track seen flying straight for 3 periods before
        starts = [("", None)]
        belief = advisor.kind_belief
        if belief is not None:
            share = belief.after_periods(np.zeros((1, 3)), v)
            starts.append((f" (seen 3 periods before: belief {share[0]:.2f})", share))
        for label, share in starts:
            r = simulate(advisor, model, start, np.zeros((3, 1, 60)), record=True, initial_kind_share=share)
            codes = [ACTION_NAMES[a] for a in r.actions[:, 0]]
            first = next((t for t, a in enumerate(codes) if a != "COC"), None)
            at = "never" if first is None else f"{r.states[first, 0, 0]:.0f} m"
            print(f"own {v_own} / intruder {v_int} m/s from {start_m:.0f} m{label}: closest "
                  f"{r.min_separation_m[0]:.0f} m, first alert at {at}; "
                  + " ".join("." if a == "COC" else a for a in codes[:30]))


def main(paths: list[str]) -> None:
    for path in paths:
        print(f"== {path}")
        fly_behind(load_advisor(Path(path)))


if __name__ == "__main__":
    main(sys.argv[1:] or [DEFAULT])
