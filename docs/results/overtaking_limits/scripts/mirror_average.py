"""A study: a policy's values averaged with its mirror image, Q(s) = (Q(s) + P Q(m(s))) / 2,
with m the left/right mirror (bearing and relative heading negated) and P the mirror of the
outputs (left and right modes swapped). The table is left/right symmetric; a fitted network is
so only approximately, and from behind its LEFT/RIGHT crossing off the axis turns it toward
the intruder's side. Flown as acas-eval flies policies (a policy over the intruder's kind
keeps its belief), beside the policy as it is, on the co-altitude sets.
Run: .venv/bin/python docs/results/overtaking_limits/scripts/mirror_average.py POLICY N SEED OUT.json
"""
import json
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import PSI, THETA
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.encounter_sets import default_sets
from acas_dqn_ros.core.evaluate import evaluate_policies, format_report
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.evaluate_cli import intruder_models, load_advisor
from acas_dqn_ros.core.advisor import MIRROR_MODE


class MirrorAveraged:
    """policy with its values averaged over the left/right mirror (values(...) only: the
    advisor's batch path, which the evaluator flies)."""

    def __init__(self, policy):
        self.inner = policy
        self.name = policy.name + "+mirror"

    def __getattr__(self, item):  # everything but the values is the policy's own
        return getattr(self.inner, item)

    def values(self, states, tau_s=None, kind_share=None):
        mirrored = np.array(states, dtype=np.float64, copy=True)
        mirrored[:, THETA] *= -1.0
        mirrored[:, PSI] *= -1.0
        q = self.inner.values(states, tau_s, kind_share)
        qm = self.inner.values(mirrored, tau_s, kind_share)
        return 0.5 * (q + qm[:, MIRROR_MODE])

    def values_of_rows(self, rows, tau_s=None, kind_share=None):
        return self.values(np.asarray(rows, dtype=np.float64), tau_s, kind_share)


def main(path: str, n: int, seed: int, out: str) -> None:
    base = load_advisor(Path(path))
    mirrored = Advisor(MirrorAveraged(base.policy))
    mirrored.name = base.name + "+mirror"
    model = EncounterModel(base.model_config)
    intruders = intruder_models(["straight", "random_turn_10deg", "manoeuvre"])
    sets = default_sets(n, seed, flat=True, track_history_periods=3)
    report = evaluate_policies([base, mirrored], model, sets, intruders)
    print(format_report(report))
    Path(out).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4])
