"""The advisory cycle: inputs in, a cycle due, complete or timed out, an advisory out.

This is the advisory node's logic without ROS, so it is tested without DDS and without a
wall clock. The node converts each state message into a `StateReport`, offers it here,
and asks `step(now_s)` on every message and timer tick; `step` returns the cycle's
`CycleResult` when one is due, which the node turns into an Advisory message.

When a cycle runs: every advisory period starts at a `PeriodClock` boundary t_c. Its
cycle runs as soon as every input is stamped at or after t_c (the states that complete
it have arrived), or at t_c + max_wait_s with whatever there is. A cycle is invalid when
any input is missing, stale (older than max_state_age_s at t_c) or was refused since the
last cycle (bad values, wrong frame, out-of-order or future stamps): its reason lists
every problem. The mode in force is carried from valid cycle to valid cycle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .actions import COC, INVALID_CODE, NUM_ACTIONS
from .advisor import INITIAL_MODE, Advisor
from .timing import PeriodClock
from .world import Kinematics, relative_states_at, vertical_at

MAX_REASON_CHARS = 1000
"""Bound of an invalid advisory's reason: every problem is listed up to here, then a count."""

STAMP_TOL_S = 1e-9


def bounded_reason(problems: list[str], limit: int = MAX_REASON_CHARS) -> str:
    """Problems joined with '; ' (duplicates once), cut at whole problems to stay under
    limit characters, with a count of what was left out."""
    problems = list(dict.fromkeys(problems))
    out: list[str] = []
    used = 0
    for i, p in enumerate(problems):
        more = f"; and {len(problems) - i} more problem(s)"
        if used + len(p) + 2 > limit - len(more):
            return "; ".join(out) + more if out else (p[:limit - len(more) - 3] + "..." + more)
        out.append(p)
        used += len(p) + 2
    return "; ".join(out)


@dataclass(frozen=True)
class StateReport:
    """One aircraft state as a message carries it (local ENU frame, REP 103 heading)."""

    aircraft_id: str
    t_s: float
    frame_id: str
    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float
    z_m: float = 0.0
    vz_mps: float = 0.0
    altitude_unknown: bool = False


@dataclass
class CycleLimits:
    """What the cycle accepts and how long it waits (the advisory node's parameters)."""

    frame_id: str = "map"
    max_state_age_s: float = 1.0
    max_wait_s: float = 0.5
    intruder_timeout_s: float = 15.0
    max_future_s: float = 0.5
    max_position_m: float = 1.0e6
    speed_tolerance_mps: float = 2.0


@dataclass(frozen=True)
class CycleResult:
    """One cycle's advisory: valid with its code, or invalid with every reason."""

    t_s: float
    valid: bool
    code: int
    mode: int
    q_values: np.ndarray
    intruder_ids: tuple[str, ...]
    reason: str = ""
    tau_s: tuple[float, ...] = ()
    """Per intruder_ids: tau (s) as the policy read it; NaN for a 2-D policy."""
    co_altitude_assumed: tuple[str, ...] = ()
    """Intruders treated as co-altitude because an altitude (theirs or the ownship's) is unknown."""


def check_report(report: StateReport, limits: CycleLimits, speed_range: tuple[float, float]) -> list[str]:
    """Every reason a state cannot be used, whatever the history (empty: usable)."""
    problems = []
    if report.frame_id != limits.frame_id:
        problems.append(f"unknown frame {report.frame_id[:64]!r} (expected {limits.frame_id!r})")
    values = {"position.x": report.x_m, "position.y": report.y_m, "heading_rad": report.heading_rad,
              "ground_speed_mps": report.speed_mps}
    if not report.altitude_unknown:
        values.update({"position.z": report.z_m, "vertical_speed_mps": report.vz_mps})
    for name, value in values.items():
        if not math.isfinite(value):
            problems.append(f"non-finite {name} ({value})")
    for name in ("position.x", "position.y"):
        if math.isfinite(values[name]) and abs(values[name]) > limits.max_position_m:
            problems.append(f"{name} {values[name]:.6g} m beyond +-{limits.max_position_m:.0f} m")
    lo, hi = speed_range
    if math.isfinite(report.speed_mps) and not lo <= report.speed_mps <= hi:
        problems.append(f"ground speed {report.speed_mps:.6g} m/s outside {lo:.1f}..{hi:.1f} m/s")
    return problems


@dataclass
class CycleCounters:
    """What diagnostics report about the cycles so far."""

    valid_cycles: int = 0
    invalid_cycles: int = 0
    last_valid: bool | None = None
    last_code: int | None = None
    last_invalid_reason: str = ""


class AdvisoryCycle:
    """Inputs, schedule and decision of the advisory node (one ownship, its intruders)."""

    def __init__(self, advisor: Advisor, clock: PeriodClock, limits: CycleLimits | None = None,
                 initial_mode: int = INITIAL_MODE):
        self.advisor = advisor
        self.clock = clock
        self.limits = limits or CycleLimits()
        mc = advisor.model_config
        self.model_speed = (mc.speed_min_mps, mc.speed_max_mps)
        self.mode = int(initial_mode) if advisor.space.kind == "coherent" else INITIAL_MODE
        self.ownship: Kinematics | None = None
        self.intruders: dict[str, Kinematics] = {}
        self.last_stamp: dict[str, float] = {}
        self.refused: list[str] = []
        self.intruder_ever = False
        self.next_cycle_s: float | None = None
        self.counters = CycleCounters()

    # ------------------------------------------------------------------ input
    @property
    def accept_speed(self) -> tuple[float, float]:
        tol = self.limits.speed_tolerance_mps
        return max(0.0, self.model_speed[0] - tol), self.model_speed[1] + tol

    def refuse(self, problem: str) -> None:
        """A problem the next cycle must report (an unreadable message, say)."""
        self.refused.append(problem)

    def _accept(self, report: StateReport, who: str, now_s: float) -> Kinematics | None:
        problems = check_report(report, self.limits, self.accept_speed)
        last = self.last_stamp.get(who)
        if last is not None and report.t_s < last:
            problems.append(f"out-of-order stamp {report.t_s:.3f} s (latest {last:.3f} s)")
        elif now_s > 0.0 and report.t_s > now_s + self.limits.max_future_s:  # 0: no clock yet
            problems.append(f"stamp {report.t_s:.3f} s ahead of the clock ({now_s:.3f} s)")
        if problems:
            self.refused.extend(f"{who[:64]}: {p}" for p in problems)
            return None
        self.last_stamp[who] = report.t_s
        speed = min(max(float(report.speed_mps), self.model_speed[0]), self.model_speed[1])
        known = not report.altitude_unknown
        return Kinematics(report.t_s, report.x_m, report.y_m, report.heading_rad, speed,
                          float(report.z_m) if known else 0.0, float(report.vz_mps) if known else 0.0, known)

    def offer_ownship(self, report: StateReport, now_s: float) -> bool:
        """Take an ownship state; False (and a reason for the next cycle) when refused."""
        kin = self._accept(report, "ownship", now_s)
        if kin is not None:
            self.ownship = kin
        return kin is not None

    def offer_intruder(self, report: StateReport, now_s: float) -> bool:
        """Take an intruder state (keyed by its aircraft_id)."""
        if not report.aircraft_id:
            self.refused.append("intruder state with an empty aircraft_id")
            return False
        kin = self._accept(report, report.aircraft_id, now_s)
        if kin is not None:
            self.intruders[report.aircraft_id] = kin
            self.intruder_ever = True
        return kin is not None

    # ------------------------------------------------------------------ schedule
    def restart_schedule(self) -> None:
        """Cycles resume from the next boundary (a managed node activated again)."""
        self.next_cycle_s = None

    def is_complete(self, t_c: float) -> bool:
        """Every input of cycle t_c has arrived: the ownship and every current intruder
        stamped at or after t_c."""
        if self.ownship is None or self.ownship.t_s < t_c - STAMP_TOL_S or not self.intruders:
            return False
        return all(k.t_s >= t_c - STAMP_TOL_S for k in self.intruders.values()
                   if t_c - k.t_s < self.limits.intruder_timeout_s)

    def due(self, now_s: float) -> float | None:
        """The time of the cycle to run now, or None (not yet its time, still waiting)."""
        if now_s <= 0.0:
            return None  # sim time not started
        if self.next_cycle_s is None:
            self.next_cycle_s = self.clock.boundary_at_or_after(now_s)
        t_c = self.next_cycle_s
        if now_s < t_c:
            return None
        if not self.is_complete(t_c) and now_s < t_c + self.limits.max_wait_s:
            return None
        return t_c

    def _advance_schedule(self, t_c: float, now_s: float) -> None:
        # from the clock, not t_c + period: sums of periods drift off the boundaries (at
        # wall-clock times of 1.8e9 s one addition of 0.1 s can be off by 2e-7 s)
        self.next_cycle_s = self.clock.next_boundary_after(t_c)
        if now_s >= self.next_cycle_s + self.clock.period_s:  # fell behind (paused clock, jump)
            self.next_cycle_s = self.clock.boundary_at_or_after(now_s)

    def step(self, now_s: float) -> CycleResult | None:
        """Run the cycle that is due at now_s, if any, and schedule the next one. Never
        raises: an internal error gives an invalid advisory that says so."""
        t_c = self.due(now_s)
        if t_c is None:
            return None
        try:
            result = self.run(t_c)
        except Exception as exc:  # the cycle must not stop the schedule
            result = self.invalid(t_c, f"internal error: {exc!r}")
        self._advance_schedule(t_c, now_s)
        return result

    # ------------------------------------------------------------------ decision
    def current_ids(self) -> list[str]:
        return sorted(self.intruders)

    def run(self, t_c: float) -> CycleResult:
        """The advisory of cycle t_c from the inputs held now."""
        reasons = list(dict.fromkeys(self.refused))
        self.refused.clear()
        lim = self.limits
        for who in [k for k, v in self.intruders.items() if t_c - v.t_s >= lim.intruder_timeout_s]:
            del self.intruders[who]  # left the area
        ids = self.current_ids()
        if self.ownship is None:
            reasons.append("no ownship state received")
        elif t_c - self.ownship.t_s > lim.max_state_age_s:
            reasons.append(f"ownship state {t_c - self.ownship.t_s:.2f} s old (max {lim.max_state_age_s} s)")
        if not ids and not self.intruder_ever:
            reasons.append("no intruder state received")
        for who in ids:
            age = t_c - self.intruders[who].t_s
            if age > lim.max_state_age_s:
                reasons.append(f"{who}: state {age:.2f} s old (max {lim.max_state_age_s} s)")
        if reasons:
            return self.invalid(t_c, bounded_reason(reasons), ids)
        taus, assumed = (), ()
        if ids:
            intruders = [self.intruders[i] for i in ids]
            states = relative_states_at(self.ownship, intruders, t_c)
            h, vz_own, vz_int = vertical_at(self.ownship, intruders, t_c)
            # an unknown altitude (NaN h) gives tau 0: co-altitude; a 2-D policy reads no tau
            tau = self.advisor.tau_s(h, vz_own, vz_int) if getattr(self.advisor, "vertical", False) else None
            code, mode, fused = self.advisor.decide_fused(states, self.mode, tau_s=tau)
            q = np.full(NUM_ACTIONS, np.nan) if fused is None else np.asarray(fused, dtype=np.float64)
            taus = tuple(float(v) for v in (np.full(len(ids), np.nan) if tau is None else tau))
            assumed = tuple(i for i, v in zip(ids, h) if not np.isfinite(v))
        else:  # every intruder has left
            code, mode, q = COC, INITIAL_MODE, np.full(NUM_ACTIONS, np.nan)
        self.mode = int(mode)
        c = self.counters
        c.valid_cycles += 1
        c.last_valid, c.last_code = True, int(code)
        return CycleResult(t_c, True, int(code), self.mode, q, tuple(ids), tau_s=taus, co_altitude_assumed=assumed)

    def invalid(self, t_s: float, reason: str, ids: list[str] | None = None) -> CycleResult:
        """An advisory that must not be followed; the mode in force stays as it was."""
        reason = reason[:MAX_REASON_CHARS]
        c = self.counters
        c.invalid_cycles += 1
        c.last_valid, c.last_code, c.last_invalid_reason = False, INVALID_CODE, reason
        return CycleResult(max(t_s, 0.0), False, INVALID_CODE, self.mode, np.full(NUM_ACTIONS, np.nan),
                           tuple(self.current_ids() if ids is None else ids), reason)

    def input_ages_s(self, now_s: float) -> dict[str, float]:
        ages = {"ownship": now_s - self.ownship.t_s} if self.ownship is not None else {}
        ages.update({who: now_s - k.t_s for who, k in self.intruders.items()})
        return ages
