"""A node process's end (common.run_node): on SIGINT it leaves the graph and exits 0; when
the DDS teardown hangs (Fast DDS 2.14 can deadlock deleting entities), the process still ends
within the teardown limit, terminated by the stop signal, and says why."""
from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest

from .conftest import ros_env

pytestmark = pytest.mark.ros

NODE = textwrap.dedent("""
    import sys, time
    from rclpy.node import Node
    from acas_dqn_ros.common import run_node

    class Probe(Node):
        def __init__(self):
            super().__init__("teardown_probe")
            self.told = False
            self.create_timer(0.05, self.tick)

        def tick(self):
            # said from a callback: the node is spinning (a SIGINT before that ends the
            # process before the node exists, and there is no teardown to test)
            if not self.told:
                self.told = True
                print("spinning", flush=True)

        def destroy_node(self):
            if sys.argv[1] == "hang":
                time.sleep(60.0)  # stands for a DDS deletion that never returns
            return super().destroy_node()

    sys.exit(run_node(Probe))
""")


def start(mode: str) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", NODE, mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=ros_env())
    assert proc.stdout.readline().strip() == "spinning"
    return proc


@pytest.mark.parametrize("mode", ["normal", "hang"])
def test_a_stopped_node_ends_cleanly_even_when_the_dds_teardown_hangs(mode):
    from acas_dqn_ros.common import TEARDOWN_LIMIT_S

    proc = start(mode)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    code = proc.wait(timeout=TEARDOWN_LIMIT_S + 5.0)
    elapsed = time.monotonic() - t0
    err = proc.stderr.read()
    if mode == "normal":
        assert code == 0 and "DDS teardown" not in err, err
        assert elapsed < TEARDOWN_LIMIT_S
    else:
        assert code == -signal.SIGINT, (code, err)
        assert TEARDOWN_LIMIT_S - 0.5 < elapsed < TEARDOWN_LIMIT_S + 4.0
        assert "DDS teardown still running" in err


def _orphan_segments() -> set[str]:
    """Fast DDS participant segments in /dev/shm that no live process owns (ports are reused;
    a segment whose `_el` lock someone holds belongs to a running participant, such as another
    suite's on this machine)."""
    from acas_dqn_ros.dds_shm import PREFIX, SHM_DIR

    held = set()
    for line in open("/proc/locks").read().splitlines():
        parts = line.split()
        if len(parts) >= 6 and parts[1] == "FLOCK":
            held.add(int(parts[5].split(":")[-1]))
    out = set()
    for p in SHM_DIR.iterdir():
        if p.name.startswith(PREFIX) and not p.name.startswith(PREFIX + "port") and not p.name.endswith("_el"):
            lock = p.with_name(p.name + "_el")
            try:
                if lock.stat().st_ino not in held:
                    out.add(p.name)
            except OSError:
                out.add(p.name)
    return out


@pytest.mark.parametrize("mode", ["normal", "hang"])
def test_a_node_process_leaves_no_shared_memory_behind(mode):
    """Its segment, its ports and their locks are gone once it has ended, also when the
    teardown watchdog had to end it."""
    from acas_dqn_ros.common import TEARDOWN_LIMIT_S
    from acas_dqn_ros.dds_shm import owned_files

    proc = start(mode)
    owned = owned_files(proc.pid)
    assert any(p.name.endswith("_el") and "port" not in p.name for p in owned), owned  # it had a segment
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=TEARDOWN_LIMIT_S + 5.0)
    deadline = time.monotonic() + 5.0  # the watchdog removes them just after the process is gone
    while any(p.exists() for p in owned) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert [p.name for p in owned if p.exists()] == []


def test_twenty_node_runs_leave_no_new_segment():
    before = _orphan_segments()
    for _ in range(10):  # two at a time, as a supervisor restarting nodes would
        procs = [start("normal"), start("normal")]
        for proc in procs:
            proc.send_signal(signal.SIGINT)
        assert [proc.wait(timeout=10.0) for proc in procs] == [0, 0]
    assert _orphan_segments() - before == set()


def test_an_aircraft_node_on_wall_time_with_a_sim_time_start_stops_saying_why(start_node):
    """`ros2 run acas_dqn_ros intruder_sim` on wall time used to fly every 5-s period since the
    encounter's 10 s start, 1.8e9 s ago, at 100 % CPU forever; it stops at once with what to do."""
    proc = start_node("intruder_sim", {"use_sim_time": False})
    proc.proc.wait(timeout=60)
    out = proc.output()
    assert proc.proc.returncode == 1 and "use_sim_time:=true" in out and "encounter_start_s:=0.0" in out, out
