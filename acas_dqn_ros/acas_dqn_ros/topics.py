"""The names of the product's ROS streams, one place for nodes, tools, bags and tests.

Relative names, so a namespace (`/uav1`) isolates an aircraft's graph. ROS-free: importing
it never imports rclpy.
"""
from __future__ import annotations

OWNSHIP_STATE = "ownship/state"
INTRUDER_STATES = "intruders/state"
INTRUDER_ARRAY = "intruders/state_array"
ADVISORY = "advisory"
ADVISORY_APPLIED = "ownship/advisory_applied"
"""ownship_dynamics' acknowledgement (std_msgs/Header, the stamp of the advisory it flies):
what a lockstep sim_clock waits for before it lets a period end."""
ENCOUNTER_STATUS = "encounter/status"
ENCOUNTER_MARKERS = "encounter/markers"
TRAFFIC_REPORTS = "traffic/reports"
TRAFFIC_REPORT_ARRAY = "traffic/report_array"
OWNSHIP_ODOMETRY = "ownship/odometry"
OWNSHIP_FIX = "ownship/fix"
OWNSHIP_VELOCITY = "ownship/velocity"
GEODETIC_REFERENCE = "geodetic_reference"
"""The traffic adapter's defaults (each also a parameter of traffic_adapter)."""
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"

TYPE_OF = {
    OWNSHIP_STATE: "acas_msgs_py/msg/AircraftState",
    INTRUDER_STATES: "acas_msgs_py/msg/AircraftState",
    INTRUDER_ARRAY: "acas_msgs_py/msg/AircraftStateArray",
    ADVISORY: "acas_msgs_py/msg/Advisory",
    ENCOUNTER_STATUS: "acas_msgs_py/msg/EncounterStatus",
    TRAFFIC_REPORT_ARRAY: "acas_msgs_py/msg/TrafficReportArray",
    OWNSHIP_ODOMETRY: "nav_msgs/msg/Odometry",
}
"""Message type of each stream ('package/msg/Name')."""

RECORDED_TOPICS = (OWNSHIP_STATE, INTRUDER_STATES, INTRUDER_ARRAY, ADVISORY, ENCOUNTER_STATUS, TRAFFIC_REPORT_ARRAY,
                   OWNSHIP_ODOMETRY)
"""The streams a bag of an encounter holds."""

SHUTDOWN_REASON = "advisory node shutting down"
"""The reason of the invalid advisory an advisory node leaves as its last message."""
DEACTIVATED_REASON = "advisory node deactivated"
"""The reason of the invalid advisory a managed node publishes when it is deactivated."""


def stream_of(topic: str) -> str | None:
    """The relative stream name of a resolved topic ('/uav1/advisory' -> 'advisory')."""
    for name in TYPE_OF:
        if topic == name or topic.endswith("/" + name):
            return name
    return None
