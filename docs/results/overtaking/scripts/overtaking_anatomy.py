"""Where the overtaking NMACs are, and how many no advisory plan avoids.

On the evaluator's default conflict set (drone traffic, straight intruder), the overtaking
class's NMACs of COC and of each policy by closing speed and by start range; then the
encounters that no plan "bank b (+-10, +-20 deg) for k periods (0-10), then STRAIGHT" keeps out
of NMAC, noise-free and with each encounter's own noise known in hindsight (a floor under any
policy of these advisories that does not know the noise ahead).
Run: .venv/bin/python docs/results/overtaking/scripts/overtaking_anatomy.py N POLICY [POLICY ...]
(acas-eval's syntax for POLICY, A+B+C for a banded one)
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.encounter_sets import default_sets, make_encounter_set, world_model
from acas_dqn_ros.core.intruders import IntruderModel
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import CocPolicy
from acas_dqn_ros.core.rollouts import fly
from acas_dqn_ros.core.statistics import geometry_classes
from acas_trainer.evaluate_cli import load_advisor

NMAC_M = 152.4


def best_plan_separation(world, encounters, noisy: bool) -> np.ndarray:
    """Per encounter, the largest closest approach over the plans."""
    s0 = encounters.initial_states
    n = len(s0)
    best = np.zeros(n)
    zero = np.zeros(n)
    for bank in ("RIGHT_20", "RIGHT_10", "LEFT_10", "LEFT_20"):
        for k in range(11):
            s, closest = s0.copy(), np.full(n, np.inf)
            for t in range(encounters.n_steps):
                a = np.full(n, ACTION_NAMES.index(bank if t < k else "STRAIGHT"))
                z = encounters.noise[:, :, t] if noisy else (zero, zero, zero)
                s, _, r_sep, _ = world.transition(s, a, z[0], z[1], z[2])
                closest = np.minimum(closest, r_sep)
            best = np.maximum(best, closest)
    return best


def main(n: int, paths: list[str]) -> None:
    advisors = [load_advisor(Path(p)) for p in paths]
    model = EncounterModel(advisors[0].model_config)
    cfg = default_sets(n)[0]
    world = world_model(cfg, model)
    encounters = make_encounter_set(cfg, world)
    s0 = encounters.initial_states
    overtaking = geometry_classes(s0)["overtaking"]
    closing = np.hypot(s0[:, 4] * np.cos(s0[:, 2]) - s0[:, 3], s0[:, 4] * np.sin(s0[:, 2]))
    closest = {"COC": fly(Advisor(CocPolicy(model.config)), world, encounters, IntruderModel()).min_separation_m}
    for advisor in advisors:
        closest[advisor.name] = fly(advisor, world, encounters, IntruderModel()).min_separation_m
    print(f"{n} conflicts (drone traffic, straight intruder, the evaluator's defaults); overtaking: {overtaking.sum()}")
    print("overtaking NMACs by " + " | ".join(f"{i}: {name}" for i, name in enumerate(closest)))
    for label, values, edges in (("closing speed (m/s)", closing, [1, 2, 3, 5, 7, 9, 12, 20]),
                                 ("start range (m)", s0[:, 0], [150, 300, 500, 800, 1200, 3000])):
        print(f"  {label}")
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = overtaking & (values >= lo) & (values < hi)
            print(f"    {lo:5.0f}-{hi:<5.0f} {m.sum():6d} encounters: "
                  + " ".join(f"{(closest[k][m] < NMAC_M).sum():5d}" for k in closest))
    for noisy in (False, True):
        hopeless = best_plan_separation(world, encounters, noisy) < NMAC_M
        label = "with its own noise, known in hindsight" if noisy else "noise-free"
        coc = (closest["COC"][overtaking] < NMAC_M).sum()
        print(f"no plan avoids the NMAC, {label}: {hopeless.sum()} of {n} (overtaking {hopeless[overtaking].sum()}, "
              f"start under 300 m {(hopeless & (s0[:, 0] < 300)).sum()}); as an overtaking risk-ratio floor: "
              f"{hopeless[overtaking].sum() / coc:.4f} ({coc} COC NMACs)")


if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2:])
