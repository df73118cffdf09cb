"""What the encounter model believes about an aircraft overtaking from behind (issue 26).

Own 10 m/s, intruder 20 m/s directly behind on the same track; 20,000 Monte Carlo draws of
the model's own dynamics (pilot bank noise, speed noise and, per belief, the intruder's
random bank) for fixed advisory plans: P(NMAC) over 30 periods and the discounted return.
Run: .venv/bin/python docs/results/overtaking/scripts/belief_mc.py
"""
import dataclasses

import numpy as np

from acas_dqn_ros.core.actions import ACTION_NAMES, COC, STRAIGHT
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import default_weights_path, load_policy_file

LEFT_20, LEFT_10 = ACTION_NAMES.index("LEFT_20"), ACTION_NAMES.index("LEFT_10")
PLANS = {"COC": [COC] * 30, "STRAIGHT": [STRAIGHT] * 30, "LEFT_20 once, then STRAIGHT": [LEFT_20] + [STRAIGHT] * 29,
         "LEFT_10 once, then STRAIGHT": [LEFT_10] + [STRAIGHT] * 29,
         "LEFT_10 twice, then STRAIGHT": [LEFT_10] * 2 + [STRAIGHT] * 28}
N = 20_000


def main() -> None:
    base = load_policy_file(default_weights_path("coherent")).model_config
    rng = np.random.default_rng(0)
    for label, cfg in (("belief sd 10 deg (shipped)", base),
                       ("belief sd 5 deg", dataclasses.replace(base, intruder_bank_noise_deg=5.0)),
                       ("straight intruder", dataclasses.replace(base, intruder_bank_noise_deg=0.0))):
        model = EncounterModel(cfg)
        for r0 in (1000.0, 650.0, 400.0):
            row = []
            for name, plan in PLANS.items():
                s = np.tile([r0, np.pi - 0.01, 0.0, 10.0, 20.0], (N, 1))
                sep, ret, disc = np.full(N, np.inf), np.zeros(N), 1.0
                for a in plan:
                    z = rng.standard_normal((3, N))
                    bank = model.sample_intruder_bank(rng, (N,)) if cfg.intruder_turns else 0.0
                    s, reward, r_sep, _ = model.transition(s, np.full(N, a), z[0], z[1], z[2], bank)
                    sep, ret, disc = np.minimum(sep, r_sep), ret + disc * reward, disc * 0.97
                row.append(f"{name}: P(NMAC) {np.mean(sep < cfg.nmac_m):.3f}, return {ret.mean():.2f}")
            print(f"{label}, {r0:.0f} m behind: " + "; ".join(row))


if __name__ == "__main__":
    main()
