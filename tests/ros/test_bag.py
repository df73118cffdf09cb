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


def _write_bag(path, messages):
    """A rosbag2 MCAP bag of (topic, type name, time s, message) as the recorder writes them."""
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer

    from acas_dqn_ros.bag import typestore

    store = typestore()
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = {}
    for topic, type_name, t_s, msg in messages:
        if topic not in connections:
            connections[topic] = writer.add_connection(topic, type_name, typestore=store)
        writer.write(connections[topic], int(t_s * 1e9), serialize_message(msg))
    writer.close()


def test_replay_of_a_recording_with_a_timed_out_cycle(tmp_path):
    """A recorded cycle that ran on a stale intruder (its node waited max_wait_s for the
    intruder's state, then advised INVALID) replays on the node's real max_wait_s, read from
    the parameters the replayed node runs with (config/params.yaml), and agrees."""
    import yaml

    from acas_dqn_ros.common import s_to_stamp
    from acas_dqn_ros.core.advisor import Advisor
    from acas_dqn_ros.core.cycle import AdvisoryCycle, CycleLimits, StateReport
    from acas_dqn_ros.core.policy import default_weights_path, load_policy_file
    from acas_dqn_ros.core.timing import PeriodClock
    from acas_dqn_ros.nodes.advisory_messages import advisory_msg

    from acas_msgs_py.msg import AircraftState

    from tests.conftest import REPO_ROOT

    node_params = yaml.safe_load((REPO_ROOT / "config" / "params.yaml").read_text())["/**/advisory_node"]
    node_params = node_params["ros__parameters"]
    assert node_params["max_wait_s"] > 1.0  # what the replay must not guess (it used to assume 0.5 s)
    limits = CycleLimits(**{k: float(node_params[k]) for k in ("max_state_age_s", "coast_limit_s", "max_wait_s",
                                                              "intruder_timeout_s",
                                                              "max_future_s", "speed_tolerance_mps")})
    policy = load_policy_file(default_weights_path())
    cycle = AdvisoryCycle(Advisor(policy), PeriodClock(policy.model_config.dt_s), limits)
    messages = []

    def state(aircraft_id, t_s, x, heading):
        msg = AircraftState()
        s_to_stamp(t_s, msg.header.stamp)
        msg.header.frame_id, msg.aircraft_id = "map", aircraft_id
        msg.position.x, msg.heading_rad, msg.ground_speed_mps = x, heading, 15.0
        report = StateReport(aircraft_id, t_s, "map", x, 0.0, heading, 15.0)
        if aircraft_id == "ownship":
            topic, offer = "/rec/ownship/state", cycle.offer_ownship
        else:
            topic, offer = "/rec/intruders/state", cycle.offer_intruder
        offer(report, t_s)
        messages.append((topic, "acas_msgs_py/msg/AircraftState", t_s, msg))

    def advise(now_s):
        result = cycle.step(now_s)
        assert result is not None
        messages.append(("/rec/advisory", "acas_msgs_py/msg/Advisory", now_s,
                         advisory_msg(result, "map", "dqn:acas_dqn_coherent.pt", "max_sum")))
        return result

    results = []
    assert cycle.step(9.9) is None
    for t_s in (10.0, 15.0, 20.0, 25.0):
        state("ownship", t_s, 15.0 * (t_s - 10.0), 0.0)
        if t_s != 20.0:  # the intruder's report of t = 20 never came
            state("intruder_1", t_s, 1600.0 - 15.0 * (t_s - 10.0), 3.1)
            results.append(advise(t_s))
        else:
            assert cycle.step(t_s + limits.max_wait_s - 0.01) is None  # still waiting
            results.append(advise(t_s + limits.max_wait_s))
    # the cycle of t = 20 waited max_wait_s, then ran on the intruder coasted from t = 15
    assert [r.valid for r in results] == [True, True, True, True] and results[2].t_s == 20.0
    assert results[2].coasted_ids == ("intruder_1",) and results[2].tracks[0].age_s == 5.0
    bag = tmp_path / "timed_out_bag"
    _write_bag(bag, messages)
    report_path = tmp_path / "report.json"
    out = subprocess.run([sys.executable, "-m", "acas_dqn_ros.tools.replay", str(bag), "--json", str(report_path)],
                         capture_output=True, text=True, timeout=300, env=ros_env())
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    report = json.loads(report_path.read_text())
    assert report["cycles_compared"] == 4 and report["differences"] == [], report
