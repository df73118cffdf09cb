"""Is a policy's choice from behind its own model's optimum, and which term of the reward makes it?

An encounter (R m, theta deg, psi deg, own m/s, intruder m/s) is flown noise-free by the policy
(a score table or a network, co-altitude). At each period, for every advisory: the policy's Q
and a Monte Carlo estimate of taking that advisory and then following the policy in the
policy's own model (its pilot and speed noise; the intruder as the model believes, straight
unless it turns), with the return split into its terms: the wide separation penalty
(r_min_m), the pointed NMAC term, the bank and alert penalties, the coherence rewards; and
P(NMAC), the mean closest approach and the expected number of periods inside 152.4 m.
Run: .venv/bin/python docs/results/nmac_event/scripts/hold_mc.py POLICY R,THETA,PSI,V_OWN,V_INT
[--periods K] [--draws N]
"""
import argparse
import dataclasses
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES, NUM_ACTIONS
from acas_dqn_ros.core.advisor import INITIAL_MODE, MODE_NAMES, NEXT_MODE
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.evaluate_cli import load_advisor

NMAC_M = 152.4
HORIZON = 40
GAMMA = 0.97


def returns(advisor, model, state, mode, first, n, rng):
    """Mean of each term of the discounted return, P(NMAC), mean closest approach, E[periods < NMAC]."""
    c = model.config
    # the reward's own terms: the wide penalty is the model's with the pointed NMAC term off
    wide_only = EncounterModel(dataclasses.replace(c, nmac_penalty=0.0))
    s, m = np.tile(state, (n, 1)), np.full(n, mode)
    alive, disc = np.ones(n, bool), 1.0
    terms = dict.fromkeys(("wide", "nmac_term", "action", "coherence"), 0.0)
    closest, inside = np.full(n, np.inf), np.zeros(n)
    for t in range(HORIZON):
        a = np.full(n, first) if t == 0 else advisor.decide(s, m, with_q=False)[0]
        z = rng.standard_normal((3, n))
        bank = model.sample_intruder_bank(rng, (n,)) if c.intruder_turns else 0.0
        s_next, _, r_sep, terminal = model.transition(s, a, z[0], z[1], z[2], bank)
        w = disc * alive
        wide = wide_only.separation_reward(r_sep)
        pointed = model.separation_reward(r_sep) - wide
        terms["wide"] += np.mean(w * wide)
        terms["nmac_term"] += np.mean(w * pointed)
        terms["action"] += np.mean(w * model.action_reward(a))
        terms["coherence"] += np.mean(w * advisor.space.rewards[m, a])
        closest = np.where(alive, np.minimum(closest, r_sep), closest)
        inside += alive * (r_sep < NMAC_M)
        m, s, disc = NEXT_MODE[m, a], s_next, disc * GAMMA
        alive &= ~terminal
    return terms, float(np.mean(closest < NMAC_M)), float(np.mean(closest)), float(np.mean(inside))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("policy")
    ap.add_argument("state", help="R_m,theta_deg,psi_deg,v_own_mps,v_int_mps")
    ap.add_argument("--periods", type=int, default=6)
    ap.add_argument("--draws", type=int, default=4000)
    args = ap.parse_args()
    advisor = load_advisor(Path(args.policy))
    model = EncounterModel(advisor.model_config)
    state = np.array([float(x) for x in args.state.split(",")])
    state[1:3] = np.radians(state[1:3])
    rng = np.random.default_rng(0)
    mode, zero = INITIAL_MODE, np.zeros(1)
    print(f"{advisor.name}: {args.state}, noise-free; MC {args.draws} draws of the policy's model per advisory, "
          f"{HORIZON} periods, gamma {GAMMA}")
    for t in range(args.periods):
        codes, next_modes, q = advisor.decide(state[None], np.array([mode]))
        print(f"period {t}: R {state[0]:.0f} m, theta {np.degrees(state[1]):.1f}, psi {np.degrees(state[2]):.1f} deg, "
              f"mode {MODE_NAMES[mode]}; the policy chooses {ACTION_NAMES[codes[0]]}")
        mc = []
        for a in range(NUM_ACTIONS):
            terms, p_nmac, mean_closest, periods_in = returns(advisor, model, state, mode, a, args.draws, rng)
            total = sum(terms.values())
            mc.append(total)
            print(f"  {ACTION_NAMES[a]:9s} Q {q[0, a]:7.2f} | MC {total:7.2f} = " + " + ".join(
                f"{k} {v:.2f}" for k, v in terms.items())
                + f" | P(NMAC) {p_nmac:.2f}, closest {mean_closest:.0f} m, periods < 152.4 m {periods_in:.2f}")
        print(f"  best by Q {ACTION_NAMES[int(np.argmax(q[0]))]}, by MC {ACTION_NAMES[int(np.argmax(mc))]}")
        state = model.transition(state[None], codes, zero, zero, zero)[0][0]
        mode = int(next_modes[0])


if __name__ == "__main__":
    main()
