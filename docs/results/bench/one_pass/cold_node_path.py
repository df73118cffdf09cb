"""The advisory node's path after 100 ms idle, in one process: 20 intruder states read from their bytes and
offered, the ownship's read and the cycle, the Advisory's bytes (p50 ms). usage: python cold_node_path.py [CYCLES]"""
import math, time, sys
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
own=[]
def omsg(now):
    m=AircraftState(); m.header.frame_id="map"; m.aircraft_id="ownship"; m.header.stamp.sec=int(now)
    m.ground_speed_mps=15.0
    return serialize_message(m)
rows=[]
for k in range(int(sys.argv[1]) if len(sys.argv)>1 else 150):
    now=t[0]; bufs=[msg(i,now) for i in range(N)]; ob=omsg(now)
    time.sleep(0.1)
    t0=time.perf_counter()
    for b in bufs: cycle.offer_intruder(read_state(b), now)
    t1=time.perf_counter()
    cycle.offer_ownship(read_state(ob), now)
    r=cycle.step(now)
    t2=time.perf_counter(); advisory_bytes(r, "map", "dqn:x", "max_sum"); t3=time.perf_counter()
    if k>20: rows.append((t1-t0,t2-t1,t3-t2,t3-t0))
    t[0]+=5.0
m=np.median(rows,axis=0)*1e3
print("cold: 20 reads+offers %.3f ms, ownship+cycle %.3f ms, bytes %.3f ms, total %.3f ms"%tuple(m))
