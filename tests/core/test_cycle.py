"""The advisory cycle and the period clock without DDS and without a wall clock: inputs are
offered with the times they would arrive at, and the cycle is asked at chosen clock times."""
from __future__ import annotations

import math

import numpy as np
import pytest

from acas_dqn_ros.core.actions import COC
from acas_dqn_ros.core.advisor import INITIAL_MODE, NEXT_MODE, Advisor, mode_by_name
from acas_dqn_ros.core.cycle import (INVALID_CODE, MAX_REASON_CHARS, AdvisoryCycle, CycleLimits, StateReport,
                                     bounded_reason, check_report)
from acas_dqn_ros.core.policy import QNetworkPolicy, default_weights_path
from acas_dqn_ros.core.timing import PeriodClock
from acas_dqn_ros.core.world import Kinematics, relative_states_at


@pytest.fixture(scope="module")
def advisor():
    return Advisor(QNetworkPolicy.from_file(default_weights_path()))


def own(t, x=0.0, **kw):
    return StateReport("ownship", t, kw.get("frame", "map"), x, kw.get("y", 0.0), kw.get("heading", 0.0),
                       kw.get("speed", 15.0))


def intruder(t, aircraft_id="intruder_1", x=1200.0, y=100.0, heading=math.pi, speed=15.0, frame="map"):
    return StateReport(aircraft_id, t, frame, x, y, heading, speed)


def make_cycle(advisor, period_s=5.0, **limits):
    return AdvisoryCycle(advisor, PeriodClock(period_s), CycleLimits(**limits))


# ---------------------------------------------------------------- period clock
def test_period_clock_boundaries():
    c = PeriodClock(5.0)
    assert c.boundary_at_or_after(10.0) == 10.0 and c.boundary_at_or_after(10.001) == 15.0
    assert c.boundary_at_or_after(15.0 - 1e-12) == 15.0  # float sums of periods land on the boundary
    assert c.next_boundary_after(10.0) == 15.0 and c.period_start_at(14.999) == 10.0
    assert c.index_at(10.0) == 2 and c.index_at(9.999) == 1
    assert c.n_periods(120.0) == 24 and c.n_periods(121.0) == 25 and c.whole_periods(121.0) == 125.0
    assert c.straight_between(10.0, 15.0) and not c.straight_between(10.0, 15.01)
    assert c.straight_between(12.0, 10.0) and not c.straight_between(12.0, 9.99)
    assert PeriodClock.for_policy(0.0, 5.0).period_s == 5.0 and PeriodClock.for_policy(0.25, 5.0).period_s == 0.25
    c.check_start(10.0)
    c.check_start(0.0)
    with pytest.raises(ValueError, match="not a multiple"):
        c.check_start(12.0)
    with pytest.raises(ValueError, match="positive"):
        PeriodClock(0.0)


# ---------------------------------------------------------------- when cycles run
def test_a_cycle_runs_as_soon_as_its_states_arrive(advisor):
    cy = make_cycle(advisor, max_wait_s=0.5)
    assert cy.step(9.0) is None and cy.next_cycle_s == 10.0  # the first boundary ahead
    cy.offer_ownship(own(9.0), 9.0)
    cy.offer_intruder(intruder(9.0), 9.0)
    assert cy.step(10.0) is None  # due, but the states of t = 10 have not come yet
    cy.offer_intruder(intruder(10.0), 10.0)
    assert cy.step(10.01) is None  # the ownship's is still missing
    cy.offer_ownship(own(10.0), 10.02)
    result = cy.step(10.02)
    assert result is not None and result.valid and result.t_s == 10.0
    assert cy.next_cycle_s == 15.0


def test_a_cycle_times_out_after_max_wait(advisor):
    cy = make_cycle(advisor, max_wait_s=0.5, max_state_age_s=1.0)
    cy.offer_ownship(own(9.9), 9.9)
    cy.offer_intruder(intruder(9.9), 9.9)
    assert cy.step(10.0) is None and cy.step(10.49) is None
    result = cy.step(10.5)  # waited max_wait_s: runs on the states it has (0.1 s old: usable)
    assert result.valid and result.t_s == 10.0
    cy.offer_ownship(own(10.2), 10.6)
    result = cy.step(15.5)  # the intruder stopped at 9.9: 5.1 s old at 15
    assert not result.valid and "intruder_1: state 5.10 s old (max 1.0 s)" in result.reason
    assert "ownship state 4.80 s old" in result.reason and result.code == INVALID_CODE
    assert np.isnan(result.q_values).all()


def test_a_paused_clock_skips_ahead_instead_of_replaying_every_missed_cycle(advisor):
    cy = make_cycle(advisor)
    cy.offer_ownship(own(10.0), 10.0)
    cy.offer_intruder(intruder(10.0), 10.0)
    assert cy.step(10.0).t_s == 10.0
    result = cy.step(42.0)  # the clock jumped: the overdue cycle runs once, then the schedule moves
    assert result.t_s == 15.0 and not result.valid
    assert cy.next_cycle_s == 45.0


def test_no_cycle_before_the_clock_starts(advisor):
    cy = make_cycle(advisor)
    assert cy.step(0.0) is None and cy.next_cycle_s is None


# ---------------------------------------------------------------- what a cycle says
def test_a_valid_cycle_is_the_advisor_on_the_extrapolated_states(advisor):
    cy = make_cycle(advisor, period_s=1.0, max_state_age_s=1.0)
    assert cy.step(9.7) is None  # the schedule starts at the next boundary: 10
    cy.offer_ownship(own(9.8, x=10.0), 9.8)
    cy.offer_intruder(intruder(9.7, x=1500.0), 9.7)
    cy.offer_intruder(intruder(9.9, "intruder_2", x=-900.0, y=1200.0, heading=-1.0), 9.9)
    result = cy.step(10.5)
    states = relative_states_at(Kinematics(9.8, 10.0, 0.0, 0.0, 15.0),
                                [Kinematics(9.7, 1500.0, 100.0, math.pi, 15.0),
                                 Kinematics(9.9, -900.0, 1200.0, -1.0, 15.0)], 10.0)
    code, mode, q = advisor.decide_fused(states, INITIAL_MODE)
    assert result.valid and result.intruder_ids == ("intruder_1", "intruder_2")
    assert (result.code, result.mode) == (code, mode) and np.allclose(result.q_values, q)
    assert cy.counters.valid_cycles == 1 and cy.counters.last_code == code


def test_the_mode_is_carried_and_starts_from_the_initial_mode(advisor):
    cy = AdvisoryCycle(advisor, PeriodClock(1.0), CycleLimits(), initial_mode=mode_by_name("LEFT_10"))
    modes = [cy.mode]
    for k in range(5):
        t = 10.0 + k
        cy.offer_ownship(own(t, x=15.0 * k), t)
        cy.offer_intruder(intruder(t, x=1200.0 - 15.0 * k), t)
        result = cy.step(t)
        assert result.valid and result.mode == NEXT_MODE[modes[-1], result.code]
        modes.append(result.mode)


def test_every_problem_is_in_the_reason_and_the_next_good_cycle_recovers(advisor):
    cy = make_cycle(advisor, period_s=1.0)
    assert cy.step(9.9) is None
    assert not cy.offer_ownship(own(9.9, frame="odom", x=math.nan, speed=-3.0), 9.9)
    assert not cy.offer_intruder(intruder(9.9, y=1e300, heading=math.inf), 9.9)
    assert not cy.offer_intruder(intruder(9.9, aircraft_id=""), 9.9)
    result = cy.step(10.5)
    for expected in ("ownship: unknown frame 'odom'", "ownship: non-finite position.x", "ground speed -3 m/s outside",
                     "intruder_1: position.y 1e+300 m beyond", "intruder_1: non-finite heading_rad",
                     "empty aircraft_id", "no ownship state received", "no intruder state received"):
        assert expected in result.reason, result.reason
    cy.offer_ownship(own(11.0), 11.0)
    cy.offer_intruder(intruder(11.0), 11.0)
    assert cy.step(11.0).valid  # refused inputs are reported once, by the cycle after them


def test_stamps_out_of_order_or_from_the_future_are_refused(advisor):
    cy = make_cycle(advisor, period_s=1.0, max_future_s=0.5)
    assert cy.offer_ownship(own(10.0), 10.0)
    assert not cy.offer_ownship(own(9.5), 10.0)
    assert not cy.offer_intruder(intruder(11.0), 10.0)
    assert cy.offer_intruder(intruder(10.4), 10.0)
    reason = cy.run(10.0).reason
    assert "ownship: out-of-order stamp 9.500 s" in reason and "intruder_1: stamp 11.000 s ahead" in reason


def test_speeds_slightly_outside_the_model_are_clipped_beyond_refused(advisor):
    cy = make_cycle(advisor, speed_tolerance_mps=2.0)
    lo, hi = cy.model_speed
    assert cy.offer_ownship(own(10.0, speed=hi + 1.5), 10.0) and cy.ownship.speed_mps == hi
    assert not cy.offer_ownship(own(10.1, speed=hi + 2.5), 10.1)


def test_an_intruder_unheard_for_its_timeout_leaves(advisor):
    cy = make_cycle(advisor, period_s=1.0, intruder_timeout_s=3.0, max_state_age_s=5.0)
    cy.offer_ownship(own(10.0), 10.0)
    cy.offer_intruder(intruder(10.0), 10.0)
    cy.offer_intruder(intruder(10.0, "intruder_2", x=-3000.0), 10.0)
    assert cy.step(10.0).intruder_ids == ("intruder_1", "intruder_2")
    seen = []
    for t in (11.0, 12.0, 13.0):
        cy.offer_ownship(own(t), t)
        cy.offer_intruder(intruder(t), t)
        at_once = cy.step(t)
        assert (at_once is None) == (t < 13.0)  # waits for intruder_2 until it is past its timeout
        seen.append(at_once or cy.step(t + 0.5))
    assert [r.intruder_ids for r in seen] == [("intruder_1", "intruder_2")] * 2 + [("intruder_1",)]
    assert all(r.valid for r in seen)
    cy.intruders.clear()
    cy.offer_ownship(own(14.0), 14.0)
    result = cy.step(14.5)  # every intruder gone: COC, the mode resets
    assert result.valid and result.code == COC and result.mode == INITIAL_MODE and result.intruder_ids == ()


def test_an_internal_error_gives_an_invalid_advisory_and_keeps_the_schedule(advisor):
    class Broken:
        space, policy, model_config, coc_margin, fusion = advisor.space, advisor.policy, advisor.model_config, 0, ""

        def decide_fused(self, *args, **kwargs):
            raise RuntimeError("boom")

    cy = AdvisoryCycle(Broken(), PeriodClock(1.0))
    cy.offer_ownship(own(10.0), 10.0)
    cy.offer_intruder(intruder(10.0), 10.0)
    result = cy.step(10.0)
    assert not result.valid and result.reason.startswith("internal error: RuntimeError('boom')")
    assert cy.next_cycle_s == 11.0


def test_reasons_are_bounded_at_whole_problems():
    long = bounded_reason([f"intruder_{i}: unknown frame 'x' (expected 'map')" for i in range(200)])
    assert len(long) <= MAX_REASON_CHARS and long.endswith("more problem(s)")
    assert bounded_reason(["a", "b", "a"]) == "a; b"
    problems = check_report(own(0.0, frame="odom"), CycleLimits(), (8.0, 22.0))
    assert problems == ["unknown frame 'odom' (expected 'map')"]


def test_stamps_in_whole_nanoseconds_fall_on_their_boundary():
    """A boundary carried through a ROS stamp (integer ns) is still that boundary, whatever
    the period (0.1 s periods put float error and ns rounding at 1e-9 of a period)."""
    for period in (0.1, 0.25, 5.0):
        c = PeriodClock(period)
        for k in (1, 7, 123457, 3_000_001):
            t = k * period
            via_stamp = round(t * 1e9) / 1e9
            for s in (via_stamp - 5e-10, via_stamp, via_stamp + 5e-10):
                assert c.index_at(s) == k and c.boundary_at_or_after(s) == pytest.approx(t) and c.is_boundary(s)


def test_cycles_stay_on_the_boundaries_at_wall_clock_times(advisor):
    """At wall-clock times (1.8e9 s) sums of a 0.1 s period drift off the boundaries; the
    schedule must not: every cycle time is the clock's own boundary."""
    clock = PeriodClock(0.1)
    cy = AdvisoryCycle(advisor, clock, CycleLimits(max_wait_s=0.05))
    t0 = 1_797_295_800.0
    assert cy.step(t0 - 0.05) is None  # the schedule starts at t0
    times = []
    for k in range(300):
        t_c = clock.start_of(clock.index_at(t0) + k)
        cy.offer_ownship(own(t_c + 0.01), t_c + 0.01)
        cy.offer_intruder(intruder(t_c + 0.01), t_c + 0.01)
        result = cy.step(t_c + 0.011)
        assert result is not None, k
        times.append(result.t_s)
    assert [clock.index_at(t) for t in times] == list(range(clock.index_at(t0), clock.index_at(t0) + 300))
    assert all(t == clock.start_of(clock.index_at(t)) for t in times)
