"""Fixtures for tests over real DDS: separate node processes, loopback discovery, a domain
of the suite's own (tests/conftest.py), and an rclpy node in the test process."""
from __future__ import annotations

import os
import signal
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
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
        return self.proc.returncode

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
