"""A study (issue 26, the ridge from behind): a network that sees only one side of the
left/right mirror.

The encounter model is left/right symmetric: mirroring a state (bearing and relative heading
negated) mirrors its values (left and right modes swapped). Exactly behind (and exactly ahead)
the value of a turn is a kink: turning away from the intruder's side is good, toward it bad,
and the side flips on the axis. A network fitted over both sides rounds the kink off and holds
STRAIGHT there. Folded, the network is fitted only on bearings in [0, pi] (every drawn state
with a negative bearing is mirrored before the table is looked up) and answers a state with a
negative bearing as the mirror of its mirror image: the kink is then the fold itself, exact.

distill: `acas-distill` with its draws folded (the same config, recipe and seed).
  .venv/bin/python docs/results/mirror_fold/scripts/fold.py distill --config CONFIG --out RUN [acas-distill args]
eval: the folded network (flown folded) beside other policies as acas-eval flies them, on the
  co-altitude sets with the intruder's track seen 3 periods before.
  .venv/bin/python docs/results/mirror_fold/scripts/fold.py eval N SEED OUT.json FOLDED [POLICY ...]
behind: noise-free closest approach from directly behind, as docs/results/envelope/scripts/noise_free_behind.py
  flies it (own / intruder m/s: 10/20, 12/20, 15/30, 15/60).
  .venv/bin/python docs/results/mirror_fold/scripts/fold.py behind FOLDED [POLICY ...]
"""
import json
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import THETA
from acas_dqn_ros.core.advisor import MIRROR_MODE, Advisor
from acas_dqn_ros.core.network import kind_major_permutation, mirror_states
from acas_trainer import distill as distill_module


def negative_bearing(states: np.ndarray) -> np.ndarray:
    """The rows this fold mirrors: those with a negative bearing."""
    return states[:, THETA] < 0


def fold_states(states: np.ndarray, mirrored=negative_bearing) -> np.ndarray:
    """The rows that mirrored(states) marks mirrored (in place; core.network.mirror_states)."""
    return mirror_states(states, mirrored(states))


class Folded:
    """A network fitted on folded states, answering every state through the fold (values(...)
    and values_of_rows(...): the advisor's paths); mirrored: which rows the fold mirrors."""

    def __init__(self, policy, mirrored=negative_bearing, suffix: str = "+fold"):
        self.inner = policy
        self.mirrored = mirrored
        self.name = policy.name + suffix

    def __getattr__(self, item):
        return getattr(self.inner, item)

    def values(self, states, tau_s=None, kind_share=None):
        states = np.array(states, dtype=np.float64, copy=True)
        neg = self.mirrored(states)
        q = self.inner.values(fold_states(states, self.mirrored), tau_s, kind_share)
        q[neg] = q[neg][:, kind_major_permutation(MIRROR_MODE, q.shape[1] // len(MIRROR_MODE))]
        return q

    def values_of_rows(self, rows, tau_s=None, kind_share=None):
        return self.values(np.asarray(rows, dtype=np.float64), tau_s, kind_share)


def folded_advisor(path: str, mirrored=negative_bearing, suffix: str = "+fold") -> Advisor:
    from acas_trainer.evaluate_cli import load_advisor
    base = load_advisor(Path(path))
    advisor = Advisor(Folded(base.policy, mirrored, suffix))
    advisor.name = base.name + suffix
    return advisor


def run_distill(argv: list[str], mirrored=negative_bearing) -> int:
    """acas-distill with every draw folded by mirrored (the same config, recipe and seed)."""
    plain = distill_module.sample_states

    def folded_draws(*args, **kwargs):
        return fold_states(plain(*args, **kwargs), mirrored)

    distill_module.sample_states = folded_draws
    return distill_module.main(argv + ["--no-eval"])


def run_eval(n: int, seed: int, out: str, folded: str, others: list[str]) -> None:
    from acas_dqn_ros.core.encounter_sets import default_sets
    from acas_dqn_ros.core.evaluate import evaluate_policies, format_report
    from acas_dqn_ros.core.model import EncounterModel
    from acas_trainer.evaluate_cli import intruder_models, load_advisor
    advisors = [load_advisor(Path(p)) for p in others] + [folded_advisor(folded)]
    model = EncounterModel(advisors[0].model_config)
    intruders = intruder_models(["straight", "random_turn_10deg", "manoeuvre"])
    sets = default_sets(n, seed, flat=True, track_history_periods=3)
    report = evaluate_policies(advisors, model, sets, intruders)
    print(format_report(report))
    Path(out).write_text(json.dumps(report, indent=2))


def run_behind(folded: str, others: list[str]) -> None:
    sys.path.insert(0, str(Path(__file__).parents[2] / "envelope" / "scripts"))
    from acas_trainer.evaluate_cli import load_advisor
    from noise_free_behind import fly_behind
    for advisor in [load_advisor(Path(p)) for p in others] + [folded_advisor(folded)]:
        print(f"== {advisor.name}")
        fly_behind(advisor)


if __name__ == "__main__":
    command, rest = sys.argv[1], sys.argv[2:]
    if command == "distill":
        sys.exit(run_distill(rest))
    if command == "eval":
        run_eval(int(rest[0]), int(rest[1]), rest[2], rest[3], rest[4:])
    elif command == "behind":
        run_behind(rest[0], rest[1:])
    else:
        sys.exit(__doc__)
