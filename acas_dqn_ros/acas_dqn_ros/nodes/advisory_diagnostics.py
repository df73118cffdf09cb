"""The advisory node's health on /diagnostics (what diagnostic_aggregator and
rqt_robot_monitor read): OK while cycles are valid, WARN when the last cycle was invalid
(inputs missing, stale or bad) or none has run yet, ERROR after an internal error."""
from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..core.actions import advisory_label
from ..core.advisor import MODE_NAMES
from ..core.cycle import AdvisoryCycle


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
    elif c.last_valid:
        status.level, status.message = DiagnosticStatus.OK, f"advisory {advisory_label(c.last_code)}"
    elif c.last_invalid_reason.startswith("internal error"):
        status.level, status.message = DiagnosticStatus.ERROR, c.last_invalid_reason[:200]
    else:
        status.level, status.message = DiagnosticStatus.WARN, f"invalid: {c.last_invalid_reason[:200]}"
    values = {"policy": policy_name, "policy_kind": cycle.advisor.space.kind,
              "mode": MODE_NAMES[cycle.mode], "cycle_rate_hz_wall": f"{rate.hz():.3f}",
              "advisory_period_s": f"{cycle.clock.period_s:g}", "valid_cycles": str(c.valid_cycles),
              "invalid_cycles": str(c.invalid_cycles), "last_invalid_reason": c.last_invalid_reason[:500],
              "intruders": str(len(cycle.intruders)), "coc_margin": f"{cycle.advisor.coc_margin:g}",
              "fusion": cycle.advisor.fusion}
    values.update({f"input_age_s.{who}": f"{age:.3f}" for who, age in sorted(cycle.input_ages_s(now_s).items())})
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    return status


def diagnostic_array(stamp, status: DiagnosticStatus) -> DiagnosticArray:
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    arr.status = [status]
    return arr
