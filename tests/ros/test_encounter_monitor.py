"""encounter_monitor over real DDS: a monitor that is behind the clock still measures the
encounter's last periods (a loaded machine once ended encounters before their closest
approach was in: the graph's head-on separation came out 20-50 m above the core's)."""
from __future__ import annotations

import json
import os
import time

import pytest

pytestmark = pytest.mark.ros


def test_a_monitor_behind_the_clock_still_measures_the_last_periods(test_node, start_node, tmp_path):
    from acas_msgs_py.msg import AircraftState
    from rclpy.duration import Duration
    from rosgraph_msgs.msg import Clock

    from acas_dqn_ros.common import fill_state_msg, s_to_stamp
    from acas_dqn_ros.core.world import Kinematics
    from acas_dqn_ros.qos import CLOCK_QOS, STATE_QOS

    ns = f"/mon_{os.getpid()}"
    summary_path = tmp_path / "summary.json"
    start_s, duration_s = 10.0, 10.0  # two periods: [10, 15) and [15, 20)
    monitor = start_node("encounter_monitor", {"use_sim_time": True, "encounter_start_s": start_s,
                                               "duration_s": duration_s, "summary_path": str(summary_path),
                                               "exit_when_done": True}, namespace=ns)
    pub_own = test_node.create_publisher(AircraftState, f"{ns}/ownship/state", STATE_QOS)
    pub_int = test_node.create_publisher(AircraftState, f"{ns}/intruders/state", STATE_QOS)
    pub_clock = test_node.create_publisher(Clock, "/clock", CLOCK_QOS)
    assert test_node.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in (pub_own, pub_int, pub_clock)),
                                30.0), monitor.output()[-2000:]

    def clock(t_s: float) -> None:
        msg = Clock()
        s_to_stamp(t_s, msg.clock)
        pub_clock.publish(msg)

    def states(t_s: float, intruder_x_m: float) -> None:
        pub_own.publish(fill_state_msg(AircraftState(), Kinematics(t_s, 0.0, 0.0, 0.0, 15.0), "ownship", "map"))
        pub_int.publish(fill_state_msg(AircraftState(), Kinematics(t_s, intruder_x_m, 0.0, 3.14159265, 15.0),
                                       "intruder_1", "map"))

    clock(start_s)
    states(start_s, 2000.0)  # the first period: 2000 m down to 1850 m
    # the monitor holds both streams' first states (a matched publisher is not yet a reader
    # that has matched it: on a loaded machine the intruder stream once came in only after
    # the ownship's state past the end)
    for pub in (pub_own, pub_int):
        assert pub.wait_for_all_acked(Duration(seconds=30.0)), monitor.output()[-2000:]
    states(start_s, 2000.0)  # again: an acknowledgement can take a heartbeat, longer than the monitor's quiet
    # the clock runs past the end and its fallback margin while the last period's states are
    # still on their way (what a monitor behind on a loaded machine sees)
    for step in range(1, 11):  # 0.5 s of wall time, the clock ticking on to 3 s past the end
        clock(start_s + duration_s + 0.3 * step)
        time.sleep(0.05)  # the lag being tested: well inside the monitor's 2 s of quiet
    states(start_s + 5.0, 300.0)  # the last period: 300 m down to 150 m, the closest approach
    states(start_s + duration_s + 0.5, 0.0)  # past the end: the encounter is over
    assert test_node.spin_until(lambda: monitor.proc.poll() is not None, 30.0), monitor.output()[-2000:]
    summary = json.loads(summary_path.read_text())
    assert summary["complete"], summary
    assert summary["min_separation_m"]["intruder_1"] == pytest.approx(150.0, abs=1.0), summary
    assert summary["nmac"]


def test_an_intruder_stream_heard_only_after_the_ownship_has_passed_the_end_is_measured(test_node, start_node,
                                                                                         tmp_path):
    """Streams arrive in their own order: an ownship past the end with no intruder heard yet
    does not end the encounter at once (the intruder's stream may only be late)."""
    from acas_msgs_py.msg import AircraftState

    from acas_dqn_ros.common import fill_state_msg
    from acas_dqn_ros.core.world import Kinematics
    from acas_dqn_ros.qos import STATE_QOS

    ns = f"/mon_late_{os.getpid()}"
    summary_path = tmp_path / "summary.json"
    start_s, duration_s = 10.0, 10.0
    # sim time that never comes: only the wait for unheard intruders can end the encounter
    monitor = start_node("encounter_monitor", {"use_sim_time": True, "encounter_start_s": start_s,
                                               "duration_s": duration_s, "summary_path": str(summary_path),
                                               "exit_when_done": True}, namespace=ns)
    pub_own = test_node.create_publisher(AircraftState, f"{ns}/ownship/state", STATE_QOS)
    pub_int = test_node.create_publisher(AircraftState, f"{ns}/intruders/state", STATE_QOS)
    assert test_node.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in (pub_own, pub_int)),
                                30.0), monitor.output()[-2000:]
    for t_s in (start_s, start_s + 5.0, start_s + duration_s + 0.5):
        pub_own.publish(fill_state_msg(AircraftState(), Kinematics(t_s, 0.0, 0.0, 0.0, 15.0), "ownship", "map"))
    # a monitor that ended the encounter on the ownship alone would exit within this; the
    # passing path does not depend on it (it waits UNHEARD_INTRUDERS_WAIT_S for the intruders)
    test_node.spin_until(lambda: monitor.proc.poll() is not None, 1.0)
    assert monitor.proc.poll() is None, monitor.output()[-2000:]
    for t_s, x_m in ((start_s, 2000.0), (start_s + 5.0, 300.0), (start_s + duration_s + 0.5, 0.0)):
        pub_int.publish(fill_state_msg(AircraftState(), Kinematics(t_s, x_m, 0.0, 3.14159265, 15.0),
                                       "intruder_1", "map"))
    assert test_node.spin_until(lambda: monitor.proc.poll() is not None, 30.0), monitor.output()[-2000:]
    summary = json.loads(summary_path.read_text())
    assert summary["complete"], summary
    assert summary["min_separation_m"]["intruder_1"] == pytest.approx(150.0, abs=1.0), summary
