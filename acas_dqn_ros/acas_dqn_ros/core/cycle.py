"""The advisory cycle: inputs in, a cycle due, complete or timed out, an advisory out.

This is the advisory node's logic without ROS, so it is tested without DDS and without a
wall clock. The node converts each state message into a `StateReport`, offers it here,
and asks `step(now_s)` on every message and timer tick; `step` returns the cycle's
`CycleResult` when one is due, which the node turns into an Advisory message.

When a cycle runs: every advisory period starts at a `PeriodClock` boundary t_c. Its
cycle runs as soon as the ownship and every intruder track that was updated within the
last period are stamped at or after t_c, or at t_c + max_wait_s with whatever there is.

Validity depends on the ownship alone: a cycle is invalid when the ownship state is
missing, stale (older than max_state_age_s at t_c) or was refused since the last cycle, or
on an internal error. One bad intruder track never blinds the node. Every track gets a
`TrackStatus` each cycle:

- used: its newest accepted state is at most max_state_age_s old;
- coasting: it missed its updates (or its latest report was unreadable), and its last
  accepted state, at most coast_limit_s old, is dead-reckoned to t_c: the decision uses it;
- not used, with the reason: out of the model's envelope, stale past the coasting limit, or
  no report of it could be used (bad values, unknown frame, ...).

Refused reports are counted against their track (and by reason in `CycleCounters`); they
never invalidate the advisory. A valid advisory is `degraded` when a track that could be a
threat (inside the proximity volume of `CycleLimits`: within proximity_range_m horizontally
and not known to be more than proximity_vertical_m above or below) is not used. A track
unheard for intruder_timeout_s has left and is forgotten. The mode in force is carried from
valid cycle to valid cycle.

For a policy over the intruder's kind (core.kind_belief) every track carries its own belief that
it flies straight, filtered from its heading changes once a period (from the cycle's start,
valid or not), and the decision mixes each intruder's two kinds by its belief.

`CycleLimits` is the one owner of the ages: the traffic adapter forwards reports stamped with
the time of their data and judges no age of its own.
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .actions import COC, INVALID_CODE, NUM_ACTIONS
from .advisor import INITIAL_MODE, Advisor
from .config import DEFAULT_SPEED_TOLERANCE_MPS
from .timing import PeriodClock
from .world import Kinematics, decision_rows_at

MAX_REASON_CHARS = 1000
"""Bound of an invalid advisory's reason: every problem is listed up to here, then a count."""

STAMP_TOL_S = 1e-9

TRACK_USED, TRACK_COASTING, TRACK_NOT_USED = 0, 1, 2
"""Track status codes (acas_msgs_py/TrackStatus USED, COASTING, NOT_USED)."""
TRACK_STATUS_NAMES = ("used", "coasting", "not used")

# Why a report is refused: the keys the counters and /diagnostics use (the text beside each
# refusal says the values). An "envelope" refusal drops the track at once (an aircraft
# outside the modelled speeds cannot be dead-reckoned on states from inside them); any
# other refusal is a bad report, which the track coasts through.
REFUSAL_KINDS = ("unknown frame", "non-finite value", "position out of range", "outside the speed envelope",
                 "out-of-order stamp", "stamp in the future", "empty aircraft_id", "unreadable message")
ENVELOPE_REFUSALS = frozenset({"outside the speed envelope"})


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


class StateReport(NamedTuple):
    """One aircraft state as a message carries it (local ENU frame, REP 103 heading).
    Immutable; a named tuple, since the node builds one per message (a quarter of a frozen
    dataclass's cost)."""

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
    """What the cycle accepts, how long it waits and how old a state may be (the advisory
    node's parameters). The one owner of the ages: max_state_age_s <= coast_limit_s <=
    intruder_timeout_s."""

    frame_id: str = "map"
    max_state_age_s: float = 1.0
    """Oldest ownship state a cycle uses; an intruder state up to this old is 'used' (s)."""
    max_wait_s: float = 0.5
    """How long a cycle waits for the states that complete it (s)."""
    coast_limit_s: float = 10.0
    """Oldest intruder state the decision still dead-reckons ('coasting'); older, the track is
    not used (s). 10 s is two decision periods: a stream that updates once a period (the
    simulators) may miss two updates, a 1 Hz ADS-B feed ten. In 10 s an intruder turning at a
    standard rate (3 deg/s) at 60 m/s, or banking 15 deg at 20 m/s, drifts 130-160 m from its
    dead-reckoned position, about the NMAC radius: longer coasting would answer a position
    that is no longer there."""
    intruder_timeout_s: float = 20.0
    """A track unheard (no report received, usable or not) for this long has left and is
    forgotten (s). Between coast_limit_s and this, a silent track is listed as not used (stale)
    for at least one 5-s period, so the advisory says which track it lost."""
    max_future_s: float = 0.5
    max_position_m: float = 1.0e6
    speed_tolerance_mps: float = DEFAULT_SPEED_TOLERANCE_MPS
    """Speeds this far outside the policy's envelope are clamped onto it; beyond, refused (m/s)."""
    proximity_range_m: float = 5000.0
    """Horizontal size of the proximity volume: a track inside it that cannot be used makes the
    advisory degraded (m). 5 km is the policy's 3 km range plus 25 s at 80 m/s, the fastest
    manned traffic a drone meets at low altitude."""
    proximity_vertical_m: float = 300.0
    """Vertical size of the proximity volume (m): 300 m (about 1,000 ft) is 30 s at the 10 m/s
    vertical rates of light aircraft. A track whose altitude (or the ownship's) is unknown is
    never known to be vertically far."""

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise ValueError("; ".join(problems))

    def problems(self, **changes) -> list[str]:
        """What is wrong with these limits (with changes applied), empty when they are usable."""
        v = {**self.__dict__, **changes}
        out = []
        if not 0.0 <= v["max_state_age_s"] <= v["coast_limit_s"] <= v["intruder_timeout_s"]:
            out.append(f"the ages must satisfy 0 <= max_state_age_s ({v['max_state_age_s']}) <= coast_limit_s "
                       f"({v['coast_limit_s']}) <= intruder_timeout_s ({v['intruder_timeout_s']})")
        for name in ("proximity_range_m", "proximity_vertical_m", "max_position_m"):
            if not v[name] > 0.0:
                out.append(f"{name} must be > 0 (got {v[name]})")
        return out


class TrackStatus(NamedTuple):
    """One intruder track as a cycle saw it (acas_msgs_py/TrackStatus). Immutable; a named
    tuple, since a cycle builds one per track."""

    aircraft_id: str
    status: int
    age_s: float
    """Age at the cycle of its newest accepted state (s); NaN when none was accepted."""
    range_m: float
    """Horizontal range from the ownship at the cycle: the dead-reckoned state for a used or
    coasting track, the last reported position otherwise (m); NaN when unknown."""
    threat_possible: bool
    """Inside the proximity volume, or its position is unknown."""
    reason: str = ""
    """Not used: why; coasting: what it coasts through; empty when used."""
    refused_reports: int = 0
    """Its reports refused since the previous cycle."""
    straight_belief: float = math.nan
    """The belief that it flies straight (a policy over the intruder's kind: core.kind_belief),
    filtered from its heading changes; NaN for other policies."""

    @property
    def in_decision(self) -> bool:
        return self.status != TRACK_NOT_USED


@dataclass(frozen=True)
class CycleResult:
    """One cycle's advisory: valid with its code, or invalid with every reason."""

    t_s: float
    valid: bool
    code: int
    mode: int
    q_values: np.ndarray
    intruder_ids: tuple[str, ...]
    """The tracks the decision used (used and coasting), sorted."""
    reason: str = ""
    tau_s: tuple[float, ...] = ()
    """Per intruder_ids: tau (s) as the policy read it; NaN for a 2-D policy."""
    co_altitude_assumed: tuple[str, ...] = ()
    """Intruders treated as co-altitude because an altitude (theirs or the ownship's) is unknown."""
    tracks: tuple[TrackStatus, ...] = ()
    """Every track held, by aircraft_id."""
    degraded: bool = False
    """Valid, but a track inside the proximity volume could not be used."""

    @property
    def coasted_ids(self) -> tuple[str, ...]:
        return tuple(t.aircraft_id for t in self.tracks if t.status == TRACK_COASTING)


def check_report(report: StateReport, limits: CycleLimits, speed_range: tuple[float, float],
                 who: str = "intruder") -> list[tuple[str, str]]:
    """Every reason a state cannot be used, whatever the history, as (kind, text) pairs with
    kind one of REFUSAL_KINDS (empty: usable)."""
    lo, hi = speed_range
    isfinite, bound = math.isfinite, limits.max_position_m
    x, y, v = report.x_m, report.y_m, report.speed_mps
    if (report.frame_id == limits.frame_id and isfinite(x) and isfinite(y) and isfinite(report.heading_rad)
            and isfinite(v) and abs(x) <= bound and abs(y) <= bound and lo <= v <= hi
            and (report.altitude_unknown or (isfinite(report.z_m) and isfinite(report.vz_mps)))):
        return []  # the usual case, checked without building the descriptions
    problems = []
    if report.frame_id != limits.frame_id:
        problems.append(("unknown frame", f"unknown frame {report.frame_id[:64]!r} (expected {limits.frame_id!r})"))
    values = {"position.x": report.x_m, "position.y": report.y_m, "heading_rad": report.heading_rad,
              "ground_speed_mps": report.speed_mps}
    if not report.altitude_unknown:
        values.update({"position.z": report.z_m, "vertical_speed_mps": report.vz_mps})
    for name, value in values.items():
        if not math.isfinite(value):
            problems.append(("non-finite value", f"non-finite {name} ({value})"))
    for name in ("position.x", "position.y"):
        if math.isfinite(values[name]) and abs(values[name]) > limits.max_position_m:
            problems.append(("position out of range",
                             f"{name} {values[name]:.6g} m beyond +-{limits.max_position_m:.0f} m"))
    if math.isfinite(report.speed_mps) and not lo <= report.speed_mps <= hi:
        problems.append(("outside the speed envelope",
                         f"ground speed {report.speed_mps:.6g} m/s outside the {who} envelope {lo:.1f}..{hi:.1f} m/s"))
    return problems


@dataclass
class CycleCounters:
    """What diagnostics report about the cycles so far."""

    valid_cycles: int = 0
    invalid_cycles: int = 0
    degraded_cycles: int = 0
    last_valid: bool | None = None
    last_code: int | None = None
    last_invalid_reason: str = ""
    last_degraded_by: tuple[str, ...] = ()
    refused: Counter = field(default_factory=Counter)
    """Refused reports by kind (REFUSAL_KINDS), ownship and intruders, since start."""
    tracks_by_status: tuple[int, int, int] = (0, 0, 0)
    """Tracks used, coasting and not used at the last cycle."""


@dataclass
class BeliefTrack:
    """What a track's belief over its kind reads (update_track_beliefs): its newest accepted
    state, the belief, and the state it was last updated from (its time and heading)."""

    kin: Kinematics | None = None
    belief: float = math.nan
    belief_t_s: float = math.nan
    belief_heading_rad: float = math.nan


def update_track_beliefs(belief, tracks, period_s: float) -> None:
    """Each track's belief over its kind, from its newest accepted state (in place; the node's
    cycle and the core's scenario runner both read tracks so): a new track gets the prior; one
    whose newest state is at least half a period newer than the one its belief last used is
    updated with its heading change scaled to one period (a feed that updates faster waits for
    the period's change, one that missed updates gives its mean rate). The speed is the track's
    as the policy reads it."""
    due, changes, speeds = [], [], []
    for track in tracks:
        kin = track.kin
        if kin is None:
            continue
        if track.belief != track.belief:  # NaN: first seen
            track.belief = float(belief.config.prior_straight)
        elif kin.t_s - track.belief_t_s >= 0.5 * period_s:
            turn = math.remainder(kin.heading_rad - track.belief_heading_rad, math.tau)
            due.append(track)
            changes.append(turn * period_s / (kin.t_s - track.belief_t_s))
            speeds.append(kin.speed_mps)
        else:
            continue
        track.belief_t_s, track.belief_heading_rad = kin.t_s, kin.heading_rad
    if due:
        for track, value in zip(due, belief.update([t.belief for t in due], changes, speeds).tolist()):
            track.belief = value


@dataclass
class _Track:
    """What the cycle holds of one intruder track (update_track_beliefs reads its kin and belief
    fields, a BeliefTrack's)."""

    last_heard_s: float
    kin: Kinematics | None = None
    """Newest accepted state."""
    position: tuple[float, float, float, bool] | None = None
    """Newest finite reported position, accepted or not: (x, y, z, altitude known)."""
    problem: str = ""
    """Why its newest report was refused (empty: the newest report was accepted)."""
    envelope: bool = False
    """That refusal put it outside the model's envelope."""
    refused_since_cycle: int = 0
    belief: float = math.nan
    """The belief that it flies straight (a policy over the intruder's kind), and the state it
    was last updated from (its time and heading)."""
    belief_t_s: float = math.nan
    belief_heading_rad: float = math.nan


class AdvisoryCycle:
    """Inputs, schedule and decision of the advisory node (one ownship, its intruders)."""

    def __init__(self, advisor: Advisor, clock: PeriodClock, limits: CycleLimits | None = None,
                 initial_mode: int = INITIAL_MODE):
        self.advisor = advisor
        self.clock = clock
        self.limits = limits or CycleLimits()
        self.model_config = advisor.model_config
        self.mode = int(initial_mode) if advisor.space.kind == "coherent" else INITIAL_MODE
        self.ownship: Kinematics | None = None
        self.tracks: dict[str, _Track] = {}
        self.last_stamp: dict[str, float] = {}
        self.refused: list[str] = []
        """Ownship problems since the last cycle: each makes that cycle invalid."""
        self.traffic_heard = False
        self.next_cycle_s: float | None = None
        self.counters = CycleCounters()
        self._pending_t_c: float | None = None
        self._pending: set[str] = set()
        """Tracks cycle _pending_t_c still waits for (so a message costs O(1), not O(tracks))."""
        self._awaited_any = False
        self._speed_ranges: dict[tuple[str, float], tuple[tuple[float, float], tuple[float, float]]] = {}

    # ------------------------------------------------------------------ input
    def accept_speed(self, who: str) -> tuple[float, float]:
        """Speeds taken from the ownship or an intruder: the policy's envelope widened by the
        tolerance (core.config.EncounterModelConfig.accepted_speed_range)."""
        return self._speed_ranges_of(who)[0]

    def _speed_ranges_of(self, who: str) -> tuple[tuple[float, float], tuple[float, float]]:
        # (accepted, clamped onto), kept: a message would compute them otherwise; the
        # tolerance may change at run time
        key = (who, self.limits.speed_tolerance_mps)
        ranges = self._speed_ranges.get(key)
        if ranges is None:
            ranges = self._speed_ranges[key] = (self.model_config.accepted_speed_range(*key),
                                                self.model_config.speed_range_mps(who))
        return ranges

    def refuse(self, problem: str, ownship: bool = True) -> None:
        """A message that could not be read: an ownship one makes the next cycle invalid; an
        intruder one (it names no track) is counted only."""
        self.counters.refused["unreadable message"] += 1
        if ownship:
            self.refused.append(problem)

    def _check(self, report: StateReport, who: str, now_s: float) -> list[tuple[str, str]]:
        kind = "ownship" if who == "ownship" else "intruder"
        problems = check_report(report, self.limits, self.accept_speed(kind), kind)
        last = self.last_stamp.get(who)
        if last is not None and report.t_s < last:
            problems.append(("out-of-order stamp", f"out-of-order stamp {report.t_s:.3f} s (latest {last:.3f} s)"))
        elif now_s > 0.0 and report.t_s > now_s + self.limits.max_future_s:  # 0: no clock yet
            problems.append(("stamp in the future", f"stamp {report.t_s:.3f} s ahead of the clock ({now_s:.3f} s)"))
        for kind, _ in problems:
            self.counters.refused[kind] += 1
        return problems

    def _kinematics(self, report: StateReport, who: str) -> Kinematics:
        lo, hi = self._speed_ranges_of(who)[1]
        speed = min(max(float(report.speed_mps), lo), hi)
        known = not report.altitude_unknown
        return Kinematics(report.t_s, report.x_m, report.y_m, report.heading_rad, speed,
                          float(report.z_m) if known else 0.0, float(report.vz_mps) if known else 0.0, known)

    def offer_ownship(self, report: StateReport, now_s: float) -> bool:
        """Take an ownship state; False (and a reason that invalidates the next cycle) when refused."""
        problems = self._check(report, "ownship", now_s)
        if problems:
            self.refused.extend(f"ownship: {text}" for _, text in problems)
            return False
        self.last_stamp["ownship"] = report.t_s
        self.ownship = self._kinematics(report, "ownship")
        return True

    def offer_intruder(self, report: StateReport, now_s: float) -> bool:
        """Take an intruder state (keyed by its aircraft_id). A refused one is counted against
        its track (False); it never invalidates the advisory."""
        who = report.aircraft_id
        if not who:
            self.counters.refused["empty aircraft_id"] += 1
            return False
        self.traffic_heard = True
        track = self.tracks.get(who)
        if track is None:
            track = self.tracks[who] = _Track(now_s)
        track.last_heard_s = max(track.last_heard_s, now_s)
        problems = self._check(report, who, now_s)
        only_old = [kind for kind, _ in problems] == ["out-of-order stamp"]  # an old report changes nothing
        if not only_old and math.isfinite(report.x_m) and math.isfinite(report.y_m):
            known = not report.altitude_unknown and math.isfinite(report.z_m)
            track.position = (float(report.x_m), float(report.y_m), float(report.z_m) if known else 0.0, known)
        if problems:
            track.refused_since_cycle += 1
            if not only_old:
                track.problem = bounded_reason([text for _, text in problems], 300)
                track.envelope = any(kind in ENVELOPE_REFUSALS for kind, _ in problems)
            return False
        self.last_stamp[who] = report.t_s
        track.kin = self._kinematics(report, "intruder")
        if self._pending and report.t_s >= self._pending_t_c - STAMP_TOL_S:
            self._pending.discard(who)
        track.problem, track.envelope = "", False
        return True

    # ------------------------------------------------------------------ schedule
    def restart_schedule(self) -> None:
        """Cycles resume from the next boundary (a managed node activated again)."""
        self.next_cycle_s = None

    def is_complete(self, t_c: float) -> bool:
        """Every input of cycle t_c has arrived: the ownship and every track updated within the
        last period stamped at or after t_c (a track that missed an update, or whose newest
        report was refused, is not waited for). Which tracks it waits for is decided once per
        cycle; each accepted state then strikes its track off."""
        if self.ownship is None or self.ownship.t_s < t_c - STAMP_TOL_S or not self.tracks:
            return False
        if self._pending_t_c != t_c:
            recent = self.clock.period_s + self.limits.max_state_age_s
            awaited = [who for who, t in self.tracks.items()
                       if t.kin is not None and not t.problem and t_c - t.kin.t_s < recent]
            self._awaited_any = bool(awaited)
            self._pending = {who for who in awaited if self.tracks[who].kin.t_s < t_c - STAMP_TOL_S}
            self._pending_t_c = t_c
        return self._awaited_any and not self._pending

    def awaits_ownship(self, now_s: float) -> bool:
        """No cycle can run at now_s, whatever intruder state comes, before the ownship's
        state for the next cycle arrives or that cycle's wait ends. Intruder states offered
        later (in order, each with its own arrival time) then give the same cycles as states
        offered at once: the node holds a burst of them until then."""
        t_c = self.next_cycle_s
        if t_c is None or now_s <= 0.0:
            return False
        own = self.ownship
        return (own is None or own.t_s < t_c - STAMP_TOL_S) and now_s < t_c + self.limits.max_wait_s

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
    def track_statuses(self, t_c: float, own: Kinematics | None) -> list[TrackStatus]:
        """The status of every track at cycle t_c (own: the ownship at t_c, None: unknown)."""
        where = None if own is None else (own.x_m, own.y_m, own.z_m, own.altitude_known)
        return self._statuses(t_c, where)[0]

    def _statuses(self, t_c: float, own: tuple[float, float, float, bool] | None):
        """(every track's status at t_c, the kinematics of the tracks the decision uses, their
        positions dead-reckoned to t_c), own the ownship's (x, y, z, altitude known) at t_c or
        None. One pass: each used track is dead-reckoned once, for its range and its decision."""
        lim = self.limits
        coast_limit, fresh, tracks = lim.coast_limit_s, lim.max_state_age_s, self.tracks
        out, used, positions = [], [], []
        for who in sorted(tracks):
            track = tracks[who]
            kin = track.kin
            age = t_c - kin.t_s if kin is not None else math.nan
            refused, track.refused_since_cycle = track.refused_since_cycle, 0
            if kin is not None and not track.envelope and age <= coast_limit:
                if age <= fresh and not track.problem:
                    status, reason = TRACK_USED, ""
                else:
                    status = TRACK_COASTING
                    reason = (f"last report refused ({track.problem}); coasting {age:.1f} s" if track.problem else
                              f"no update for {age:.1f} s (coasting up to {coast_limit:g} s)")
                x, y, z = kin.position_at(t_c)  # dead-reckoned to the cycle
                where = (x, y, z, kin.altitude_known)
                used.append(kin)
                positions.append((x, y, z))
            else:
                status = TRACK_NOT_USED
                if track.envelope:
                    reason = f"out of the envelope: {track.problem}"
                elif kin is None:
                    reason = f"bad report: {track.problem}" if track.problem else "no usable report"
                else:
                    reason = f"stale: state {age:.1f} s old, past the {coast_limit:g} s coasting limit"
                    reason += f" (last report refused: {track.problem})" if track.problem else ""
                where = track.position
            rng, threat = math.nan, True
            if own is not None and where is not None:
                rng = math.hypot(where[0] - own[0], where[1] - own[1])
                vertically_far = where[3] and own[3] and abs(where[2] - own[2]) > lim.proximity_vertical_m
                threat = rng <= lim.proximity_range_m and not vertically_far
            out.append(TrackStatus(who, status, float(age), float(rng), bool(threat), reason, refused, track.belief))
        return out, used, positions

    def run(self, t_c: float) -> CycleResult:
        """The advisory of cycle t_c from the inputs held now."""
        reasons = list(dict.fromkeys(self.refused))
        self.refused.clear()
        lim = self.limits
        for who in [k for k, t in self.tracks.items() if t_c - t.last_heard_s >= lim.intruder_timeout_s]:
            del self.tracks[who]  # left the area
        kind_belief = getattr(self.advisor, "kind_belief", None)
        if kind_belief is not None:
            update_track_beliefs(kind_belief, self.tracks.values(), self.model_config.dt_s)
        own = self.ownship
        if own is None:
            reasons.append("no ownship state received")
        elif t_c - own.t_s > lim.max_state_age_s:
            reasons.append(f"ownship state {t_c - own.t_s:.2f} s old (max {lim.max_state_age_s} s)")
        if reasons:
            return self.invalid(t_c, bounded_reason(reasons))
        tracks, intruders, positions = self._statuses(t_c, (*own.position_at(t_c), own.altitude_known))
        ids = [t.aircraft_id for t in tracks if t.in_decision]
        taus, assumed = (), ()
        if ids:
            rows, h, vz_own, vz_int = decision_rows_at(own, intruders, t_c, positions)
            # an unknown altitude (NaN h) gives tau 0: co-altitude; a 2-D policy reads no tau
            tau = self.advisor.tau_s(h, vz_own, vz_int) if getattr(self.advisor, "vertical", False) else None
            shares = None
            if kind_belief is not None:
                shares = [t.straight_belief for t in tracks if t.in_decision]
            code, mode, fused = self.advisor.decide_fused_rows(rows, self.mode, tau_s=tau, kind_shares=shares)
            q = np.full(NUM_ACTIONS, np.nan) if fused is None else np.asarray(fused, dtype=np.float64)
            taus = (math.nan,) * len(ids) if tau is None else tuple(tau)
            assumed = tuple(i for i, v in zip(ids, h) if not math.isfinite(v))
        else:  # no track the decision can use
            code, mode, q = COC, INITIAL_MODE, np.full(NUM_ACTIONS, np.nan)
        self.mode = int(mode)
        degraded_by = tuple(t.aircraft_id for t in tracks if not t.in_decision and t.threat_possible)
        c = self.counters
        c.valid_cycles += 1
        c.degraded_cycles += bool(degraded_by)
        c.last_valid, c.last_code, c.last_degraded_by = True, int(code), degraded_by
        used = len(intruders)
        coasting = sum(t.status == TRACK_COASTING for t in tracks)
        c.tracks_by_status = (used - coasting, coasting, len(tracks) - used)
        return CycleResult(t_c, True, int(code), self.mode, q, tuple(ids), tau_s=taus, co_altitude_assumed=assumed,
                           tracks=tuple(tracks), degraded=bool(degraded_by))

    def invalid(self, t_s: float, reason: str) -> CycleResult:
        """An advisory that must not be followed; the mode in force stays as it was. The
        tracks' statuses come with it (ranges unknown: the ownship is)."""
        reason = reason[:MAX_REASON_CHARS]
        c = self.counters
        c.invalid_cycles += 1
        c.last_valid, c.last_code, c.last_invalid_reason = False, INVALID_CODE, reason
        try:
            tracks = self.track_statuses(t_s, None)
        except Exception:  # an invalid advisory must always come out
            tracks = []
        return CycleResult(max(t_s, 0.0), False, INVALID_CODE, self.mode, np.full(NUM_ACTIONS, np.nan),
                           tuple(t.aircraft_id for t in tracks if t.in_decision), reason, tracks=tuple(tracks))

    def input_ages_s(self, now_s: float) -> dict[str, float]:
        ages = {"ownship": now_s - self.ownship.t_s} if self.ownship is not None else {}
        ages.update({who: now_s - t.kin.t_s for who, t in self.tracks.items() if t.kin is not None})
        return ages
