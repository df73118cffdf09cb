"""traffic_adapter over real DDS: WGS84 traffic reports and nav_msgs/Odometry in, the advisory
node's AircraftState out; bad reports counted by reason and never fatal (fuzzed); the
reference published for every node; and acas-sim's drone-stack graph giving the native
graph's advisories for the same seed, recorded as a bag."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acas_dqn_ros.core.traffic import SIM_REFERENCE, GeodeticReference, enu_to_geodetic

from .conftest import ros_env

pytestmark = pytest.mark.ros

REF = GeodeticReference(*SIM_REFERENCE)


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class AdapterRig:
    """A traffic_adapter in its own namespace; the test publishes reports and odometry and
    listens to what comes out."""

    count = 0

    def __init__(self, node, start_node, params=None):
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import NavSatFix

        from acas_dqn_ros import topics
        from acas_dqn_ros.nodes.traffic_adapter import REFERENCE_QOS
        from acas_dqn_ros.qos import STATE_QOS
        from acas_msgs_py.msg import AircraftState, TrafficReport

        AdapterRig.count += 1
        self.ns = f"/adapter{os.getpid()}_{AdapterRig.count}"
        base = {"use_sim_time": False, "reference.latitude_deg": REF.latitude_deg,
                "reference.longitude_deg": REF.longitude_deg, "reference.altitude_m": REF.altitude_m,
                "diagnostics_rate_hz": 20.0}
        self.proc = start_node("traffic_adapter", {**base, **(params or {})}, namespace=self.ns)
        self.node, self.TrafficReport = node, TrafficReport
        self.pub_report = node.create_publisher(TrafficReport, f"{self.ns}/{topics.TRAFFIC_REPORTS}", STATE_QOS)
        self.pub_odom = node.create_publisher(Odometry, f"{self.ns}/{topics.OWNSHIP_ODOMETRY}", STATE_QOS)
        self.intruders, self.ownship, self.references, self.diagnostics = [], [], [], []
        node.create_subscription(AircraftState, f"{self.ns}/{topics.INTRUDER_STATES}", self.intruders.append,
                                 STATE_QOS)
        node.create_subscription(AircraftState, f"{self.ns}/{topics.OWNSHIP_STATE}", self.ownship.append, STATE_QOS)
        node.create_subscription(NavSatFix, f"{self.ns}/{topics.GEODETIC_REFERENCE}", self.references.append,
                                 REFERENCE_QOS)
        node.create_subscription(DiagnosticArray, "/diagnostics", lambda a: self.diagnostics.extend(
            s for s in a.status if s.name.startswith(self.ns + "/")), 10)
        odometry = (params or {}).get("ownship_input", "odometry") == "odometry"
        assert node.spin_until(lambda: self.pub_report.get_subscription_count() >= 1 and self.diagnostics
                               and (self.pub_odom.get_subscription_count() >= 1 or not odometry), 30.0), \
            self.proc.output()

    def now_s(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def report(self, east=800.0, north=-300.0, up=60.0, track_deg=270.0, speed=14.0, **fields):
        from acas_dqn_ros.common import s_to_stamp

        msg = self.TrafficReport()
        s_to_stamp(self.now_s(), msg.header.stamp)
        msg.icao_address, msg.callsign = 0xABCDEF, "TEST1"
        msg.latitude_deg, msg.longitude_deg, msg.altitude_m = enu_to_geodetic(east, north, up, REF)
        msg.altitude_type = msg.ALTITUDE_GEOMETRIC
        msg.track_rad, msg.horizontal_speed_mps, msg.vertical_speed_mps = math.radians(track_deg), speed, -1.0
        msg.position_valid = msg.altitude_valid = msg.track_valid = True
        msg.horizontal_velocity_valid = msg.vertical_velocity_valid = True
        for key, value in fields.items():
            setattr(msg, key, value)
        return msg

    def counters(self) -> dict:
        return {kv.key: kv.value for kv in self.diagnostics[-1].values} if self.diagnostics else {}


def test_a_report_becomes_an_intruder_state_in_the_local_frame(test_node, start_node):
    rig = AdapterRig(test_node, start_node)
    sent = rig.report()
    rig.pub_report.publish(sent)
    assert test_node.spin_until(lambda: rig.intruders, 10.0), rig.proc.output()
    s = rig.intruders[-1]
    assert s.aircraft_id == "icao_abcdef" and s.header.frame_id == "map" and not s.altitude_unknown
    assert (s.position.x, s.position.y, s.position.z) == pytest.approx((800.0, -300.0, 60.0), abs=0.01)
    assert abs(s.heading_rad) == pytest.approx(math.pi, abs=1e-9)  # track 270 deg: flying west
    assert s.ground_speed_mps == 14.0 and s.vertical_speed_mps == -1.0 and stamp_s(s) == pytest.approx(stamp_s(sent))
    rig.pub_report.publish(rig.report(altitude_valid=False))  # no altitude: the state says so
    assert test_node.spin_until(lambda: len(rig.intruders) >= 2, 10.0)
    assert rig.intruders[-1].altitude_unknown


def test_the_ownship_from_odometry_and_the_reference_for_every_node(test_node, start_node):
    from nav_msgs.msg import Odometry

    from acas_dqn_ros.common import s_to_stamp

    rig = AdapterRig(test_node, start_node)
    odom = Odometry()
    s_to_stamp(rig.now_s(), odom.header.stamp)
    odom.header.frame_id, odom.child_frame_id = "map", "base_link"
    odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.position.z = 5.0, 6.0, 70.0
    yaw = math.radians(30.0)
    odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    odom.twist.twist.linear.x, odom.twist.twist.linear.z = 15.0, 1.0  # forward, in the child frame
    rig.pub_odom.publish(odom)
    assert test_node.spin_until(lambda: rig.ownship, 10.0), rig.proc.output()
    own = rig.ownship[-1]
    assert own.aircraft_id == "ownship" and own.heading_rad == pytest.approx(yaw) and own.ground_speed_mps == 15.0
    assert (own.position.x, own.position.y, own.position.z, own.vertical_speed_mps) == (5.0, 6.0, 70.0, 1.0)
    odom.header.frame_id = "odom"  # not the local frame the states are in: dropped, counted
    rig.pub_odom.publish(odom)
    assert test_node.spin_until(lambda: rig.counters().get("ownship_dropped.odometry frame 'odom'") == "1", 10.0)
    # the reference, transient local: a node that joins late still gets it
    assert test_node.spin_until(lambda: rig.references, 10.0)
    ref = rig.references[-1]
    assert (ref.latitude, ref.longitude, ref.altitude) == (REF.latitude_deg, REF.longitude_deg, REF.altitude_m)


def test_the_ownship_from_gnss_fixes_and_the_first_fix_as_reference(test_node, start_node):
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import NavSatFix, NavSatStatus

    from acas_dqn_ros import topics
    from acas_dqn_ros.common import s_to_stamp
    from acas_dqn_ros.qos import STATE_QOS

    rig = AdapterRig(test_node, start_node, {"ownship_input": "navsatfix", "reference_source": "first_fix"})
    pub_fix = test_node.create_publisher(NavSatFix, f"{rig.ns}/{topics.OWNSHIP_FIX}", STATE_QOS)
    pub_vel = test_node.create_publisher(TwistStamped, f"{rig.ns}/{topics.OWNSHIP_VELOCITY}", STATE_QOS)
    assert test_node.spin_until(lambda: pub_fix.get_subscription_count() >= 1
                                and pub_vel.get_subscription_count() >= 1, 20.0)
    assert test_node.spin_until(lambda: rig.counters().get("reference") == "", 10.0)  # none before the first fix

    def send(east, north, up):
        """A velocity, then its fix; DDS keeps no order across topics, so the fix is sent
        again until the adapter has used it (a fix before its velocity is dropped, counted)."""
        t = rig.now_s()
        vel = TwistStamped()
        s_to_stamp(t, vel.header.stamp)
        vel.twist.linear.x, vel.twist.linear.y = 0.0, 12.0  # ENU: flying north
        pub_vel.publish(vel)
        fix = NavSatFix()
        s_to_stamp(t, fix.header.stamp)
        fix.status.status = NavSatStatus.STATUS_FIX
        fix.latitude, fix.longitude, fix.altitude = enu_to_geodetic(east, north, up, REF)
        n = len(rig.ownship)
        for _ in range(10):
            pub_fix.publish(fix)
            if test_node.spin_until(lambda: len(rig.ownship) > n, 1.0):
                return
        raise AssertionError(rig.proc.output())

    send(0.0, 0.0, 0.0)
    assert test_node.spin_until(lambda: rig.ownship and rig.references, 10.0), rig.proc.output()
    ref = rig.references[-1]
    assert (ref.latitude, ref.longitude, ref.altitude) == pytest.approx((REF.latitude_deg, REF.longitude_deg,
                                                                          REF.altitude_m), abs=1e-9)
    assert (rig.ownship[-1].position.x, rig.ownship[-1].position.y) == pytest.approx((0.0, 0.0), abs=1e-6)
    send(0.0, 1000.0, 100.0)  # 1 km north and 100 m up of the first fix
    assert test_node.spin_until(lambda: len(rig.ownship) >= 2, 10.0)
    own = rig.ownship[-1]
    assert (own.position.x, own.position.y, own.position.z) == pytest.approx((0.0, 1000.0, 100.0), abs=0.01)
    assert own.heading_rad == pytest.approx(math.pi / 2) and own.ground_speed_mps == pytest.approx(12.0)


BAD_REPORTS = st.one_of(
    st.tuples(st.just("latitude_deg"), st.sampled_from([math.nan, math.inf, 91.0, -90.5, 1e300])),
    st.tuples(st.just("longitude_deg"), st.sampled_from([math.nan, -math.inf, 180.5, -1e9])),
    st.tuples(st.sampled_from(["position_valid", "track_valid", "horizontal_velocity_valid"]), st.just(False)),
    st.tuples(st.just("track_rad"), st.sampled_from([math.nan, math.inf])),
    st.tuples(st.just("horizontal_speed_mps"), st.sampled_from([math.nan, -3.0, -math.inf])),
    st.tuples(st.just("time_since_last_contact_s"), st.floats(min_value=5.5, max_value=1e6)),
    st.tuples(st.just("callsign"), st.text(st.characters(blacklist_categories=("Cs",)), max_size=40)),  # harmless
    st.tuples(st.just("icao_address"), st.integers(min_value=0, max_value=2**32 - 1)),  # any address: harmless
)
EXPECTED = {"latitude_deg": ("dropped.position not finite", "dropped.latitude out of range"),
            "longitude_deg": ("dropped.position not finite", "dropped.longitude out of range"),
            "position_valid": ("dropped.position invalid",),
            # placed but without a usable velocity: forwarded (NaN velocity) for the node to list
            "track_valid": ("forwarded_without_velocity.velocity invalid",),
            "horizontal_velocity_valid": ("forwarded_without_velocity.velocity invalid",),
            "track_rad": ("forwarded_without_velocity.velocity not finite",),
            "horizontal_speed_mps": ("forwarded_without_velocity.velocity not finite",)}
# time_since_last_contact_s: forwarded with the time of its data; its age is the node's to judge


@pytest.fixture(scope="module")
def fuzz_adapter(rclpy_context, tmp_path_factory):
    from .conftest import ModuleGraph

    graph = ModuleGraph("acas_adapter_fuzz", rclpy_context, tmp_path_factory.mktemp("adapter"))
    rig = AdapterRig(graph.node, graph.start_node)
    yield rig
    assert rig.proc.stop() == 0, rig.proc.output()[-3000:]
    graph.close()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=BAD_REPORTS)
def test_fuzzed_reports_are_counted_by_reason_and_never_kill_the_node(fuzz_adapter, case):
    rig = fuzz_adapter
    field, value = case
    before = rig.counters()
    n_out = len(rig.intruders)
    rig.pub_report.publish(rig.report(**{field: value}))
    rig.pub_report.publish(rig.report())  # and a good one after it
    assert rig.node.spin_until(lambda: len(rig.intruders) > n_out, 10.0), rig.proc.output()[-2000:]
    reasons = EXPECTED.get(field)
    if reasons:  # the bad one was dropped or forwarded without velocity, and counted under its reason
        def counted():
            now = rig.counters()
            return any(int(now.get(r, 0)) > int(before.get(r, 0)) for r in reasons)
        assert rig.node.spin_until(counted, 10.0), (field, value, rig.counters())
    assert rig.proc.alive(), rig.proc.output()[-3000:]


def test_a_missing_reference_stops_the_adapter_with_the_reason(start_node):
    proc = start_node("traffic_adapter", {"use_sim_time": False})
    proc.proc.wait(timeout=60)
    assert proc.proc.returncode != 0 and "reference.latitude_deg" in proc.output(), proc.output()
    proc = start_node("traffic_adapter", {"use_sim_time": False, "reference.latitude_deg": 95.0,
                                          "reference.longitude_deg": 8.0})
    proc.proc.wait(timeout=60)
    assert proc.proc.returncode != 0 and "latitude 95.0 deg outside -90..90" in proc.output(), proc.output()


def _sim(tmp_path, name, *extra):
    out = tmp_path / f"{name}.json"
    proc = subprocess.run([sys.executable, "-m", "acas_dqn_ros.tools.sim", "--scenario", "crossing", "--time-scale",
                           "20", "--json", str(out), *extra], capture_output=True, text=True, timeout=300,
                          env=ros_env())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(out.read_text())


def test_the_drone_stack_graph_gives_the_native_graphs_advisories(tmp_path):
    """Intruders as WGS84 traffic reports and the ownship as odometry, through the adapter:
    the same advisories, period by period, as the native graph for the same seed; the
    encounter recorded as a bag holds the drone-stack streams."""
    from rosbags.rosbag2 import Reader

    native = _sim(tmp_path, "native")
    bag = tmp_path / "drone_stack_bag"
    stack = _sim(tmp_path, "stack", "--inputs", "drone_stack", "--record", str(bag))
    codes = lambda s: [(a["t_s"], a["code"], a["valid"]) for a in s["advisories"]]  # noqa: E731
    assert codes(stack) == codes(native) and native["invalid_advisories"] == 0
    assert native["alert_onsets"] >= 1
    (sep_native,), (sep_stack,) = native["min_separation_m"].values(), stack["min_separation_m"].values()
    assert abs(sep_native - sep_stack) < 0.01
    assert list(stack["min_separation_m"]) == ["icao_ac0001"]  # the intruder as ADS-B names it
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/traffic/report_array"] > 50 and counts["/ownship/odometry"] > 50 and counts["/advisory"] >= 10
