"""Named QoS profiles, one per kind of stream."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Aircraft states: reliable, and deep enough that a burst of one state per intruder (all
# intruders share intruders/state) is never overwritten before the advisory node reads it.
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)

# Advisories (publisher): reliable, transient-local with a history of one, so a late joiner
# (an autopilot restarting, an echo started later) gets the advisory in force, and only it,
# including the final invalid one.
ADVISORY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)

# ownship_dynamics' acknowledgement of the advisory it flies: reliable, transient-local with
# a history of one, so a sim_clock that matches late still learns the latest.
APPLIED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

# Encounter status and markers: monitoring streams, newest wins.
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
MARKER_QOS = STATUS_QOS

# /clock: what rclpy's time source subscribes with.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)

# Subscribers of advisories that must see every one (a monitor, acas-sim, an autopilot):
# the same QoS with a deeper queue, so a burst at a high time scale is never overwritten.
ADVISORY_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)

# /diagnostics: what diagnostic_aggregator and rqt_robot_monitor subscribe with.
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
