"""The advisory node's health on /diagnostics (what diagnostic_aggregator and
rqt_robot_monitor read): OK while cycles are valid and every track that could be a threat is
used, WARN when the last cycle was invalid (the ownship's state missing, stale or bad), was
degraded (a nearby track could not be used), or none has run yet, ERROR after an internal
error. Refused reports are counted by kind (`refused.<kind>`), tracks by status."""
from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..core.actions import advisory_label
from ..core.advisor import MODE_NAMES
from ..core.cycle import REFUSAL_KINDS, AdvisoryCycle


class CycleRate:
    """Cycles per wall-clock second over the last 20 cycles."""

    def __init__(self, window: int = 20):
        self.window = window
        self.stamps: list[float] = []

    def tick(self) -> None:
        self.stamps.append(time.monotonic())
        del self.stamps[:-self.window]

    def hz(self) -> float:
        s = self.stamps
        return (len(s) - 1) / (s[-1] - s[0]) if len(s) > 1 and s[-1] > s[0] else 0.0


def diagnostic_status(name: str, policy_name: str, cycle: AdvisoryCycle, rate: CycleRate,
                      now_s: float) -> DiagnosticStatus:
    c = cycle.counters
    status = DiagnosticStatus(name=name, hardware_id=policy_name)
    if c.last_valid is None:
        status.level, status.message = DiagnosticStatus.WARN, "no advisory cycle yet"
    elif c.last_valid and c.last_degraded_by:
        status.level = DiagnosticStatus.WARN
        status.message = (f"advisory {advisory_label(c.last_code)}, degraded: not used "
                          f"{', '.join(c.last_degraded_by)[:160]}")
    elif c.last_valid:
        status.level, status.message = DiagnosticStatus.OK, f"advisory {advisory_label(c.last_code)}"
        if not cycle.traffic_heard:
            status.level, status.message = DiagnosticStatus.WARN, status.message + " (no traffic heard yet)"
    elif c.last_invalid_reason.startswith("internal error"):
        status.level, status.message = DiagnosticStatus.ERROR, c.last_invalid_reason[:200]
    else:
        status.level, status.message = DiagnosticStatus.WARN, f"invalid: {c.last_invalid_reason[:200]}"
    values = {"policy": policy_name, "policy_kind": cycle.advisor.space.kind,
              "mode": MODE_NAMES[cycle.mode], "cycle_rate_hz_wall": f"{rate.hz():.3f}",
              "advisory_period_s": f"{cycle.clock.period_s:g}", "valid_cycles": str(c.valid_cycles),
              "invalid_cycles": str(c.invalid_cycles), "last_invalid_reason": c.last_invalid_reason[:500],
              "intruders": str(len(cycle.tracks)), "coc_margin": f"{cycle.advisor.coc_margin:g}",
              "reversal_margin": f"{cycle.advisor.reversal_margin:g}",
              "fusion": cycle.advisor.fusion, "degraded_cycles": str(c.degraded_cycles),
              "degraded_by": ", ".join(c.last_degraded_by)[:500],
              "tracks_used": str(c.tracks_by_status[0]), "tracks_coasting": str(c.tracks_by_status[1]),
              "tracks_not_used": str(c.tracks_by_status[2]), "traffic_heard": str(cycle.traffic_heard).lower(),
              "envelope.own_speed_mps": "%g..%g" % cycle.accept_speed("ownship"),
              "envelope.intruder_speed_mps": "%g..%g" % cycle.accept_speed("intruder")}
    values.update({f"refused.{kind}": str(c.refused.get(kind, 0)) for kind in REFUSAL_KINDS})
    values.update({f"input_age_s.{who}": f"{age:.3f}" for who, age in sorted(cycle.input_ages_s(now_s).items())})
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status


def diagnostic_array(stamp, status: DiagnosticStatus) -> DiagnosticArray:
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    arr.status = [status]
    return arr
