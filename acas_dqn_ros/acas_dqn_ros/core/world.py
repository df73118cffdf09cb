"""World-frame motion of the encounter model, for the ROS nodes and scenario runs.

The relative-state transition of `model.EncounterModel` is the paper's equations (3)-(8).
Seen in a local ENU frame it says: during an advisory period every aircraft flies
straight at its heading and speed; at the period's end the ownship's heading changes by
the turn of its true bank, and both speeds take their random-walk step. This module moves
aircraft that way, so the ROS graph, the scenario runner and the trainer share one
dynamics; `tests/core/test_world.py` checks it against `EncounterModel.transition`.

Noise comes from per-aircraft streams seeded by (scenario seed, aircraft index), so a
scenario flown in the ROS graph and the same scenario flown here see the same draws.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .actions import BANK_MEAN_DEG, COC, IS_ALERT, PSI, RANGE, THETA, V_OWN
from .model import EncounterModel, relative_state, segment_min_distance, wrap_angle, wrap_angle_one
from .timing import PeriodClock
from .vertical import window_min_distance


@dataclass(frozen=True)
class Kinematics:
    """Position (ENU, m; z the altitude, up), heading (REP 103, rad), ground speed (m/s) and
    vertical speed (m/s, up) at time t_s; altitude_known False for a track without altitude."""

    t_s: float
    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float
    z_m: float = 0.0
    vz_mps: float = 0.0
    altitude_known: bool = True

    def at(self, t_s: float) -> "Kinematics":
        """Straight-line position at another time inside the same period."""
        x, y, z = self.position_at(t_s)
        return replace(self, t_s=t_s, x_m=x, y_m=y, z_m=z)

    def position_at(self, t_s: float) -> tuple[float, float, float]:
        """(x, y, z) of `at(t_s)` without building a new state (the advisory cycle asks it per track)."""
        dt = t_s - self.t_s
        c, s = _cos_sin(self.heading_rad)
        return self.x_m + self.speed_mps * c * dt, self.y_m + self.speed_mps * s * dt, self.z_m + self.vz_mps * dt


def _cos_sin(angle_rad: float) -> tuple[float, float]:
    """cos and sin of one angle as numpy's would give them (NaN for a non-finite angle, where
    math raises): per element in Python, for the few aircraft of a cycle."""
    if math.isfinite(angle_rad):
        return math.cos(angle_rad), math.sin(angle_rad)
    return math.nan, math.nan


@dataclass(frozen=True)
class VerticalPlan:
    """An aircraft's vertical profile in a scenario: a planned rate (m/s, up), held until the
    altitude level_off_m is reached (None: held throughout). Rates change at period boundaries
    only, like the banks: the period that would pass level_off_m flies the rate that ends on
    it, and the aircraft is level after."""

    rate_mps: float = 0.0
    level_off_m: float | None = None

    def rate_for_period(self, z_m: float, dt_s: float) -> float:
        if self.level_off_m is None or self.rate_mps == 0.0:
            return float(self.rate_mps)
        gap = self.level_off_m - z_m
        if gap * self.rate_mps <= 1e-9:  # at or past the level
            return 0.0
        return float(gap / dt_s) if abs(gap) < abs(self.rate_mps) * dt_s else float(self.rate_mps)


def vertical_at(own: Kinematics, intruders: list[Kinematics], t_s: float):
    """(h (N,), vz_own, vz_int (N,)) of intruders at t_s: intruder minus ownship altitude
    (NaN when either altitude is unknown) and the vertical rates (`intruder.at(t_s).z_m -
    own.at(t_s).z_m` for each intruder)."""
    _, h, vz_own, vz_int = decision_inputs_at(own, intruders, t_s)
    return h, vz_own, vz_int


def decision_inputs_at(own: Kinematics, intruders: list[Kinematics], t_s: float,
                       positions: list[tuple[float, float, float]] | None = None):
    """What a decision reads of intruders at t_s, every aircraft extrapolated in a straight
    line to t_s: (MDP states (N, 5), h (N,), vz_own (N,), vz_int (N,)), the states
    `relative_to(own.at(t_s), intruder.at(t_s))` and the vertical inputs of `vertical_at`.
    positions: the intruders' `position_at(t_s)`, when the caller has them already.
    `decision_rows_at` as arrays."""
    rows, h, vz_own, vz_int = decision_rows_at(own, intruders, t_s, positions)
    return (np.array(rows, dtype=np.float64).reshape(-1, 5), np.array(h, dtype=np.float64),
            np.full(len(rows), vz_own), np.array(vz_int, dtype=np.float64))


def decision_rows_at(own: Kinematics, intruders: list[Kinematics], t_s: float,
                     positions: list[tuple[float, float, float]] | None = None):
    """`decision_inputs_at` as Python values, what an advisory cycle hands on: (states as
    rows [range, theta, psi, v_own, v_int], h list, vz_own (one rate), vz_int list).

    One pass in scalar Python and two numpy calls (the range and the bearing): an advisory
    cycle holds a few dozen tracks, and there each numpy call costs more than its arithmetic
    (after the node's idle period, about 10 us a call with the caches cold). The same values
    as `model.relative_state` bit for bit (float % is the C library's fmod, as numpy's; the
    range and the bearing are numpy's hypot and arctan2, which math's do not match: hypot
    differs in 0.6 % of random pairs, and where numpy runs its AVX-512 kernels atan2 in 7.6 %);
    tests/core/test_world.py holds them to it."""
    ox, oy, oz = own.position_at(t_s)
    oh, ov, own_known = own.heading_rad, own.speed_mps, own.altitude_known
    rows, dxs, dys, h, vz_int = [], [], [], [], []
    nan = math.nan
    for i, (x, y, z) in zip(intruders, positions or [i.position_at(t_s) for i in intruders]):
        dxs.append(x - ox)
        dys.append(y - oy)
        rows.append([0.0, 0.0, wrap_angle_one(i.heading_rad - oh), ov, i.speed_mps])
        known = i.altitude_known
        h.append(z - oz if known and own_known else nan)
        vz_int.append(i.vz_mps if known else 0.0)
    if rows:
        for row, r, bearing in zip(rows, np.hypot(dxs, dys).tolist(), np.arctan2(dys, dxs).tolist()):
            row[0] = r
            row[1] = wrap_angle_one(bearing - oh)
    return rows, h, (own.vz_mps if own_known else 0.0), vz_int


def noise_stream(seed: int, aircraft_index: int) -> np.random.Generator:
    """The noise generator of one aircraft in a seeded scenario (index 0: the ownship)."""
    return np.random.default_rng([int(seed), int(aircraft_index)])


class OwnshipPilot:
    """The paper's pilot model over advisory periods, in the world frame.

    `begin_period(code)` draws the true bank for the advisory in force; `end_period()`
    moves the aircraft to the end of the period, turns it and steps its speed. Each period
    draws two standard normals in a fixed order (bank, then speed).
    """

    def __init__(self, model: EncounterModel, start: Kinematics, rng: np.random.Generator,
                 vertical: VerticalPlan | None = None):
        self.model = model
        self.vertical = vertical or VerticalPlan()
        self.state = replace(start, vz_mps=self.vertical.rate_for_period(start.z_m, model.config.dt_s))
        self.rng = rng
        self.true_bank_deg = 0.0
        self.advisory = COC
        self._z_bank = 0.0
        self._z_speed = 0.0

    def begin_period(self, code: int) -> float:
        """Start a period under the advisory known now; draws this period's noise."""
        self._z_bank, self._z_speed = (float(v) for v in self.rng.standard_normal(2))
        self.set_advisory(code)
        return self.true_bank_deg

    def set_advisory(self, code: int) -> None:
        """Change the advisory in force for the current period, keeping its noise draw: the
        bank only acts at the period's end, so an advisory that arrives a little after the
        period began moves the aircraft exactly as one that arrived on time."""
        self.advisory = int(code)
        self.true_bank_deg = float(self.model.true_bank_deg(np.array(self.advisory), self._z_bank))

    def end_period(self) -> Kinematics:
        c = self.model.config
        s = self.state.at(self.state.t_s + c.dt_s)
        turn = float(self.model.heading_change_rad(self.true_bank_deg, s.speed_mps))
        speed = float(self.model.clip_own_speed(s.speed_mps + c.speed_noise_mps * self._z_speed))
        self.state = replace(s, heading_rad=float(wrap_angle(s.heading_rad + turn)), speed_mps=speed,
                             vz_mps=self.vertical.rate_for_period(s.z_m, c.dt_s))
        return self.state


class StraightFlyer:
    """An unequipped intruder: one speed random-walk step per period, and straight flight,
    or, given an `intruder` model (core.intruders.IntruderModel) that banks, its own bank each
    period (TurnModel.step_bank), turning at the period's end as the relative model does; the
    model's vertical manoeuvres change the planned rate by the evaluator's rule. Each period draws the speed's standard
    normal first (the straight intruder draws nothing else), then the next period's bank
    noise: one standard normal and three uniforms."""

    def __init__(self, model: EncounterModel, start: Kinematics, rng: np.random.Generator, intruder=None,
                 vertical: VerticalPlan | None = None):
        self.model = model
        self.vertical = vertical or VerticalPlan()
        self.vertical_rule = (intruder.vertical_manoeuvres(0.0)
                              if intruder is not None and intruder.vertical_change_prob > 0 else None)
        self._vz_planned = np.array([self.vertical.rate_mps])
        self._vz_remaining = np.zeros(1, dtype=np.int64)
        self.rng = rng
        self.state = replace(start, vz_mps=self._next_vz(start.z_m))
        self.turns = intruder.turns if intruder is not None and intruder.banks else None
        self.true_bank_deg = 0.0
        self._remaining = np.zeros(1, dtype=np.int64)
        self._sense = np.zeros(1)
        if self.turns is not None:
            self._draw_bank()

    def _draw_bank(self) -> None:
        z = self.rng.standard_normal(1)
        u = self.rng.random((3, 1))
        bank, self._remaining, self._sense = self.turns.step_bank(self._remaining, self._sense, u, z)
        self.true_bank_deg = float(bank[0])

    def end_period(self) -> Kinematics:
        c = self.model.config
        s = self.state.at(self.state.t_s + c.dt_s)
        z = float(self.rng.standard_normal())
        heading = s.heading_rad
        if self.turns is not None:
            heading = float(wrap_angle(heading + self.model.intruder_turn_rad(self.true_bank_deg, s.speed_mps)))
        self.state = replace(s, heading_rad=heading,
                             speed_mps=float(self.model.clip_intruder_speed(s.speed_mps + c.speed_noise_mps * z)))
        if self.turns is not None:
            self._draw_bank()
        self.state = replace(self.state, vz_mps=self._next_vz(s.z_m))
        return self.state

    def _next_vz(self, z_m: float) -> float:
        """The vertical rate of the period starting now: the plan's, or with vertical manoeuvres
        the evaluator's rule (three uniforms a period, drawn after the bank's)."""
        if self.vertical_rule is None:
            return self.vertical.rate_for_period(z_m, self.model.config.dt_s)
        u = self.rng.random((3, 1))
        rate, self._vz_planned, self._vz_remaining = self.vertical_rule.step_rate(
            self._vz_planned, self._vz_remaining, u, np.zeros(1))
        cap = self.model.config.intruder_vertical_rate_max_mps
        return float(np.clip(rate[0], -cap, cap))


def relative_to(own: Kinematics, intruder: Kinematics) -> np.ndarray:
    """MDP state of an intruder seen from the ownship (both at the same time)."""
    return relative_state([own.x_m, own.y_m], own.heading_rad, own.speed_mps,
                          [intruder.x_m, intruder.y_m], intruder.heading_rad, intruder.speed_mps)


def relative_states_at(own: Kinematics, intruders: list[Kinematics], t_s: float) -> np.ndarray:
    """MDP states (N, 5) of intruders seen from the ownship, every aircraft extrapolated in
    a straight line to t_s (`relative_to(own.at(t_s), intruder.at(t_s))` for each intruder)."""
    return decision_inputs_at(own, intruders, t_s)[0]


def relative_motion(own: Kinematics, intruder: Kinematics) -> tuple[np.ndarray, np.ndarray]:
    """The intruder's position (m) and velocity (m/s) relative to the ownship, both taken
    at their own times' positions: the one definition every separation figure uses."""
    p = np.array([intruder.x_m - own.x_m, intruder.y_m - own.y_m])
    v = np.array([intruder.speed_mps * np.cos(intruder.heading_rad) - own.speed_mps * np.cos(own.heading_rad),
                  intruder.speed_mps * np.sin(intruder.heading_rad) - own.speed_mps * np.sin(own.heading_rad)])
    return p, v


def period_min_separation(own: Kinematics, intruder: Kinematics, dt_s: float) -> float:
    """Smallest separation while both fly straight for dt_s from the same time."""
    p, v = relative_motion(own, intruder)
    return float(segment_min_distance(p[0], p[1], v[0] * dt_s, v[1] * dt_s))


def period_cylinder_separation(own: Kinematics, intruder: Kinematics, dt_s: float, vertical_limit_m: float) -> float:
    """Smallest horizontal separation while both fly straight for dt_s from the same time and
    are within vertical_limit_m of each other (inf when they never are): the NMAC cylinder's
    measure. An unknown altitude counts as co-altitude."""
    p, v = relative_motion(own, intruder)
    known = own.altitude_known and intruder.altitude_known
    h0 = intruder.z_m - own.z_m if known else 0.0
    dh = (intruder.vz_mps - own.vz_mps) * dt_s if known else 0.0
    return float(window_min_distance(p[0], p[1], v[0] * dt_s, v[1] * dt_s, h0, dh, vertical_limit_m))


def closest_approach(own: Kinematics, intruder: Kinematics) -> tuple[float, float]:
    """Straight-line time (s, from own.t_s) and distance (m) of closest approach of two
    aircraft at the same time."""
    p, v = relative_motion(own, intruder)
    v2 = float(v @ v)
    t = 0.0 if v2 < 1e-12 else -float(p @ v) / v2
    return t, float(np.hypot(*(p + v * max(t, 0.0))))


@dataclass(frozen=True)
class SeparationFigures:
    """One intruder's separation over a stretch of straight flight (or the smallest over
    many): horizontal range, the NMAC cylinder's range (inf: never within its height), the
    vertical separation (an unknown altitude counts as 0: co-altitude), and whether the
    loss-of-separation cylinder was entered."""

    range_m: float = math.inf
    nmac_range_m: float = math.inf
    vertical_m: float = math.inf
    loss_of_separation: bool = False

    def merged(self, other: "SeparationFigures") -> "SeparationFigures":
        return SeparationFigures(min(self.range_m, other.range_m), min(self.nmac_range_m, other.nmac_range_m),
                                 min(self.vertical_m, other.vertical_m),
                                 self.loss_of_separation or other.loss_of_separation)


@dataclass(frozen=True)
class SeparationLimits:
    """The cylinders an encounter is judged by (m)."""

    los_m: float
    nmac_vertical_m: float
    los_vertical_m: float

    @classmethod
    def of_model(cls, config) -> "SeparationLimits":
        """The encounter model's cylinders (an EncounterModelConfig): r_min_m is the loss of
        separation's radius."""
        return cls(config.r_min_m, config.nmac_vertical_m, config.los_vertical_m)


def straight_figures(own: Kinematics, intruder: Kinematics, duration_s: float, limits: SeparationLimits
                     ) -> SeparationFigures:
    """The figures while both fly straight for duration_s from the same time (exact): the
    period measures above, over duration_s, and the vertical separation's minimum."""
    known = own.altitude_known and intruder.altitude_known
    h0 = intruder.z_m - own.z_m if known else 0.0
    h1 = h0 + (intruder.vz_mps - own.vz_mps) * duration_s if known else 0.0
    return SeparationFigures(
        period_min_separation(own, intruder, duration_s),
        period_cylinder_separation(own, intruder, duration_s, limits.nmac_vertical_m),
        0.0 if h0 * h1 <= 0.0 else min(abs(h0), abs(h1)),
        period_cylinder_separation(own, intruder, duration_s, limits.los_vertical_m) < limits.los_m)


class EncounterSeparation:
    """Exact separation figures of an encounter from aircraft states as they arrive, in any
    order and with any gaps inside a period: every aircraft flies straight through a period,
    so any one state of each aircraft in a period gives that period's whole path, and each
    (intruder, period) is measured once, when the last of the two states arrives. The one
    measure of an encounter's separation: `core.scenario.fly_scenario` offers it the states
    it flies, the encounter monitor the states it hears."""

    def __init__(self, clock: PeriodClock, start_s: float, end_s: float | None, limits: SeparationLimits):
        self.clock, self.limits = clock, limits
        self.first = clock.index_at(start_s)
        self.last = None if end_s is None else clock.index_at(end_s) - 1  # the period ending at end_s
        self.own: dict[int, Kinematics] = {}
        self.intruders: dict[str, dict[int, Kinematics]] = {}
        self.periods: dict[str, dict[int, SeparationFigures]] = {}
        self._below: dict[str, tuple[int, SeparationFigures]] = {}

    def _period(self, kin: Kinematics) -> int | None:
        k = self.clock.index_at(kin.t_s)
        if k < self.first or (self.last is not None and k > self.last):
            return None
        return k

    def offer_ownship(self, kin: Kinematics) -> None:
        k = self._period(kin)
        if k is not None:
            self.own.setdefault(k, kin)
            for iid in self.intruders:
                self._measure(iid, k)

    def offer_intruder(self, iid: str, kin: Kinematics) -> None:
        self.periods.setdefault(iid, {})
        k = self._period(kin)
        if k is not None:
            self.intruders.setdefault(iid, {}).setdefault(k, kin)
            self._measure(iid, k)

    def _pair_at_start(self, iid: str, k: int):
        own, intr = self.own.get(k), self.intruders.get(iid, {}).get(k)
        if own is None or intr is None:
            return None
        t_k = self.clock.start_of(k)
        return own.at(t_k), intr.at(t_k)

    def _measure(self, iid: str, k: int) -> None:
        if k in self.periods[iid]:
            return
        pair = self._pair_at_start(iid, k)
        if pair is not None:
            fig = self.periods[iid][k] = straight_figures(*pair, self.clock.period_s, self.limits)
            below = self._below.get(iid)
            if below is not None and k < below[0]:  # a late state of a period already behind
                self._below[iid] = (below[0], below[1].merged(fig))

    def _merged_below(self, iid: str, k_now: int) -> SeparationFigures:
        # recomputed once per period (a node asks every sample; encounters can run for hours)
        below = self._below.get(iid)
        if below is None or below[0] != k_now:
            out = SeparationFigures()
            for k, fig in self.periods.get(iid, {}).items():
                if k < k_now:
                    out = out.merged(fig)
            below = self._below[iid] = (k_now, out)
        return below[1]

    def figures(self, iid: str, until_s: float | None = None) -> SeparationFigures:
        """The smallest figures of one intruder over the periods measured (until_s: only up
        to that time, the period in progress measured from its start to until_s)."""
        if until_s is None:
            out = SeparationFigures()
            for fig in self.periods.get(iid, {}).values():
                out = out.merged(fig)
            return out
        k_now = self.clock.index_at(until_s)
        out = self._merged_below(iid, k_now)
        pair = self._pair_at_start(iid, k_now) if k_now in self.periods.get(iid, {}) else None
        if pair is not None:
            out = out.merged(straight_figures(*pair, until_s - self.clock.start_of(k_now), self.limits))
        return out

    def intruder_at(self, iid: str, t_s: float) -> Kinematics | None:
        """The intruder at t_s from its state in t_s's period (None: none of that period yet)."""
        kin = self.intruders.get(iid, {}).get(self.clock.index_at(t_s))
        return None if kin is None else kin.at(t_s)

    def measured_ids(self) -> list[str]:
        return sorted(iid for iid, p in self.periods.items() if p)


def world_tracks(states: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Rebuild top-down tracks from a relative-state history (T + 1, N, 5).

    The ownship starts at the origin heading east; in the model it flies straight through
    each period and turns at its end by -(psi' - psi). Returns (own_xy, intruder_xy), each
    (T + 1, N, 2), in metres.
    """
    n_t, n = states.shape[:2]
    own = np.zeros((n_t, n, 2))
    headings = np.zeros((n_t, n))
    for t in range(n_t - 1):
        step = (states[t, :, V_OWN] * dt_s)[:, None]
        own[t + 1] = own[t] + step * np.stack([np.cos(headings[t]), np.sin(headings[t])], axis=1)
        headings[t + 1] = headings[t] - wrap_angle(states[t + 1, :, PSI] - states[t, :, PSI])
    bearing = headings + states[:, :, THETA]
    intruder = own + states[:, :, RANGE, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=2)
    return own, intruder


def alert_bank(code: int) -> float:
    """Commanded bank of an advisory in degrees; NaN under COC."""
    return float(BANK_MEAN_DEG[code]) if IS_ALERT[code] else float("nan")
