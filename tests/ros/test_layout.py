"""What `ros2 run` and `ros2 launch` need is installed, every executable starts, answers on
its topic, and stops cleanly on SIGINT; the message constants match the core's table."""
from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from acas_dqn_ros.core.actions import ACTION_NAMES, NUM_ACTIONS

from .conftest import ros_env, yaml_value

pytestmark = pytest.mark.ros
PREFIX = Path(sys.prefix)
EXECUTABLES = ("advisory_node", "intruder_sim", "ownship_dynamics", "encounter_monitor", "sim_clock", "traffic_adapter")


def test_advisory_constants_match_the_action_table():
    from acas_msgs_py.msg import Advisory

    for code, name in enumerate(ACTION_NAMES):
        assert getattr(Advisory, name) == code
    assert Advisory.NUM_ADVISORIES == NUM_ACTIONS
    assert Advisory.INVALID not in range(NUM_ACTIONS)
    assert len(Advisory().q_values) == NUM_ACTIONS


def test_messages_are_real_rosidl_types():
    from acas_msgs_py.msg import AircraftState, EncounterStatus, IntruderSeparation

    fields = AircraftState.get_fields_and_field_types()
    assert fields["header"] == "std_msgs/Header" and fields["position"] == "geometry_msgs/Point"
    assert EncounterStatus.get_fields_and_field_types()["intruders"] == "sequence<acas_msgs_py/IntruderSeparation>"
    assert "nmac" in IntruderSeparation.get_fields_and_field_types()
    from acas_msgs_py.msg import AircraftStateArray
    assert AircraftStateArray.get_fields_and_field_types()["states"] == "sequence<acas_msgs_py/AircraftState>"


def test_installed_layout_for_ros2_run_and_launch():
    index = PREFIX / "share" / "ament_index" / "resource_index" / "packages"
    assert (index / "acas_dqn_ros").is_file() and (index / "acas_msgs_py").is_file()
    share = PREFIX / "share" / "acas_dqn_ros"
    assert (share / "package.xml").is_file()
    launch = share / "launch" / "encounter.launch.py"
    assert "generate_launch_description" in {n.name for n in ast.parse(launch.read_text()).body
                                             if isinstance(n, ast.FunctionDef)}
    assert (share / "config" / "params.yaml").is_file()
    assert (share / "config" / "scenarios" / "head_on.yaml").is_file()
    for exe in EXECUTABLES:
        path = PREFIX / "lib" / "acas_dqn_ros" / exe
        assert path.is_file() and os.access(path, os.X_OK), path


TOPIC_OF = {"advisory_node": "/advisory", "intruder_sim": "/intruders/state_array", "ownship_dynamics": "/ownship/state",
            "encounter_monitor": "/encounter/status", "sim_clock": "/clock", "traffic_adapter": "/geodetic_reference"}


@pytest.mark.parametrize("exe", EXECUTABLES)
def test_executable_starts_answers_and_stops_on_sigint(exe, test_node, tmp_path):
    params = {"use_sim_time": False}
    if exe in ("intruder_sim", "ownship_dynamics"):
        params["encounter_start_s"] = 0.0
    if exe == "traffic_adapter":
        params.update({"reference.latitude_deg": 47.4, "reference.longitude_deg": 8.5})
    cmd = [str(PREFIX / "lib" / "acas_dqn_ros" / exe), "--ros-args"]
    for k, v in params.items():
        cmd += ["-p", f"{k}:={yaml_value(v)}"]
    log = open(tmp_path / f"{exe}.log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=ros_env())
    try:
        topic = TOPIC_OF[exe]
        assert test_node.spin_until(lambda: test_node.get_publishers_info_by_topic(topic), 30.0), \
            (tmp_path / f"{exe}.log").read_text()
        info = test_node.get_publishers_info_by_topic(topic)[0]
        if exe != "encounter_monitor":  # the monitor speaks only when states come in
            import importlib
            pkg, _, name = info.topic_type.split("/")
            msg_type = getattr(importlib.import_module(f"{pkg}.msg"), name)
            from rclpy.qos import QoSProfile
            qos = QoSProfile(depth=10, reliability=info.qos_profile.reliability,
                             durability=info.qos_profile.durability)
            got = []
            test_node.create_subscription(msg_type, topic, got.append, qos)
            assert test_node.spin_until(lambda: got, 20.0), (tmp_path / f"{exe}.log").read_text()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == 0, (tmp_path / f"{exe}.log").read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
        log.close()
