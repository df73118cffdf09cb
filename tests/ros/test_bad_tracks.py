"""One bad track never blinds the node, over DDS as a drone stack wires it: nav_msgs/Odometry
for the ownship and ADS-B reports (TrafficReportArray) through `traffic_adapter` into
`advisory_node` (1 s period). A co-altitude head-on threat is alerted on; beside it a target
that is fast, stale, silent, without velocity or hovering leaves every advisory valid with the
threat's codes, listed per track with its status; a threat that drops out is coasted, then
dropped with its reason; and 10,000 fuzzed reports, good and bad mixed, never crash either node,
are all counted by reason and leave the threat's advisories as they are."""
from __future__ import annotations

import math
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acas_dqn_ros.core.traffic import SIM_REFERENCE, GeodeticReference, enu_to_geodetic

from .conftest import ModuleGraph

pytestmark = pytest.mark.ros

REF = GeodeticReference(*SIM_REFERENCE)
PERIOD_S = 1.0
FEED_HZ = 5.0
THREAT_ICAO = 0xAC0001
# shorter ages than the defaults so a test sees a track coast, drop and leave in a few cycles
LIMITS = {"coast_limit_s": 3.0, "intruder_timeout_s": 6.0}
USED, COASTING, NOT_USED = 0, 1, 2


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def threat_id() -> str:
    return f"icao_{THREAT_ICAO:06x}"


class StackRig:
    """traffic_adapter and advisory_node in a namespace of their own; the test feeds odometry
    (ownship at the origin, heading east at 15 m/s, 60 m up) and report arrays (the head-on
    threat 1200 m ahead, co-altitude, plus whatever `extra(t)` returns) at FEED_HZ."""

    count = 0

    def __init__(self, node, start_node, extra=None, threat=True, node_params=None):
        from acas_dqn_ros import topics
        from acas_dqn_ros.qos import ADVISORY_SUB_QOS, STATE_QOS
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry

        from acas_msgs_py.msg import Advisory, TrafficReport, TrafficReportArray

        StackRig.count += 1
        self.ns = f"/stack{os.getpid()}_{StackRig.count}"
        self.node, self.TrafficReport, self.TrafficReportArray, self.Odometry = (node, TrafficReport,
                                                                                TrafficReportArray, Odometry)
        self.extra, self.threat = extra, threat
        self.adapter = start_node("traffic_adapter", {
            "use_sim_time": False, "reference.latitude_deg": REF.latitude_deg,
            "reference.longitude_deg": REF.longitude_deg, "reference.altitude_m": REF.altitude_m,
            "diagnostics_rate_hz": 10.0}, namespace=self.ns)
        self.advisor = start_node("advisory_node", {"use_sim_time": False, "advisory_period_s": PERIOD_S,
                                                    "max_wait_s": 0.2, **LIMITS, **(node_params or {})},
                                  namespace=self.ns)
        self.pub_reports = node.create_publisher(TrafficReportArray, f"{self.ns}/{topics.TRAFFIC_REPORT_ARRAY}",
                                                 STATE_QOS)
        self.pub_odom = node.create_publisher(Odometry, f"{self.ns}/{topics.OWNSHIP_ODOMETRY}", STATE_QOS)
        self.advisories: list = []
        self.sent_reports = 0
        self.diagnostics: dict[str, list] = {"traffic": [], "advisories": []}
        node.create_subscription(Advisory, f"{self.ns}/{topics.ADVISORY}", self.advisories.append, ADVISORY_SUB_QOS)

        def on_diag(arr):
            for s in arr.status:
                if s.name.startswith(self.ns + "/"):
                    self.diagnostics[s.name.rsplit(": ", 1)[-1]].append(s)

        node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
        self.timer = node.create_timer(1.0 / FEED_HZ, self.feed)
        # ready: the feed is matched and the node has said an advisory that used the threat
        assert node.spin_until(lambda: self.pub_reports.get_subscription_count() >= 1
                               and self.pub_odom.get_subscription_count() >= 1
                               and (not threat or self.valid_with_threat()), 40.0), self.logs()

    def logs(self) -> str:
        return self.adapter.output()[-1500:] + "\n" + self.advisor.output()[-2500:]

    def now_s(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def report(self, icao: int, east: float, north: float, up: float = 60.0, track_deg: float = 270.0,
               speed: float = 15.0, **fields):
        from acas_dqn_ros.common import s_to_stamp

        msg = self.TrafficReport()
        s_to_stamp(self.now_s(), msg.header.stamp)
        msg.icao_address = icao
        msg.latitude_deg, msg.longitude_deg, msg.altitude_m = enu_to_geodetic(east, north, up, REF)
        msg.altitude_type = msg.ALTITUDE_GEOMETRIC
        msg.track_rad, msg.horizontal_speed_mps = math.radians(track_deg), speed
        msg.position_valid = msg.altitude_valid = msg.track_valid = True
        msg.horizontal_velocity_valid = msg.vertical_velocity_valid = True
        for key, value in fields.items():
            setattr(msg, key, value)
        return msg

    paused = False

    def feed(self) -> None:
        from acas_dqn_ros.common import s_to_stamp

        if self.paused:
            return
        t = self.now_s()
        odom = self.Odometry()
        s_to_stamp(t, odom.header.stamp)
        odom.header.frame_id, odom.child_frame_id = "map", "base_link"
        odom.pose.pose.position.z = 60.0
        odom.pose.pose.orientation.w = 1.0
        odom.twist.twist.linear.x = 15.0
        self.pub_odom.publish(odom)
        arr = self.TrafficReportArray()
        s_to_stamp(t, arr.header.stamp)
        if self.threat:
            arr.reports.append(self.report(THREAT_ICAO, 1200.0, 0.0))
        arr.reports.extend(self.extra(self, t) if self.extra else [])
        self.pub_reports.publish(arr)
        self.sent_reports += len(arr.reports)

    def valid_with_threat(self) -> bool:
        return any(m.valid and threat_id() in m.intruder_ids for m in self.advisories)

    def cycles(self, n: int, since_s: float, timeout: float = 30.0) -> list:
        """The first n advisories of cycles at or after since_s."""
        def got():
            return [m for m in self.advisories if stamp_s(m) >= since_s - 1e-6]

        assert self.node.spin_until(lambda: len(got()) >= n, timeout), self.logs()
        return got()[:n]

    def counters(self, which: str) -> dict:
        diag = self.diagnostics[which]
        return {kv.key: kv.value for kv in diag[-1].values} if diag else {}

    def stop(self) -> None:
        self.node.destroy_timer(self.timer)
        assert self.advisor.stop() == 0, self.advisor.output()[-2000:]
        assert self.adapter.stop() == 0, self.adapter.output()[-2000:]


def tracks_of(msg) -> dict:
    return {t.aircraft_id: t for t in msg.tracks}


N_CYCLES = 4


@pytest.fixture(scope="module")
def graph(rclpy_context, tmp_path_factory):
    graph = ModuleGraph("acas_bad_tracks", rclpy_context, tmp_path_factory.mktemp("bad_tracks"))
    yield graph
    graph.close()


@pytest.fixture(scope="module")
def threat_alone(graph):
    """The codes the threat alone gets, cycle by cycle from the first cycle that used it."""
    rig = StackRig(graph.node, graph.start_node)
    first = next(m for m in rig.advisories if m.valid and threat_id() in m.intruder_ids)
    codes = [m.code for m in rig.cycles(N_CYCLES, stamp_s(first))]
    rig.stop()
    assert codes[0] != 5, codes  # alerted (head-on, co-altitude, 1200 m)
    return codes


CASES = {
    # name: (extra reports, expected status of the extra track, degraded)
    # a light aircraft is inside the default's envelope (its fast band): used, and 20 km off no threat
    "manned_60mps_20km": (lambda rig, t: [rig.report(0xAC0002, 20000.0, 0.0, track_deg=0.0, speed=60.0)],
                          USED, False),
    # beyond the envelope (a jet): not used, with its reason; far, so not degraded; close, degraded
    "jet_250mps_20km": (lambda rig, t: [rig.report(0xAC0008, 20000.0, 0.0, track_deg=0.0, speed=250.0)],
                        NOT_USED, False),
    "jet_250mps_3km_aside": (lambda rig, t: [rig.report(0xAC0009, 0.0, 3000.0, track_deg=90.0, speed=250.0)],
                             NOT_USED, True),
    "reports_2s_old_far": (lambda rig, t: [rig.report(0xAC0003, -9000.0, 4000.0, time_since_last_contact_s=2.0)],
                           COASTING, False),
    "far_stops_reporting": (lambda rig, t: [] if getattr(rig, "quiet", False) else [rig.report(0xAC0005, -8000.0, 0.0)],
                            None, False),
    "nan_velocity": (lambda rig, t: [rig.report(0xAC0006, 8000.0, 8000.0, horizontal_speed_mps=math.nan)],
                     NOT_USED, False),
    # a hovering drone is inside the default's envelope (its slow band): used. 4 km aside it is
    # beyond the slow band's 3 km and leaves the decision to the threat; at 2 km it would enter
    # the max_sum fusion, whose per-intruder action costs delay this marginal (static, 1200 m)
    # threat's alert onset (docs/design.md, "Limitations")
    "hovering_drone_4km_aside": (lambda rig, t: [rig.report(0xAC0007, 0.0, 4000.0, speed=0.0)], USED, False),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_track_beside_the_threat_leaves_every_advisory_valid(graph, threat_alone, case):
    extra, status, degraded = CASES[case]
    rig = StackRig(graph.node, graph.start_node, extra)
    try:
        first = next(m for m in rig.advisories if m.valid and threat_id() in m.intruder_ids)
        if status is None:  # the far target goes silent once the threat is answered
            rig.cycles(1, stamp_s(first))
            rig.quiet = True
        got = rig.cycles(N_CYCLES, stamp_s(first))
        assert all(m.valid for m in got), [m.reason for m in got]
        assert [m.code for m in got] == threat_alone, (case, [m.code for m in got])
        assert all(threat_id() in m.intruder_ids for m in got)
        others = [[t for t in m.tracks if t.aircraft_id != threat_id()] for m in got]
        if status is not None:
            assert all(len(o) == 1 and o[0].status == status for o in others), (case, others)
            assert all(o[0].reason or status == USED for o in others)
        else:  # silent: coasting, then not used (stale), then forgotten, never invalid
            seen = [o[0].status if o else None for o in others]
            later = rig.cycles(N_CYCLES + 7, stamp_s(first))[N_CYCLES:]
            seen += [tracks_of(m).get("icao_ac0005").status if "icao_ac0005" in tracks_of(m) else None
                     for m in later]
            assert COASTING in seen and NOT_USED in seen and seen[-1] is None, seen
            assert all(m.valid for m in later)
        assert [m.degraded for m in got] == [degraded] * N_CYCLES, (case, [m.degraded for m in got])
    finally:
        rig.stop()


def test_a_threat_that_drops_out_is_coasted_then_dropped_with_its_reason(graph, threat_alone):
    rig = StackRig(graph.node, graph.start_node)
    try:
        first = next(m for m in rig.advisories if m.valid and threat_id() in m.intruder_ids)
        rig.cycles(2, stamp_s(first))
        rig.threat = False  # the threat's reports stop (two updates and more)
        t_off = rig.now_s()
        after = rig.cycles(6, t_off + PERIOD_S)
        status = [tracks_of(m)[threat_id()].status if threat_id() in tracks_of(m) else None for m in after]
        assert status[0] == COASTING and all(m.valid for m in after), status
        coasted = [m for m, s in zip(after, status) if s == COASTING]
        assert coasted and all(m.code != 5 for m in coasted)  # it keeps its alert while coasted
        assert all(list(m.intruder_ids) == [threat_id()] for m in coasted)  # still in the decision
        dropped = next(m for m, s in zip(after, status) if s == NOT_USED)
        track = tracks_of(dropped)[threat_id()]
        assert "past the 3 s coasting limit" in track.reason and track.threat_possible
        assert dropped.valid and dropped.code == 5 and dropped.degraded  # lost a close threat: said so
    finally:
        rig.stop()


# ---------------------------------------------------------------- fuzz at scale
CORRUPTIONS = st.sampled_from(["none", "latitude", "longitude", "position_valid", "track_valid", "velocity_valid",
                               "track_nan", "speed_nan", "speed_negative", "speed_out_of_envelope", "tslc_nan",
                               "tslc_huge", "altitude_nan", "altitude_invalid", "vertical_nan"])
# Few bytes of entropy per report (sampled values), so a batch of 400 fits hypothesis' buffer.
REPORT = st.tuples(
    st.integers(min_value=0, max_value=2**24 - 1).filter(lambda a: a != THREAT_ICAO),
    CORRUPTIONS,
    st.sampled_from([k * math.pi / 8 for k in range(16)]),  # bearing from the ownship
    st.sampled_from([0.0, 150.0, 400.0, 900.0, 2000.0, 3500.0, 6000.0, 12000.0, 40000.0]),  # range
    st.sampled_from([-500.0, -100.0, 0.0, 20.0, 300.0]),  # altitude offset
    st.sampled_from([0.0, 1.0, 2.5, 4.0, 5.5]),  # track, rad
    st.sampled_from([9.0, 12.0, 15.0, 18.0, 21.0]),  # speed inside the envelope
    st.sampled_from([0.0, 0.3, 1.0, 2.5]),  # time since last contact
)
FUZZ_EXAMPLES = 25
FUZZ_BATCH = 400  # 25 x 400 = 10,000 reports


USABLE = {"none", "vertical_nan", "altitude_nan", "altitude_invalid"}
"""Corruptions the product still uses (no vertical rate: 0; no altitude: co-altitude assumed)."""


def fuzzed(rig, case):
    icao, corruption, bearing, rng, dz, track, speed, tslc = case
    if corruption in USABLE:
        # a usable report stays out of the threat's way, beyond every band's range (the fast band
        # answers 6.6 km): the decision is the threat's
        rng = max(rng, 12000.0)
    fields = {"time_since_last_contact_s": tslc}
    bad = {"latitude": {"latitude_deg": math.nan}, "longitude": {"longitude_deg": 1e300},
           "position_valid": {"position_valid": False}, "track_valid": {"track_valid": False},
           "velocity_valid": {"horizontal_velocity_valid": False}, "track_nan": {"track_rad": math.inf},
           "speed_nan": {"horizontal_speed_mps": math.nan}, "speed_negative": {"horizontal_speed_mps": -5.0},
           "speed_out_of_envelope": {"horizontal_speed_mps": 90.0}, "tslc_nan": {"time_since_last_contact_s": math.nan},
           "tslc_huge": {"time_since_last_contact_s": 1e6}, "altitude_nan": {"altitude_m": math.nan},
           "altitude_invalid": {"altitude_valid": False}, "vertical_nan": {"vertical_speed_mps": math.nan}}
    fields.update(bad.get(corruption, {}))
    msg = rig.report(icao, rng * math.sin(bearing), rng * math.cos(bearing), 60.0 + dz, math.degrees(track), speed)
    for key, value in fields.items():
        setattr(msg, key, value)
    return msg


def _settled(rig, quiet_s: float = 1.5) -> bool:
    """The adapter's reports_received has not changed for quiet_s."""
    import time

    now, value = time.monotonic(), rig.counters("traffic").get("reports_received")
    if getattr(rig, "_last_count", None) != value:
        rig._last_count, rig._since = value, now
    return value is not None and now - rig._since >= quiet_s


@pytest.fixture(scope="module")
def fuzz_rig(graph, threat_alone):
    rig = StackRig(graph.node, graph.start_node)
    rig.batch = []

    def take(r, t):  # each batch goes out once, in the next feed
        batch, r.batch = r.batch, []
        return batch

    rig.extra = take
    # what the adapter has received before the fuzz (reports sent before the match are lost):
    # counted from a pause, once its counters have settled
    rig.paused = True
    assert graph.node.spin_until(lambda: rig.counters("traffic").get("reports_received") == str(rig.sent_reports)
                                 or _settled(rig), 20.0)
    rig.baseline = (rig.sent_reports, int(rig.counters("traffic")["reports_received"]))
    rig.paused = False
    yield rig
    rig.stop()


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large, HealthCheck.large_base_example])
@given(batch=st.lists(REPORT, min_size=FUZZ_BATCH, max_size=FUZZ_BATCH))
def test_ten_thousand_fuzzed_reports_never_blind_the_node(fuzz_rig, threat_alone, batch):
    rig = fuzz_rig
    steady = threat_alone[-1]
    t_sent = rig.now_s()
    rig.batch = [fuzzed(rig, case) for case in batch]
    got = rig.cycles(1, t_sent + PERIOD_S)  # the first cycle that has heard the batch
    assert all(m.valid for m in got), [m.reason for m in got]
    assert [m.code for m in got] == [steady], [m.code for m in got]
    assert rig.adapter.alive() and rig.advisor.alive()


def test_every_fuzzed_report_is_counted_by_reason(fuzz_rig):
    """After the fuzz: the adapter's counters add up to what it received, and the node's
    refused counters are by kind (run after the fuzz test in this module)."""
    rig = fuzz_rig
    rig.extra, rig.threat = None, False  # nothing more is sent

    def counted() -> int:
        c = rig.counters("traffic")
        return int(c.get("reports_used", 0)) + sum(int(v) for k, v in c.items() if k.startswith("dropped."))

    def received() -> int:
        return int(rig.counters("traffic").get("reports_received", -1))

    sent0, received0 = rig.baseline
    assert rig.sent_reports - sent0 >= 10000
    # every report sent since the match reached the adapter and is used (forwarded) or dropped
    # under its reason
    assert rig.node.spin_until(lambda: counted() == received() and received() - received0 == rig.sent_reports - sent0,
                               20.0), (counted(), received(), rig.sent_reports, rig.baseline)
    c = rig.counters("traffic")
    assert int(c["dropped.position not finite"]) > 0 and int(c["dropped.longitude out of range"]) > 0
    assert int(c["dropped.no data time"]) > 0 and int(c["forwarded_without_velocity.velocity invalid"]) > 0
    assert rig.node.spin_until(lambda: rig.counters("advisories"), 10.0)
    a = rig.counters("advisories")
    assert int(a["refused.non-finite value"]) > 0 and int(a["refused.outside the speed envelope"]) > 0
    assert int(a["degraded_cycles"]) > 0  # fuzzed tracks near the ownship that could not be used
