"""The node's own time per callback over DDS: bench_ros.latency with the node started through
node_timed.py (its callbacks wrapped in perf_counter; p50/p99 ms written at exit).
usage: python timed_bench.py CYCLES"""
import sys, subprocess, rclpy, os, json
from pathlib import Path
import acas_dqn_ros.tools.bench_ros as b
orig = subprocess.Popen
def pop(cmd, **kw):
    if "--relay" not in cmd:
        cmd = [cmd[0], str(Path(__file__).with_name("node_timed.py"))] + cmd[3:]
    return orig(cmd, **kw)
b.subprocess.Popen = pop
rclpy.init()
for arr in (False, True):
    os.environ["NODE_TIMES"] = f"/tmp/node_times_{arr}.json"
    print(b.latency(20, int(sys.argv[1]), 0.1, "events", array=arr), flush=True)
    print(open(os.environ["NODE_TIMES"]).read())
rclpy.shutdown()
