"""traffic_adapter: a drone stack's inputs in, the advisory node's inputs out.

Traffic reports in WGS84 (acas_msgs_py/TrafficReport or TrafficReportArray, what a bridge
from PX4's TransponderReport or MAVROS' ADSBVehicle gives; `core.traffic` has both
conversions) become intruder states in the local ENU frame, around one stated geodetic
reference; the ownship comes from nav_msgs/Odometry, or from sensor_msgs/NavSatFix plus an
ENU velocity (geometry_msgs/TwistStamped). Reports that cannot be used are dropped and
counted by reason on /diagnostics, and a report with a position but no usable velocity is
forwarded with NaN heading and speed (the advisory node lists such a track as not used and
flags a nearby one); the node never dies on a message. How old a report may be is the
advisory node's to judge (its coast_limit_s and intruder_timeout_s): the states carry the
time of their data (the report's stamp less its time since last contact).

A node of its own rather than inputs of the advisory node: the advisory node stays an
adapter of the advisory cycle, a stack that already publishes AircraftState pays nothing,
and every consumer of the local frame (the advisory node, a monitor, a logger) shares the
one reference this node publishes on `geodetic_reference`.
"""
from __future__ import annotations

import math
from collections import Counter

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import NavSatFix, NavSatStatus

from acas_msgs_py.msg import AircraftState, AircraftStateArray, TrafficReport, TrafficReportArray

from .. import topics
from ..common import StartupError, declare, now_s, reject_runtime_changes, run_node, s_to_stamp, stamp_to_s
from ..core.traffic import (DROP_REASONS, NO_VELOCITY_REASONS, GeodeticReference, LocalState, Traffic, from_mavros_adsb_vehicle,
                            from_px4_transponder_report, ownship_from_fix, ownship_from_odometry, traffic_to_state)
from ..qos import DIAGNOSTICS_QOS, STATE_QOS

REFERENCE_SOURCES = ("parameters", "first_fix", "topic")
TRAFFIC_INPUTS = {"acas": None, "mavros": ("mavros_msgs.msg", "ADSBVehicle", from_mavros_adsb_vehicle),
                  "px4": ("px4_msgs.msg", "TransponderReport", from_px4_transponder_report)}
"""The type of the traffic_topic stream: acas_msgs_py/TrafficReport (and the array on
traffic_array_topic), MAVROS' ADSBVehicle (heading in degrees) or PX4's TransponderReport
(heading in radians), read with their own conversion in core.traffic."""
OWNSHIP_INPUTS = ("odometry", "navsatfix", "none")
INPUT_QOS = ("reliable", "sensor_data")

# The reference every node of the vehicle must share: the newest one, to late joiners too.
REFERENCE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)


def traffic_of(msg: TrafficReport) -> Traffic:
    return Traffic(int(msg.icao_address), msg.callsign, stamp_to_s(msg.header.stamp), msg.latitude_deg,
                   msg.longitude_deg, msg.position_valid, msg.altitude_m, msg.altitude_valid, msg.track_rad,
                   msg.track_valid, msg.horizontal_speed_mps, msg.horizontal_velocity_valid, msg.vertical_speed_mps,
                   msg.vertical_velocity_valid, msg.time_since_last_contact_s)


def state_msg(state: LocalState, frame_id: str) -> AircraftState:
    msg = AircraftState()
    s_to_stamp(state.t_s, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.aircraft_id = state.aircraft_id
    msg.position.x, msg.position.y, msg.position.z = state.x_m, state.y_m, state.z_m
    msg.heading_rad, msg.ground_speed_mps = state.heading_rad, state.ground_speed_mps
    msg.vertical_speed_mps, msg.altitude_unknown = state.vertical_speed_mps, state.altitude_unknown
    return msg


class TrafficAdapter(Node):
    def __init__(self):
        super().__init__("traffic_adapter")
        try:
            self._declare()
        except ValueError as exc:
            raise StartupError(f"traffic_adapter: {exc}") from exc
        reject_runtime_changes(self)
        self.dropped: Counter = Counter()
        self.forwarded_without_velocity: Counter = Counter()
        self.ownship_dropped: Counter = Counter()
        self.published = 0
        self.received = 0
        self.velocity: tuple[float, tuple[float, float, float]] | None = None
        in_qos = qos_profile_sensor_data if self.input_qos == "sensor_data" else STATE_QOS
        self.pub_state = self.create_publisher(AircraftState, topics.INTRUDER_STATES, STATE_QOS)
        self.pub_array = self.create_publisher(AircraftStateArray, topics.INTRUDER_ARRAY, STATE_QOS)
        self.pub_own = self.create_publisher(AircraftState, topics.OWNSHIP_STATE, STATE_QOS)
        self.pub_ref = self.create_publisher(NavSatFix, self.reference_topic, REFERENCE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, DIAGNOSTICS_QOS)
        if self.traffic_input == "acas":
            self.create_subscription(TrafficReport, self.traffic_topic, self._on_report, in_qos)
            self.create_subscription(TrafficReportArray, self.traffic_array_topic, self._on_report_array, in_qos)
        else:
            self.create_subscription(self.foreign_type, self.traffic_topic, self._on_foreign_report, in_qos)
        if self.ownship_input == "odometry":
            self.create_subscription(Odometry, self.odometry_topic, self._on_odometry, in_qos)
        elif self.ownship_input == "navsatfix":
            self.create_subscription(NavSatFix, self.fix_topic, self._on_fix, in_qos)
            self.create_subscription(TwistStamped, self.velocity_topic, self._on_velocity, in_qos)
        if self.reference_source == "topic":
            self.create_subscription(NavSatFix, self.reference_topic, self._on_reference, REFERENCE_QOS)
        if self.reference is not None:
            self._publish_reference()
        self.create_timer(1.0 / self.diagnostics_rate_hz, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        where = ("parameters: " + self._ref_text()) if self.reference else f"{self.reference_source} (not yet known)"
        self.get_logger().info(f"traffic adapter ready: reference from {where}; ownship from {self.ownship_input}; "
                               f"states in frame {self.frame_id!r}")

    def _declare(self) -> None:
        self.frame_id = declare(self, "frame_id", "map", "local ENU frame of the published states", read_only=True)
        self.reference_source = declare(self, "reference_source", "parameters", "where the geodetic origin of the "
                                        "local frame comes from: parameters (reference.*), first_fix (the ownship's "
                                        "first GNSS fix) or topic (another node's geodetic_reference)",
                                        read_only=True, choices=REFERENCE_SOURCES)
        lat = self._declare_unset("reference.latitude_deg", "WGS84 latitude of the local frame's origin, deg")
        lon = self._declare_unset("reference.longitude_deg", "WGS84 longitude of the origin, deg")
        alt = declare(self, "reference.altitude_m", 0.0, "altitude of the origin, m (the reports' altitude datum)",
                      read_only=True)
        self.reference = None
        if self.reference_source == "parameters":
            if math.isnan(lat) or math.isnan(lon):
                raise ValueError("reference_source parameters needs reference.latitude_deg and "
                                 "reference.longitude_deg (or reference_source first_fix or topic)")
            self.reference = GeodeticReference(lat, lon, alt)  # ValueError says what is wrong
        self.traffic_input = declare(self, "traffic_input", "acas", "type of the traffic_topic stream: acas "
                                     "(acas_msgs_py/TrafficReport), mavros (mavros_msgs/ADSBVehicle) or px4 "
                                     "(px4_msgs/TransponderReport)", read_only=True, choices=tuple(TRAFFIC_INPUTS))
        if TRAFFIC_INPUTS[self.traffic_input] is not None:
            module, name, self.foreign_convert = TRAFFIC_INPUTS[self.traffic_input]
            try:
                import importlib
                self.foreign_type = getattr(importlib.import_module(module), name)
            except (ImportError, AttributeError) as exc:
                raise ValueError(f"traffic_input {self.traffic_input} needs {module}.{name}, which is not "
                                 f"installed here ({exc}); source the workspace that provides it") from exc
        self.ownship_input = declare(self, "ownship_input", "odometry", "ownship source: odometry (nav_msgs/"
                                     "Odometry), navsatfix (sensor_msgs/NavSatFix and a TwistStamped ENU velocity) "
                                     "or none", read_only=True, choices=OWNSHIP_INPUTS)
        self.ownship_id = declare(self, "ownship_id", "ownship", "aircraft_id of the published ownship state",
                                  read_only=True)
        self.odometry_frame = declare(self, "odometry_frame", "map", "frame_id odometry poses must be in (the "
                                      "local ENU frame; REP 105 map or odom)", read_only=True)
        self.child_frame = declare(self, "child_frame_id", "base_link", "child_frame_id odometry twists must be in",
                                   read_only=True)
        self.ownship_icao = declare(self, "ownship_icao_address", 0, "the ownship's own ICAO address: its own "
                                    "transponder's reports are dropped (0: none)", read_only=True,
                                    min_value=0, max_value=0xFFFFFF)
        self.max_velocity_age_s = declare(self, "max_velocity_age_s", 1.0, "oldest velocity used with a fix, s",
                                          read_only=True, min_value=0.0, max_value=60.0)
        self.input_qos = declare(self, "input_qos", "reliable", "QoS of the subscriptions: reliable, or "
                                 "sensor_data (best effort, as PX4's uXRCE-DDS bridge and MAVROS publish)",
                                 read_only=True, choices=INPUT_QOS)
        self.diagnostics_rate_hz = declare(self, "diagnostics_rate_hz", 1.0, "counters on /diagnostics per "
                                           "wall-clock second", read_only=True, min_value=0.01, max_value=100.0)
        self.traffic_topic = declare(self, "traffic_topic", topics.TRAFFIC_REPORTS, "TrafficReport input",
                                     read_only=True)
        self.traffic_array_topic = declare(self, "traffic_array_topic", topics.TRAFFIC_REPORT_ARRAY,
                                           "TrafficReportArray input", read_only=True)
        self.odometry_topic = declare(self, "odometry_topic", topics.OWNSHIP_ODOMETRY, "Odometry input",
                                      read_only=True)
        self.fix_topic = declare(self, "fix_topic", topics.OWNSHIP_FIX, "NavSatFix input", read_only=True)
        self.velocity_topic = declare(self, "velocity_topic", topics.OWNSHIP_VELOCITY, "TwistStamped ENU velocity "
                                      "input", read_only=True)
        self.reference_topic = declare(self, "reference_topic", topics.GEODETIC_REFERENCE, "where the reference "
                                       "is published (or read, with reference_source topic)", read_only=True)

    def _declare_unset(self, name: str, description: str) -> float:
        """A float parameter whose default is NaN: not set (declare() refuses non-finite values)."""
        from rcl_interfaces.msg import ParameterDescriptor
        try:
            value = self.declare_parameter(name, math.nan, ParameterDescriptor(description=description,
                                                                               read_only=True)).value
        except Exception as exc:
            raise ValueError(f"parameter {name}: {exc}") from exc
        return float(value)

    # ------------------------------------------------------------------ reference
    def _ref_text(self) -> str:
        r = self.reference
        return f"{r.latitude_deg:.7f} deg, {r.longitude_deg:.7f} deg, {r.altitude_m:.2f} m"

    def _set_reference(self, lat: float, lon: float, alt: float, why: str) -> None:
        self.reference = GeodeticReference(lat, lon, alt)
        self.get_logger().info(f"geodetic reference from {why}: {self._ref_text()}")

    def _publish_reference(self) -> None:
        msg = NavSatFix()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.frame_id
        msg.status.status = NavSatStatus.STATUS_FIX
        msg.latitude, msg.longitude, msg.altitude = (self.reference.latitude_deg, self.reference.longitude_deg,
                                                     self.reference.altitude_m)
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
        self.pub_ref.publish(msg)

    def _on_reference(self, msg: NavSatFix) -> None:
        try:
            if self.reference is None:
                self._set_reference(msg.latitude, msg.longitude, msg.altitude, self.reference_topic)
        except Exception as exc:
            self.get_logger().warn(f"unusable geodetic reference on {self.reference_topic}: {exc}")

    # ------------------------------------------------------------------ traffic
    def _convert(self, msg, read=traffic_of) -> AircraftState | None:
        self.received += 1
        try:
            state, why = traffic_to_state(read(msg), self.reference, self.ownship_icao)
        except Exception as exc:  # a malformed report must never take the node down
            state, why = None, f"unreadable ({type(exc).__name__})"
        if state is None:
            self.dropped[why] += 1
            return None
        if why:
            self.forwarded_without_velocity[why] += 1
        self.published += 1
        return state_msg(state, self.frame_id)

    def _on_report(self, msg: TrafficReport) -> None:
        state = self._convert(msg)
        if state is not None:
            self.pub_state.publish(state)

    def _on_foreign_report(self, msg) -> None:
        """MAVROS' ADSBVehicle is stamped; PX4's TransponderReport carries time since boot, so
        its receipt time stands for it."""
        now = now_s(self)
        received = stamp_to_s(msg.header.stamp) if hasattr(msg, "header") else now
        state = self._convert(msg, lambda m: self.foreign_convert(m, received))
        if state is not None:
            self.pub_state.publish(state)

    def _on_report_array(self, msg: TrafficReportArray) -> None:
        out = AircraftStateArray()
        out.header.stamp, out.header.frame_id = msg.header.stamp, self.frame_id
        out.states = [s for s in (self._convert(r) for r in msg.reports) if s is not None]
        self.pub_array.publish(out)  # an empty array still says "nothing usable at this time"

    # ------------------------------------------------------------------ ownship
    def _publish_ownship(self, state: LocalState) -> None:
        self.pub_own.publish(state_msg(state, self.frame_id))

    def _on_odometry(self, msg: Odometry) -> None:
        try:
            if msg.header.frame_id != self.odometry_frame:
                self.ownship_dropped[f"odometry frame {msg.header.frame_id[:32]!r}"] += 1
                return
            if msg.child_frame_id != self.child_frame:
                self.ownship_dropped[f"odometry child frame {msg.child_frame_id[:32]!r}"] += 1
                return
            p, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
            self._publish_ownship(ownship_from_odometry(stamp_to_s(msg.header.stamp), (p.x, p.y, p.z),
                                                        (q.x, q.y, q.z, q.w), (v.x, v.y, v.z), self.ownship_id))
        except Exception as exc:
            self.ownship_dropped[f"odometry: {str(exc)[:60]}"] += 1

    def _on_velocity(self, msg: TwistStamped) -> None:
        v = msg.twist.linear
        self.velocity = (stamp_to_s(msg.header.stamp), (v.x, v.y, v.z))

    def _on_fix(self, msg: NavSatFix) -> None:
        try:
            if msg.status.status < NavSatStatus.STATUS_FIX:
                self.ownship_dropped["no GNSS fix"] += 1
                return
            if self.reference is None and self.reference_source == "first_fix":
                self._set_reference(msg.latitude, msg.longitude, msg.altitude, "the ownship's first fix")
                self._publish_reference()
            if self.reference is None:
                self.ownship_dropped["no geodetic reference"] += 1
                return
            t = stamp_to_s(msg.header.stamp)
            if self.velocity is None or abs(t - self.velocity[0]) > self.max_velocity_age_s:
                self.ownship_dropped["no velocity at the fix's time"] += 1
                return
            self._publish_ownship(ownship_from_fix(t, msg.latitude, msg.longitude, msg.altitude, self.velocity[1],
                                                   self.reference, self.ownship_id))
        except Exception as exc:
            self.ownship_dropped[f"fix: {str(exc)[:60]}"] += 1

    # ------------------------------------------------------------------ health
    def _publish_diagnostics(self) -> None:
        try:
            status = DiagnosticStatus(name=f"{self.get_fully_qualified_name()}: traffic", hardware_id="traffic_adapter")
            dropped = sum(self.dropped.values()) + sum(self.ownship_dropped.values())
            if self.reference is None:
                status.level, status.message = DiagnosticStatus.WARN, "no geodetic reference yet"
            else:
                status.level = DiagnosticStatus.OK if not dropped else DiagnosticStatus.WARN
                status.message = f"{self.published} reports used, {dropped} inputs dropped"
            values = {"reports_received": str(self.received), "reports_used": str(self.published),
                      "reference": self._ref_text() if self.reference else ""}
            values.update({f"dropped.{reason}": str(self.dropped.get(reason, 0)) for reason in DROP_REASONS})
            values.update({f"dropped.{k}": str(n) for k, n in self.dropped.items() if k not in DROP_REASONS})
            values.update({f"forwarded_without_velocity.{reason}": str(self.forwarded_without_velocity.get(reason, 0))
                           for reason in NO_VELOCITY_REASONS})
            values.update({f"ownship_dropped.{k}": str(n) for k, n in self.ownship_dropped.items()})
            status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
            arr = DiagnosticArray()
            arr.header.stamp = self.get_clock().now().to_msg()
            arr.status = [status]
            self.pub_diag.publish(arr)
        except Exception as exc:
            self.get_logger().warn(f"diagnostics failed: {exc!r}")


def main(args=None) -> int:
    return run_node(TrafficAdapter, args)


if __name__ == "__main__":
    raise SystemExit(main())
