"""Fixtures for tests over real DDS: separate node processes, loopback discovery, a domain
of the suite's own (tests/conftest.py), and an rclpy node in the test process."""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros


def ros_env(**extra) -> dict:
    env = os.environ.copy()
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # as in an activated venv: `ros2 run`'s executables start with `#!/usr/bin/env python3`
    env["PATH"] = str(Path(sys.prefix) / "bin") + os.pathsep + env.get("PATH", "")
    env.update({k: str(v) for k, v in extra.items()})
    return env


def yaml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return "'" + value + "'"
    return str(value)


class NodeProcess:
    """One node as a separate process; stop() sends SIGINT and returns the exit code."""

    def __init__(self, name: str, params: dict | None = None, log_dir: Path | None = None, module: str | None = None,
                 namespace: str = ""):
        self.name = name
        cmd = [sys.executable, "-m", module or f"acas_dqn_ros.nodes.{name}", "--ros-args"]
        for key, value in (params or {}).items():
            cmd += ["-p", f"{key}:={yaml_value(value)}"]
        if namespace:
            cmd += ["-r", f"__ns:={namespace}"]
        self.log_path = (log_dir or Path("/tmp")) / f"{name}-{os.getpid()}-{time.monotonic_ns()}.log"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT, env=ros_env())

    def alive(self) -> bool:
        return self.proc.poll() is None

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text()

    def stop(self, timeout: float = 10.0) -> int:
        from acas_dqn_ros.common import stop_process

        code = stop_process(self.proc, timeout)
        self._log.close()
        return code

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait()
        self._log.close()


@pytest.fixture
def start_node(tmp_path):
    started: list[NodeProcess] = []

    def start(name, params=None, module=None, namespace=""):
        proc = NodeProcess(name, params, tmp_path, module, namespace)
        started.append(proc)
        return proc

    yield start
    for p in started:
        if p.proc.poll() is None:
            p.stop()


@pytest.fixture(scope="module")
def rclpy_context():
    import rclpy
    from rclpy.context import Context

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


def spinning_node(name: str, context):
    """An rclpy node with its own executor and `node.spin_until(predicate, timeout)`."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    node = rclpy.create_node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_until(predicate, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
            if predicate():
                return True
        return predicate()

    node.spin_until = spin_until
    return node, executor


@pytest.fixture
def test_node(rclpy_context):

    node, executor = spinning_node(f"acas_test_{os.getpid()}_{time.monotonic_ns() % 100000}", rclpy_context)
    yield node
    executor.remove_node(node)
    node.destroy_node()


class StateFeeder:
    """Feeds an advisory node in namespace `ns` with states stamped now, from the test's
    rclpy node at rate_hz: the ownship at the origin heading east, intruder_1 ahead on a
    reciprocal course. Either stream can be switched off (`feed_ownship`, `feed_intruder`)."""

    OWNSHIP = ("ownship", 0.0, 0.0, 0.0)
    INTRUDER = ("intruder_1", 1200.0, 100.0, math.pi)

    def __init__(self, node, ns: str, rate_hz: float = 20.0, feed_ownship: bool = True, feed_intruder: bool = True):
        from acas_dqn_ros import topics
        from acas_dqn_ros.qos import STATE_QOS

        from acas_msgs_py.msg import AircraftState

        self.node, self.ns, self.AircraftState = node, ns, AircraftState
        self.pub_own = node.create_publisher(AircraftState, f"{ns}/{topics.OWNSHIP_STATE}", STATE_QOS)
        self.pub_int = node.create_publisher(AircraftState, f"{ns}/{topics.INTRUDER_STATES}", STATE_QOS)
        self.feed_ownship, self.feed_intruder = feed_ownship, feed_intruder
        self.timer = node.create_timer(1.0 / rate_hz, self.feed)

    def now_s(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def state(self, aircraft_id="ownship", x=0.0, y=0.0, heading=0.0, speed=15.0, stamp_s=None, frame="map"):
        msg = self.AircraftState()
        t = self.now_s() if stamp_s is None else stamp_s
        msg.header.stamp.sec = int(math.floor(t))
        msg.header.stamp.nanosec = min(int((t - math.floor(t)) * 1e9), 999_999_999)
        msg.header.frame_id = frame
        msg.aircraft_id = aircraft_id
        msg.position.x, msg.position.y = float(x), float(y)
        msg.heading_rad, msg.ground_speed_mps = float(heading), float(speed)
        return msg

    def connected(self) -> bool:
        """Both state publishers are matched with the node's subscriptions."""
        return self.pub_own.get_subscription_count() >= 1 and self.pub_int.get_subscription_count() >= 1

    def feed(self) -> None:
        if self.feed_ownship:
            self.pub_own.publish(self.state(*self.OWNSHIP))
        if self.feed_intruder:
            self.pub_int.publish(self.state(*self.INTRUDER))


class ModuleGraph:
    """For module-scoped rigs (fuzz tests): an rclpy node with its own executor, and a
    start_node function whose processes log into one folder; close() tears the node down."""

    def __init__(self, name: str, context, log_dir: Path):
        self.node, self._executor = spinning_node(name, context)
        self._log_dir = log_dir

    def start_node(self, name, params=None, namespace=""):
        return NodeProcess(name, params, self._log_dir, namespace=namespace)

    def close(self) -> None:
        self._executor.remove_node(self.node)
        self.node.destroy_node()
