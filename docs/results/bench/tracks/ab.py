"""A/B of bench_ros.latency, old tree (before issue 24) vs this one, alternating, 20 intruders."""
import json, os, subprocess, sys
CODE = r'''
import json, rclpy
from acas_dqn_ros.tools import bench_ros as b
import acas_dqn_ros
rclpy.init()
out = {"pkg": acas_dqn_ros.__file__}
out["relay"] = b.latency(20, 300, 0.1, relay=True)
out["node_msgs"] = b.latency(20, 300, 0.1)
out["node_array"] = b.latency(20, 300, 0.1, array=True)
print("RESULT " + json.dumps(out))
'''
variants = {"new": None, "old": sys.argv[2]}
env0 = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="81")
rows = []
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
        rows.append({"variant": name, **d})
        f = lambda k, q: d[k][q]
        print(f"{name:4s} p50 node {f('node_msgs','p50_ms'):.2f} / array {f('node_array','p50_ms'):.2f}  relay "
              f"{f('relay','p50_ms'):.2f}  above the floor {f('node_msgs','p50_ms')-f('relay','p50_ms'):.2f} / "
              f"{f('node_array','p50_ms')-f('relay','p50_ms'):.2f};  p99 {f('node_msgs','p99_ms'):.2f} / "
              f"{f('node_array','p99_ms'):.2f}  ({d['pkg']})", flush=True)
if len(sys.argv) > 3:
    open(sys.argv[3], "w").write(json.dumps(rows, indent=1))
