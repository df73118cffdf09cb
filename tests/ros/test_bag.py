"""Recordings: `acas-sim --record` writes a real rosbag2 bag (MCAP, message definitions
inside) that reads back, and `acas-replay` feeds it to an advisory node and finds where
another policy's advisories differ."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from .conftest import ros_env

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("bag")
    bag, summary = out / "head_on_bag", out / "summary.json"
    proc = subprocess.run([sys.executable, "-m", "acas_dqn_ros.tools.sim", "--scenario", "head_on", "--time-scale", "20",
                           "--record", str(bag), "--json", str(summary)], capture_output=True, text=True, timeout=300,
                          env=ros_env())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return bag, json.loads(summary.read_text())


def test_the_bag_is_a_rosbag2_mcap_bag_with_its_definitions(recorded):
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader

    from acas_msgs_py.msg import Advisory

    bag, summary = recorded
    assert (bag / "metadata.yaml").is_file() and list(bag.glob("*.mcap"))
    assert "storage_identifier: mcap" in (bag / "metadata.yaml").read_text()
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts["/ownship/state"] > 100 and counts["/intruders/state_array"] > 100 and counts["/advisory"] >= 20
        # full definitions, nested types included, as ros2 bag and Foxglove need them
        advisory_def = next(c.msgdef.data for c in reader.connections if c.topic == "/advisory")
        assert "uint8 COC=5" in advisory_def and "MSG: std_msgs/Header" in advisory_def
        assert all(c.ext.serialization_format == "cdr" for c in reader.connections)
        advisories = [deserialize_message(bytes(raw), Advisory) for c, _, raw in reader.messages()
                      if c.topic == "/advisory"]
    recorded_codes = [a.code for a in advisories if a.valid]
    monitored = [a["code"] for a in summary["advisories"] if a["valid"]]
    assert recorded_codes[:len(monitored)] == monitored  # the bag holds what the monitor saw


def test_replay_with_the_same_policy_agrees_and_another_differs(recorded, tmp_path):
    bag, _ = recorded
    same = tmp_path / "same.json"
    out = subprocess.run([sys.executable, "-m", "acas_dqn_ros.tools.replay", str(bag), "--json", str(same)],
                         capture_output=True, text=True, timeout=300, env=ros_env())
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    report = json.loads(same.read_text())
    assert report["cycles_compared"] >= 20 and report["differences"] == [], report
    other = subprocess.run([sys.executable, "-m", "acas_dqn_ros.tools.replay", str(bag), "--policy-variant", "paper"],
                           capture_output=True, text=True, timeout=300, env=ros_env())
    assert other.returncode == 0, other.stderr[-3000:]
    assert "replayed policy dqn:acas_dqn_paper.pt" in other.stdout and " 0 differ" not in other.stdout, other.stdout


def test_recording_refuses_an_existing_folder(tmp_path):
    existing = tmp_path / "bag"
    existing.mkdir()
    proc = subprocess.run([sys.executable, "-m", "acas_dqn_ros.nodes.bag_recorder", "--ros-args", "-p",
                           f"path:={existing}"], capture_output=True, text=True, timeout=60, env=ros_env())
    assert proc.returncode == 1 and "exists already" in proc.stdout + proc.stderr
