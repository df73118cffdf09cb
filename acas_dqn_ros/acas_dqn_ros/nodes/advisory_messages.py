"""The advisory node's messages as rosidl objects: an AircraftState as the core's StateReport,
a cycle's result as an Advisory. The node itself reads and writes the same messages as CDR
bytes (`acas_dqn_ros.wire`, for speed); these are the reference that module is tested against
(tests/ros/test_wire.py), and what code holding message objects (bags, tests) uses."""
from __future__ import annotations

from acas_msgs_py.msg import Advisory, AircraftState, TrackStatus

from ..common import s_to_stamp, stamp_to_s
from ..core.advisor import MODE_NAMES, MODE_SENSE
from ..core.cycle import CycleResult, StateReport
from ..core.world import alert_bank


def report_of(msg: AircraftState) -> StateReport:
    return StateReport(msg.aircraft_id, stamp_to_s(msg.header.stamp), msg.header.frame_id, msg.position.x,
                       msg.position.y, msg.heading_rad, msg.ground_speed_mps, msg.position.z, msg.vertical_speed_mps,
                       bool(msg.altitude_unknown))


def advisory_msg(result: CycleResult, frame_id: str, policy: str, fusion: str) -> Advisory:
    msg = Advisory()
    s_to_stamp(result.t_s, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.code, msg.valid, msg.reason = int(result.code), bool(result.valid), result.reason
    msg.commanded_bank_deg = alert_bank(result.code) if result.valid else float("nan")
    msg.q_values = result.q_values.astype("float32")
    msg.intruder_ids = list(result.intruder_ids)
    msg.tau_s = [float(v) for v in result.tau_s]
    msg.co_altitude_assumed = list(result.co_altitude_assumed)
    msg.policy, msg.fusion = policy, fusion
    msg.tracks = [TrackStatus(aircraft_id=t.aircraft_id, status=int(t.status), age_s=float(t.age_s),
                              range_m=float(t.range_m), threat_possible=bool(t.threat_possible),
                              refused_reports=min(int(t.refused_reports), 2**32 - 1), reason=t.reason)
                  for t in result.tracks]
    msg.degraded = bool(result.degraded)
    msg.mode, msg.mode_name, msg.last_sense = int(result.mode), MODE_NAMES[result.mode], int(MODE_SENSE[result.mode])
    return msg
