"""advisory_node with its callbacks, its cycle and its publish timed (for timed_bench.py)."""
import sys, time, atexit, json, os
from acas_dqn_ros.nodes import advisory_node as an
rec = {"step_run": [], "publish": [], "bytes": [], "own": [], "arr": [], "int": [], "timer": [], "gap_arr_own": []}
last = {"arr_end": None}
A = an.AdvisoryAdapter
o_own, o_arr, o_int, o_try = A._on_ownship, A._on_array, A._on_intruder, A._try_cycle
def own(self, d):
    t = time.perf_counter()
    if last["arr_end"] is not None: rec["gap_arr_own"].append(t - last["arr_end"]); last["arr_end"] = None
    o_own(self, d); rec["own"].append(time.perf_counter() - t)
def arr(self, d):
    t = time.perf_counter(); o_arr(self, d); e = time.perf_counter(); rec["arr"].append(e - t); last["arr_end"] = e
def intr(self, d):
    t = time.perf_counter(); o_int(self, d); e = time.perf_counter(); rec["int"].append(e - t); last["arr_end"] = e
A._on_ownship, A._on_array, A._on_intruder = own, arr, intr
from acas_dqn_ros.core import cycle as C
o_step = C.AdvisoryCycle.step
def step(self, now):
    t = time.perf_counter(); r = o_step(self, now)
    if r is not None: rec["step_run"].append(time.perf_counter() - t)
    return r
C.AdvisoryCycle.step = step
o_ab = an.advisory_bytes
def ab(*a):
    t = time.perf_counter(); r = o_ab(*a); rec["bytes"].append(time.perf_counter() - t); return r
an.advisory_bytes = ab
o_cfg = A._configure
def cfg(self, cp):
    o_cfg(self, cp)
    pub = self.pub; o_pub = pub.publish
    def p(m):
        t = time.perf_counter(); o_pub(m); rec["publish"].append(time.perf_counter() - t)
    pub.publish = p
A._configure = cfg
import numpy as np
def dump():
    with open(os.environ["NODE_TIMES"], "w") as f:
        json.dump({k: [round(float(np.percentile(v, 50))*1e3, 3), round(float(np.percentile(v, 99))*1e3, 3), len(v)] for k, v in rec.items() if v}, f)
orig_exit = os._exit
def ex(code):
    dump(); orig_exit(code)
os._exit = ex
sys.argv = ["advisory_node"] + sys.argv[1:]
an.main()
