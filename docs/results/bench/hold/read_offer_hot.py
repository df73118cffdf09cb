"""20 intruder states read from their bytes and offered to the cycle, and the Advisory written
as bytes, hot in one process (p50 over 500 cycles). usage: python read_offer_hot.py"""
import math, time
import numpy as np
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.cycle import AdvisoryCycle, CycleLimits, StateReport
from acas_dqn_ros.core.policy import default_policy_path, envelope_band_paths, load_policy_file, with_bands
from acas_dqn_ros.core.timing import PeriodClock
from acas_dqn_ros.wire import advisory_bytes, read_state
from rclpy.serialization import serialize_message
from acas_msgs_py.msg import AircraftState
main = load_policy_file(default_policy_path("dqn", "coherent"), "dqn")
cycle = AdvisoryCycle(Advisor(with_bands(main, envelope_band_paths("coherent"))), PeriodClock(main.model_config.dt_s), CycleLimits())
N=20; t=[10.0]
rng=np.random.default_rng(0); xy=rng.uniform(-2500,2500,(N,2)); hd=rng.uniform(-math.pi,math.pi,N)
def msg(i, now):
    m=AircraftState(); m.header.frame_id="map"; m.aircraft_id=f"intruder_{i}"; m.header.stamp.sec=int(now)
    m.position.x=xy[i,0]; m.position.y=xy[i,1]; m.heading_rad=hd[i]; m.ground_speed_mps=15.0
    return serialize_message(m)
to=[];tb=[]
for k in range(600):
    now=t[0]; bufs=[msg(i,now) for i in range(N)]
    t0=time.perf_counter()
    for b in bufs: cycle.offer_intruder(read_state(b), now)
    t1=time.perf_counter()
    cycle.offer_ownship(StateReport("ownship", now, "map", 0.0, 0.0, 0.0, 15.0), now)
    r=cycle.step(now)
    t2=time.perf_counter(); advisory_bytes(r, "map", "dqn:x", "max_sum"); t3=time.perf_counter()
    if k>100: to.append(t1-t0); tb.append(t3-t2)
    t[0]+=5.0
print(f"20 reads+offers {np.median(to)*1e6:.1f} us, advisory_bytes {np.median(tb)*1e6:.1f} us")
import timeit
rep=[read_state(msg(i, t[0])) for i in range(N)]
now=t[0]
def offers():
    for r in rep: cycle.offer_intruder(r, now)
