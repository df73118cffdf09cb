"""Across a policy's overtaking NMACs: is each of its decisions its own model's optimum, and does
that optimum buy a shorter time close with a higher P(NMAC)?

The policy's overtaking NMACs on the evaluator's default conflict set (drone traffic, straight
intruder) are flown again with their own noise, recorded. At every period of the first 8 in
which the aircraft are within 500 m, each advisory is scored by a Monte Carlo estimate of
taking it and then following the policy in the policy's own model (hold_mc.py's returns). The
report: how often the policy's choice is the Monte Carlo best (or within two standard errors
of it), and how often another advisory has a P(NMAC) at least 0.1 lower and a lower return
(the reward prefers the riskier advisory), with the terms of the return that decide it.
Run: .venv/bin/python docs/results/nmac_event/scripts/decisions_mc.py N POLICY [--draws D]
"""
import argparse
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES, NUM_ACTIONS
from acas_dqn_ros.core.encounter_sets import default_sets, make_encounter_set, world_model
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.rollouts import simulate
from acas_dqn_ros.core.statistics import geometry_classes
from acas_trainer.evaluate_cli import load_advisor

sys.path.insert(0, str(Path(__file__).parent))
from hold_mc import NMAC_M, returns  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("n", type=int)
    ap.add_argument("policy")
    ap.add_argument("--draws", type=int, default=1500)
    args = ap.parse_args()
    advisor = load_advisor(Path(args.policy))
    model = EncounterModel(advisor.model_config)
    cfg = default_sets(args.n)[0]
    world = world_model(cfg, model)
    enc = make_encounter_set(cfg, world)
    overtaking = geometry_classes(enc.initial_states)["overtaking"]
    r = simulate(advisor, world, enc.initial_states, enc.noise)
    idx = np.flatnonzero(overtaking & (r.min_separation_m < NMAC_M))
    rec = simulate(advisor, world, enc.initial_states[idx], enc.noise[:, idx], record=True)
    rng = np.random.default_rng(0)
    rows = []
    for j in range(len(idx)):
        for t in range(8):
            state, mode = rec.states[t, j], int(rec.modes[t, j])
            if state[0] > 500.0:
                continue
            chosen = int(rec.actions[t, j])
            scored = [returns(advisor, model, state, mode, a, args.draws, rng) for a in range(NUM_ACTIONS)]
            totals = np.array([sum(s[0].values()) for s in scored])
            p_nmac = np.array([s[1] for s in scored])
            rows.append((j, t, chosen, totals, p_nmac, scored))
    n = len(rows)
    best = sum(int(np.argmax(t)) == c for _, _, c, t, _, _ in rows)
    # two standard errors of a difference of two returns is about 0.2-0.3 here (see the per-row SE in hold_mc.py)
    near = sum(t[c] >= t.max() - 0.3 for _, _, c, t, _, _ in rows)
    safer = [(j, t, c, tot, p, s) for j, t, c, tot, p, s in rows if p.min() <= p[c] - 0.1]
    print(f"{advisor.name}: {len(idx)} overtaking NMACs of {args.n} conflicts; {n} decisions within 500 m in their "
          f"first 8 periods, each advisory scored by {args.draws} draws of the policy's own model")
    print(f"  the policy's choice is the Monte Carlo best in {best} of {n}, within 0.3 of it in {near}")
    print(f"  another advisory has a P(NMAC) at least 0.1 lower in {len(safer)} of {n}; the mean P(NMAC) of the "
          f"choice {np.mean([p[c] for _, _, c, _, p, _ in rows]):.2f}, of the safest advisory "
          f"{np.mean([p.min() for _, _, _, _, p, _ in rows]):.2f}")
    if safer:
        gaps = {k: [] for k in scored[0][0]}
        for _, _, c, tot, p, s in safer:
            a = int(np.argmin(p))
            for k in gaps:
                gaps[k].append(s[c][0][k] - s[a][0][k])
        lower = sum(tot[int(np.argmin(p))] < tot[c] for _, _, c, tot, p, _ in safer)
        print(f"  of those, the safer advisory has the lower return in {lower}; the choice's return minus the safer "
              f"one's, by term (mean): " + ", ".join(f"{k} {np.mean(v):+.2f}" for k, v in gaps.items()))
    for period in range(8):
        at = [(c, tot, p) for _, t, c, tot, p, _ in rows if t == period]
        if at:
            print(f"  period {period}: {len(at)} decisions; P(NMAC) of the choice {np.mean([p[c] for c, _, p in at]):.2f}, "
                  f"of the safest advisory {np.mean([p.min() for _, _, p in at]):.2f}, of the riskiest "
                  f"{np.mean([p.max() for _, _, p in at]):.2f}; the choice the Monte Carlo best in "
                  f"{sum(int(np.argmax(tot)) == c for c, tot, _ in at)}")
    for j, t, c, tot, p, _ in rows[:60]:
        a = int(np.argmin(p))
        print(f"  NMAC {j:2d} period {t}: chose {ACTION_NAMES[c]:8s} return {tot[c]:7.2f} P(NMAC) {p[c]:.2f} | MC best "
              f"{ACTION_NAMES[int(np.argmax(tot))]:8s} {tot.max():7.2f} | safest {ACTION_NAMES[a]:8s} {tot[a]:7.2f} "
              f"P(NMAC) {p[a]:.2f}")


if __name__ == "__main__":
    main()
