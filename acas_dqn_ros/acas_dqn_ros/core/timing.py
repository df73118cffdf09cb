"""Advisory timing: the one owner of every "when" of an encounter.

Advisory periods start at whole multiples of the period on the (sim) clock, so separate
processes agree on them without talking to each other: the advisory node runs a cycle at
each boundary, the aircraft turn at each boundary, the monitor knows which state pairs fly
straight between them, and a scenario lasts a whole number of periods. Every node, tool
and test asks a `PeriodClock` instead of doing the arithmetic itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

DEFAULT_ENCOUNTER_START_S = 10.0
"""ROS time at which a simulated encounter starts (a period boundary for any period that
divides it): late enough that every node has seen the clock before."""

EPS_S = 1e-6
"""Times this close to a boundary are on it: sums of periods in floating point, and stamps
carried in whole nanoseconds, land within this of the boundary they mean."""


def sec_nanosec(t_s: float) -> tuple[int, int]:
    """A time in seconds as a ROS stamp's (sec, nanosec): nanoseconds rounded, never 1e9."""
    sec = math.floor(t_s)
    return int(sec), min(int(round((t_s - sec) * 1e9)), 999_999_999)


@dataclass(frozen=True)
class PeriodClock:
    """Boundaries at k * period_s on the clock (k an integer)."""

    period_s: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period_s) and self.period_s > 0.0):
            raise ValueError(f"the advisory period must be a positive number of seconds, got {self.period_s}")

    @classmethod
    def for_policy(cls, advisory_period_s: float, policy_dt_s: float) -> "PeriodClock":
        """The advisory node's clock: its advisory_period_s parameter, 0 meaning the
        policy's own dt."""
        return cls(float(policy_dt_s) if advisory_period_s <= 0.0 else float(advisory_period_s))

    def index_at(self, t_s: float) -> int:
        """Number of the period that contains t_s (a boundary belongs to the period it opens)."""
        return math.floor((t_s + EPS_S) / self.period_s)

    def start_of(self, index: int) -> float:
        return index * self.period_s

    def period_start_at(self, t_s: float) -> float:
        """Start of the period that contains t_s."""
        return self.start_of(self.index_at(t_s))

    def boundary_at_or_after(self, t_s: float) -> float:
        """The first boundary at or after t_s."""
        return math.ceil((t_s - EPS_S) / self.period_s) * self.period_s

    def next_boundary_after(self, t_s: float) -> float:
        """The first boundary strictly after t_s (a boundary itself gives the next one)."""
        return self.start_of(self.index_at(t_s) + 1)

    def is_boundary(self, t_s: float, tol_s: float = 1e-6) -> bool:
        return abs(self.boundary_at_or_after(t_s - tol_s) - t_s) <= tol_s

    def n_periods(self, duration_s: float) -> int:
        """Whole periods covering duration_s (rounded up)."""
        return max(0, math.ceil((duration_s - EPS_S) / self.period_s))

    def whole_periods(self, duration_s: float) -> float:
        """duration_s rounded up to whole periods, s."""
        return self.n_periods(duration_s) * self.period_s

    def check_start(self, start_s: float) -> None:
        """An encounter starts on a boundary (0: at the first clock reading)."""
        if start_s > 0.0 and not self.is_boundary(start_s):
            raise ValueError(f"encounter_start_s {start_s:g} s is not a multiple of the advisory period "
                             f"{self.period_s:g} s: advisories are issued at multiples of the period; use "
                             f"{self.boundary_at_or_after(start_s):g}")
