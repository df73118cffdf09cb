"""A/B pairs over DDS: the relay floor, the advisory node of a commit before and the node now,
each driven by this tree's bench_ros.latency (20 intruders, one message each and one array).
usage: python ab.py CYCLES PAIRS BEFORE_PKG_DIR  (BEFORE_PKG_DIR: the acas_dqn_ros/ folder of a
`git worktree add` of the commit before, its band tables linked in)"""
import sys, os, subprocess, rclpy, json
import acas_dqn_ros.tools.bench_ros as b
orig = subprocess.Popen
which = {"path": None}
def pop(cmd, **kw):
    env = dict(os.environ)
    if which["path"]: env["PYTHONPATH"] = which["path"]
    return orig(cmd, env=env, **kw)
b.subprocess.Popen = pop
rclpy.init()
cycles = int(sys.argv[1])
rows = []
for rep in range(int(sys.argv[2])):
    for label, path, kw in [("relay", None, dict(relay=True)),
                            ("before msgs", sys.argv[3], {}), ("now msgs", None, {}),
                            ("before array", sys.argv[3], dict(array=True)), ("now array", None, dict(array=True))]:
        which["path"] = path or os.environ.get("PYTHONPATH")
        r = b.latency(20, cycles, 0.1, "events", **kw); r["label"] = label; r["pair"] = rep + 1
        print(json.dumps(r), flush=True); rows.append(r)
rclpy.shutdown()
