"""A cycle's result as an Advisory message object. The node itself publishes the same message
as CDR bytes (`acas_dqn_ros.wire.advisory_bytes`, for speed); this is the reference that is
tested against (tests/ros/test_wire.py), and what code holding message objects (bags) uses."""
from __future__ import annotations

from acas_msgs_py.msg import Advisory, TrackStatus

from ..common import s_to_stamp
from ..core.advisor import MODE_NAMES, MODE_SENSE
from ..core.cycle import CycleResult
from ..core.world import alert_bank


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
                              refused_reports=min(int(t.refused_reports), 2**32 - 1), reason=t.reason,
                              straight_belief=float(t.straight_belief))
                  for t in result.tracks]
    msg.degraded = bool(result.degraded)
    msg.mode, msg.mode_name, msg.last_sense = int(result.mode), MODE_NAMES[result.mode], int(MODE_SENSE[result.mode])
    return msg
