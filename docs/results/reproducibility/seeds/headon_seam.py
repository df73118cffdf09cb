"""Where a co-altitude head-on threat (own and intruder 15 m/s, bearing 0, COC/none, tau 0) first
gets an alert, by range, for the coherent table and for networks distilled from it, on both
sides of the relative-heading seam: psi = -pi (what core.model.wrap_angle gives for a heading
difference of 180 deg, the node's case) and psi = +pi, and 0.02 rad inside each side.
usage: python headon_seam.py NAME=WEIGHTS.pt ...   (the shipped bands beside each network)"""
import math
import sys

import numpy as np
from acas_dqn_ros.core.actions import ACTION_NAMES, COC
from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor
from acas_dqn_ros.core.policy import default_table_path, envelope_band_paths, load_policy_file, with_bands

policies = {"table": Advisor(load_policy_file(default_table_path("coherent")))}
for arg in sys.argv[1:]:
    name, path = arg.split("=", 1)
    policies[name] = Advisor(with_bands(load_policy_file(path, "dqn"), envelope_band_paths("coherent")))
ranges = np.arange(1400.0, 999.0, -2.0)
print(f"{'policy':<16}" + "".join(f"{label:>22}" for label in ("psi=-pi", "psi=-pi+0.02", "psi=+pi-0.02", "psi=+pi")))
for name, advisor in policies.items():
    cells = []
    for psi in (-math.pi, -math.pi + 0.02, math.pi - 0.02, math.pi):
        first = next(((r, code) for r in ranges
                      if (code := advisor.decide_fused(np.array([[r, 0.0, psi, 15.0, 15.0]]), INITIAL_MODE,
                                                       tau_s=np.array([0.0]))[0]) != COC), None)
        cells.append(f"{first[0]:.0f} m {ACTION_NAMES[first[1]]}" if first else "none by 1000 m")
    print(f"{name:<16}" + "".join(f"{c:>22}" for c in cells))
