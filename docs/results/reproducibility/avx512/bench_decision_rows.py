"""The advisory cycle's decision rows before (math.atan2 per track) and after (one np.arctan2 call): us per call.
Run: .venv/bin/python docs/results/reproducibility/avx512/bench_decision_rows.py
"""
import time, math
import numpy as np
from acas_dqn_ros.core.world import Kinematics, decision_rows_at as after
from acas_dqn_ros.core.model import wrap_angle_one

def before(own, intruders, t_s, positions=None):  # the function as it was at HEAD~2
    ox, oy, oz = own.position_at(t_s)
    oh, ov, own_known = own.heading_rad, own.speed_mps, own.altitude_known
    rows, dxs, dys, h, vz_int = [], [], [], [], []
    nan, atan2 = math.nan, math.atan2
    for i, (x, y, z) in zip(intruders, positions or [i.position_at(t_s) for i in intruders]):
        dx, dy = x - ox, y - oy
        dxs.append(dx); dys.append(dy)
        rows.append([0.0, wrap_angle_one(atan2(dy, dx) - oh), wrap_angle_one(i.heading_rad - oh), ov, i.speed_mps])
        known = i.altitude_known
        h.append(z - oz if known and own_known else nan)
        vz_int.append(i.vz_mps if known else 0.0)
    if rows:
        for row, r in zip(rows, np.hypot(dxs, dys).tolist()):
            row[0] = r
    return rows, h, (own.vz_mps if own_known else 0.0), vz_int

rng = np.random.default_rng(0)
own = Kinematics(10.0, 0.0, 0.0, 0.0, 15.0)
for n in (1, 20):
    intruders = [Kinematics(10.0, *rng.uniform(-3000, 3000, 2), rng.uniform(-3, 3), 15.0) for _ in range(n)]
    for name, f in (("before", before), ("after", after)) * 2:
        t0 = time.perf_counter()
        for _ in range(20000):
            f(own, intruders, 10.4)
        print(f"{n:3d} tracks {name:6s} {(time.perf_counter() - t0) / 20000 * 1e6:6.1f} us")
