# the old tree: git worktree add /tmp/oldtree f815ec9; run from the repository venv: python ab.py 2
"""Alternating A/B of bench_ros.latency: node vs relay, 20 intruders, one message each and array."""
import json, os, subprocess, sys
CODE = r'''
import json, rclpy
from acas_dqn_ros.tools import bench_ros as b
import acas_dqn_ros, acas_dqn_ros.core.policy as p
rclpy.init()
out = {"pkg": acas_dqn_ros.__file__, "weights": str(p.default_policy_path())}
out["relay"] = b.latency(20, 300, 0.1, relay=True)["p50_ms"]
out["node_msgs"] = b.latency(20, 300, 0.1)["p50_ms"]
out["node_array"] = b.latency(20, 300, 0.1, array=True)["p50_ms"]
print("RESULT " + json.dumps(out))
'''
variants = {"new": None, "old": "/tmp/oldtree/acas_dqn_ros"}
env0 = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="78")
for rnd in range(int(sys.argv[1])):
    for name in (("new", "old") if rnd % 2 == 0 else ("old", "new")):
        env = dict(env0)
        if variants[name]:
            env["PYTHONPATH"] = variants[name]
        r = subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True, text=True)
        line = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")]
        if not line:
            print(name, "FAILED", r.stderr[-2000:]); continue
        d = json.loads(line[0][7:])
        print(f"{name:4s} node {d['node_msgs']:.2f} / array {d['node_array']:.2f}  relay {d['relay']:.2f}  "
              f"overhead {d['node_msgs']-d['relay']:.2f} / {d['node_array']-d['relay']:.2f}   ({d['pkg']}, {d['weights'].rsplit('/',1)[-1]})", flush=True)
