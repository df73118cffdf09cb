"""`colcon test` for the node package: the installed advisory node starts with the shipped
policy, says it is ready, and stops cleanly on SIGINT (DDS on loopback, a domain of its own)."""
import os
import signal
import subprocess
import sys
import time


def test_advisory_node_starts_and_stops_cleanly(tmp_path):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_DOMAIN_ID=os.environ.get("ACAS_COLCON_TEST_DOMAIN_ID", "81"))
    log = tmp_path / "advisory_node.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "acas_dqn_ros.nodes.advisory_node", "--ros-args",
                                 "-p", "use_sim_time:=false"], stdout=fh, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.monotonic() + 60
        while "advisory node ready" not in log.read_text():
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.1)  # polling the node's log file
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0, log.read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "acas_dqn_coherent.pt" in log.read_text()
