"""Where a cycle's time goes, hot and after 100 ms idle, in one process: the shipped default (network + bands)
against 20 drone-band intruders; p50 ms of each part (nested parts indented). usage: python cycle_phases.py"""
import math, sys, time
import numpy as np
from acas_dqn_ros.core import cycle as C, advisor as A, world as W, policy as P
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.cycle import AdvisoryCycle, CycleLimits, StateReport
from acas_dqn_ros.core.policy import default_policy_path, envelope_band_paths, load_policy_file, with_bands
from acas_dqn_ros.core.timing import PeriodClock
N=20
main = load_policy_file(default_policy_path("dqn", "coherent"), "dqn")
print([ (l.weight.shape) for l in main.network.linear_layers()])
adv=Advisor(with_bands(main, envelope_band_paths("coherent")))
cycle = AdvisoryCycle(adv, PeriodClock(main.model_config.dt_s), CycleLimits())
acc={}
def wrap(obj, name, label):
    f=getattr(obj,name)
    def g(*a,**k):
        t0=time.perf_counter(); r=f(*a,**k); acc[label]=acc.get(label,0)+time.perf_counter()-t0; return r
    setattr(obj,name,g)
wrap(cycle,'_statuses','statuses')
wrap(C,'decision_rows_at','decision_rows')
wrap(adv,'tau_s','tau')
wrap(adv,'decide_fused_rows','decide_fused_rows')
wrap(adv,'_row_values','  _row_values')
wrap(main,'_small_batch_values','    network')
wrap(cycle,'run','run')
t=[10.0]
def feed_and_step(idle):
    now=t[0]
    cycle.offer_ownship(StateReport("ownship", now, "map", 0.0, 0.0, 0.0, 15.0), now)
    for i in range(N):
        a = 2 * math.pi * i / N
        cycle.offer_intruder(StateReport(f"intruder_{i}", now, "map", 2000 * math.cos(a), 2000 * math.sin(a), a + math.pi, 15.0), now)
    if idle: time.sleep(0.1)
    acc.clear()
    t0=time.perf_counter(); r=cycle.step(now); tot=time.perf_counter()-t0
    t[0]+=5.0
    return tot, dict(acc)
for idle in (False, True, False, True):
    rows=[feed_and_step(idle) for _ in range(80)][20:]
    print("idle" if idle else "hot", "step p50 %.3f ms"%(np.median([r[0] for r in rows])*1e3))
    for k in rows[0][1]:
        print("   %-20s %.3f"%(k, np.median([r[1][k] for r in rows])*1e3))
