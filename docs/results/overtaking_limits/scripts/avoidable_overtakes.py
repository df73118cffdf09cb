"""The overtaking NMACs a policy lets through that a simple plan avoids, and what the plan does
that the policy did not.

On the evaluator's default conflict set (drone traffic, straight intruder), every plan "bank b
(+-10, +-20 deg) for k periods (1-10), then STRAIGHT", started at period 0 or at the policy's
own first alert, is flown on each overtaking NMAC of the policy with the encounter's own noise
(known in hindsight; noise-free in brackets); the report: how many such NMACs some plan
avoids, the bank and length of the plan that keeps the most separation, and the policy's own
first alert and the banks it held.
Run: .venv/bin/python docs/results/overtaking_limits/scripts/avoidable_overtakes.py N POLICY [POLICY ...]
[--list] (--list: one line per NMAC, its start, the policy's first 14 advisories (c COC, S
STRAIGHT, l/L left 10/20, r/R right 10/20) and the best plan in hindsight and noise-free)
"""
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES, COC
from acas_dqn_ros.core.encounter_sets import default_sets, make_encounter_set, world_model
from acas_dqn_ros.core.intruders import IntruderModel
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.rollouts import fly
from acas_dqn_ros.core.statistics import geometry_classes
from acas_trainer.evaluate_cli import load_advisor

NMAC_M = 152.4
BANKS = ("RIGHT_20", "RIGHT_10", "LEFT_10", "LEFT_20")
STRAIGHT = ACTION_NAMES.index("STRAIGHT")
SHORT = {"STRAIGHT": "S", "COC": "c", "LEFT_10": "l", "LEFT_20": "L", "RIGHT_10": "r", "RIGHT_20": "R"}


def plan_separations(world, s0, noise, start, noisy: bool) -> np.ndarray:
    """(N, banks, k) closest approach of each plan that starts at period start (N,) per encounter:
    STRAIGHT before it (the policy's COC up to its first alert, flown with the alert's bank noise:
    an approximation), the bank for k periods, then STRAIGHT; noise (3, N, T)."""
    n, n_steps = len(s0), noise.shape[2]
    out = np.zeros((n, len(BANKS), 10))
    zero = np.zeros(n)
    for b, bank in enumerate(BANKS):
        for k in range(1, 11):
            s, closest = s0.copy(), np.full(n, np.inf)
            for t in range(n_steps):
                turning = (t >= start) & (t < start + k)
                a = np.where(turning, ACTION_NAMES.index(bank), STRAIGHT)
                z = noise[:, :, t] if noisy else (zero, zero, zero)
                s, _, r_sep, _ = world.transition(s, a, z[0], z[1], z[2])
                closest = np.minimum(closest, r_sep)
            out[:, b, k - 1] = closest
    return out


def main(n: int, paths: list[str], listing: bool = False) -> None:
    advisors = [load_advisor(Path(p)) for p in paths]
    model = EncounterModel(advisors[0].model_config)
    cfg = default_sets(n)[0]
    world = world_model(cfg, model)
    enc = make_encounter_set(cfg, world)
    overtaking = geometry_classes(enc.initial_states)["overtaking"]
    print(f"{n} conflicts (drone traffic, straight intruder, the evaluator's defaults); overtaking {overtaking.sum()}")
    for advisor in advisors:
        r = fly(advisor, world, enc, IntruderModel())
        idx = np.flatnonzero(overtaking & (r.min_separation_m < NMAC_M))
        acts = r.actions[:, idx]
        alerted = acts != COC
        first = np.where(alerted.any(axis=0), alerted.argmax(axis=0), -1)
        s0, noise = enc.initial_states[idx], enc.noise[:, idx]
        print(f"== {advisor.name}: {len(idx)} overtaking NMACs; start range median {np.median(s0[:, 0]):.0f} m; "
              f"first alert at period {dict(sorted(Counter(first.tolist()).items()))}")
        held = Counter(ACTION_NAMES[a] for col in acts.T for a in col[:8])
        print(f"   its advisories in the first 8 periods: {dict(held.most_common())}")
        best_plans = {}
        for label, start in (("from period 0", np.zeros(len(idx), dtype=int)),
                             ("from its first alert", np.maximum(first, 0))):
            for noisy in (True, False):
                sep = plan_separations(world, s0, noise, start, noisy)
                best_plans[label, noisy] = sep.reshape(len(idx), -1)
                best = sep.reshape(len(idx), -1).max(axis=1)
                arg = sep.reshape(len(idx), -1).argmax(axis=1)
                ok = best >= NMAC_M
                plans = Counter(f"{BANKS[a // 10]} x{a % 10 + 1}" for a in arg[ok])
                print(f"   plans {label}, {'own noise in hindsight' if noisy else 'noise-free'}: some plan avoids "
                      f"{ok.sum()} of {len(idx)}; the best ones: {dict(plans.most_common(6))}")
        if listing:
            for j, i in enumerate(idx):
                st = s0[j]
                line = "".join(SHORT[ACTION_NAMES[a]] for a in r.actions[:14, i])
                plans = []
                for noisy in (True, False):
                    sep = best_plans["from period 0", noisy][j]
                    a = int(sep.argmax())
                    plans.append(f"{BANKS[a // 10]} x{a % 10 + 1} {sep[a]:4.0f} m")
                print(f"   R {st[0]:4.0f} m, theta {np.degrees(st[1]):7.1f}, psi {np.degrees(st[2]):6.1f} deg, own "
                      f"{st[3]:4.1f} / intruder {st[4]:4.1f} m/s: closest {r.min_separation_m[i]:4.0f} m | {line} | "
                      f"best in hindsight {plans[0]}, noise-free {plans[1]}")


if __name__ == "__main__":
    args = [a for a in sys.argv[2:] if a != "--list"]
    main(int(sys.argv[1]), args, "--list" in sys.argv[2:])
