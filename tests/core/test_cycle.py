"""The advisory cycle and the period clock without DDS and without a wall clock: inputs are
offered with the times they would arrive at, and the cycle is asked at chosen clock times."""
from __future__ import annotations

import math

import numpy as np
import pytest

from acas_dqn_ros.core.actions import COC
from acas_dqn_ros.core.advisor import INITIAL_MODE, NEXT_MODE, Advisor, mode_by_name
from acas_dqn_ros.core.cycle import (INVALID_CODE, MAX_REASON_CHARS, TRACK_COASTING, TRACK_NOT_USED, TRACK_USED,
                                     AdvisoryCycle, CycleLimits, StateReport, bounded_reason, check_report)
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
    result = cy.step(15.5)  # the ownship stopped at 10.2: 4.8 s old at 15; the intruder at 9.9
    assert not result.valid and result.reason == "ownship state 4.80 s old (max 1.0 s)"
    assert result.code == INVALID_CODE and np.isnan(result.q_values).all()
    (track,) = result.tracks  # an invalid advisory still says what it holds of each track
    assert track.status == TRACK_COASTING and track.age_s == pytest.approx(5.1) and math.isnan(track.range_m)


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


def test_every_ownship_problem_is_in_the_reason_and_the_next_good_cycle_recovers(advisor):
    cy = make_cycle(advisor, period_s=1.0)
    assert cy.step(9.9) is None
    assert not cy.offer_ownship(own(9.9, frame="odom", x=math.nan, speed=-3.0), 9.9)
    assert not cy.offer_intruder(intruder(9.9, y=1e300, heading=math.inf), 9.9)
    assert not cy.offer_intruder(intruder(9.9, aircraft_id=""), 9.9)
    result = cy.step(10.5)
    for expected in ("ownship: unknown frame 'odom'", "ownship: non-finite position.x", "ground speed -3 m/s outside",
                     "no ownship state received"):
        assert expected in result.reason, result.reason
    assert "intruder_1" not in result.reason and "aircraft_id" not in result.reason  # intruders never invalidate
    (track,) = result.tracks
    assert track.status == TRACK_NOT_USED and "position.y 1e+300 m beyond" in track.reason
    assert "non-finite heading_rad" in track.reason and track.refused_reports == 1
    refused = cy.counters.refused
    assert refused["empty aircraft_id"] == 1 and refused["non-finite value"] == 2 and refused["unknown frame"] == 1
    cy.offer_ownship(own(11.0), 11.0)
    cy.offer_intruder(intruder(11.0), 11.0)
    result = cy.step(11.0)
    assert result.valid and [t.status for t in result.tracks] == [TRACK_USED]  # the track recovers on a good report


def test_stamps_out_of_order_or_from_the_future_are_refused(advisor):
    cy = make_cycle(advisor, period_s=1.0, max_future_s=0.5)
    assert cy.offer_ownship(own(10.0), 10.0)
    assert not cy.offer_ownship(own(9.5), 10.0)
    assert not cy.offer_intruder(intruder(11.0), 10.0)
    assert cy.offer_intruder(intruder(10.4), 10.0)
    assert not cy.offer_intruder(intruder(10.2), 10.0)  # older than the newest accepted: dropped, counted
    result = cy.run(10.0)
    assert "ownship: out-of-order stamp 9.500 s" in result.reason and "intruder" not in result.reason
    assert cy.counters.refused["stamp in the future"] == 1 and cy.counters.refused["out-of-order stamp"] == 2
    (track,) = result.tracks  # refused twice, but its newest report (10.4) was good
    assert track.refused_reports == 2 and track.status == TRACK_USED and track.reason == ""


def test_speeds_slightly_outside_the_model_are_clipped_beyond_refused(advisor):
    cy = make_cycle(advisor, speed_tolerance_mps=2.0)
    lo, hi = cy.model_config.own_speed_range_mps
    assert cy.offer_ownship(own(10.0, speed=hi + 1.5), 10.0) and cy.ownship.speed_mps == hi
    assert not cy.offer_ownship(own(10.1, speed=hi + 2.5), 10.1)
    assert cy.offer_ownship(own(10.2, speed=lo - 1.5), 10.2) and cy.ownship.speed_mps == lo


def test_an_intruder_unheard_for_its_timeout_leaves(advisor):
    cy = make_cycle(advisor, period_s=1.0, intruder_timeout_s=3.0, coast_limit_s=2.0, max_state_age_s=0.5)
    cy.offer_ownship(own(10.0), 10.0)
    cy.offer_intruder(intruder(10.0), 10.0)
    cy.offer_intruder(intruder(10.0, "intruder_2", x=-2000.0), 10.0)
    assert cy.step(10.0).intruder_ids == ("intruder_1", "intruder_2")
    seen = []
    for t in (11.0, 12.0, 13.0):
        cy.offer_ownship(own(t), t)
        cy.offer_intruder(intruder(t), t)
        at_once = cy.step(t)
        assert (at_once is None) == (t == 11.0)  # waits for intruder_2 once; a track that missed an update, not
        seen.append(at_once or cy.step(t + 0.5))
    assert [r.intruder_ids for r in seen] == [("intruder_1", "intruder_2")] * 2 + [("intruder_1",)]
    status = [{t.aircraft_id: t.status for t in r.tracks}.get("intruder_2") for r in seen]
    assert status == [TRACK_COASTING, TRACK_COASTING, None]  # coasting to 2 s, then gone at its 3 s timeout
    assert all(r.valid for r in seen)
    cy.tracks.clear()
    cy.offer_ownship(own(14.0), 14.0)
    result = cy.step(14.5)  # every intruder gone: COC, the mode resets
    assert result.valid and result.code == COC and result.mode == INITIAL_MODE and result.intruder_ids == ()


def test_no_traffic_is_a_valid_coc_that_diagnostics_can_tell_apart(advisor):
    cy = make_cycle(advisor, period_s=1.0)
    cy.offer_ownship(own(10.0), 10.0)
    result = cy.run(10.0)
    assert result.valid and result.code == COC and result.tracks == () and not cy.traffic_heard


# ---------------------------------------------------------------- one bad track never blinds the node
def head_on_threat(t):
    return intruder(t, "threat", x=1200.0, y=0.0, heading=math.pi, speed=15.0)


def fly(advisor, extra=None, times=(10.0, 15.0, 20.0, 25.0, 30.0), threat_times=None, **limits):
    """Cycles of a 5-s period node against the head-on threat (stamped at threat_times, default
    every cycle) plus extra(t) -> reports (or None); the results."""
    cy = make_cycle(advisor, period_s=5.0, **limits)
    threat_times = times if threat_times is None else threat_times
    out = []
    for t in times:
        cy.offer_ownship(own(t, x=15.0 * (t - 10.0)), t)
        if t in threat_times:
            cy.offer_intruder(StateReport("threat", t, "map", 1200.0 - 15.0 * (t - 10.0), 0.0, math.pi, 15.0), t)
        for report in (extra(t) if extra else None) or ():
            cy.offer_intruder(report, t)
        out.append(cy.step(t) or cy.step(t + 0.5))
    return out


@pytest.mark.parametrize("name, extra, status, degraded", [
    ("60 m/s 20 km away", lambda t: [intruder(t, "fast", x=20000.0, y=0.0, speed=60.0)], TRACK_NOT_USED, False),
    ("reports 2 s old, far", lambda t: [intruder(t - 2.0, "old", x=-9000.0, y=4000.0)], TRACK_COASTING, False),
    ("far, stops reporting", lambda t: [intruder(t, "quiet", x=-8000.0)] if t < 15.0 else [], None, False),
    ("NaN velocity, far", lambda t: [intruder(t, "nan", x=8000.0, y=8000.0, speed=math.nan)], TRACK_NOT_USED, False),
    ("hovering 2 km to the side", lambda t: [intruder(t, "hover", x=0.0, y=2000.0, speed=0.0)], TRACK_NOT_USED, True),
])
def test_a_bad_track_never_invalidates_the_advisory_against_the_threat(advisor, name, extra, status, degraded):
    alone = fly(advisor)
    mixed = fly(advisor, extra)
    assert all(r.valid for r in mixed), name
    assert [r.code for r in mixed] == [r.code for r in alone], name
    assert any(r.code != COC for r in alone)  # the threat alone is alerted on
    other = [[t for t in r.tracks if t.aircraft_id != "threat"] for r in mixed]
    if status is not None:
        assert all(len(o) == 1 and o[0].status == status for o in other), (name, other)
    assert [r.degraded for r in mixed] == [degraded] * len(mixed), name


def test_reasons_of_the_tracks_that_are_not_used(advisor):
    results = fly(advisor, lambda t: [intruder(t, "fast", x=20000.0, speed=60.0),
                                      intruder(t, "nan", x=3000.0, y=-500.0, speed=math.nan)]
                  + ([intruder(t, "quiet", x=2500.0, y=2500.0)] if t < 15.0 else []), intruder_timeout_s=20.0)
    by_id = {t.aircraft_id: t for t in results[3].tracks}  # t = 25
    assert by_id["fast"].reason.startswith("out of the envelope: ground speed 60 m/s outside")
    assert by_id["nan"].reason.startswith("bad report: non-finite ground_speed_mps") and by_id["nan"].threat_possible
    assert by_id["quiet"].status == TRACK_NOT_USED and by_id["quiet"].age_s == pytest.approx(15.0)
    assert "past the 10 s coasting limit" in by_id["quiet"].reason
    assert results[3].degraded and results[3].valid  # the NaN track is 3 km away: could be a threat
    assert not by_id["fast"].threat_possible and by_id["fast"].range_m == pytest.approx(math.hypot(20000.0 - 225.0, 100.0))
    assert [{t.aircraft_id: t.status for t in r.tracks}["quiet"] for r in results[:3]] == [TRACK_USED,
                                                                                        TRACK_COASTING, TRACK_COASTING]


def test_a_threat_that_misses_two_updates_keeps_its_alert_then_is_dropped(advisor):
    times = (10.0, 15.0, 20.0, 25.0, 30.0, 35.0)
    alone = fly(advisor, times=times)
    missing = fly(advisor, times=times, threat_times=(10.0, 15.0))  # no update at 20, 25, 30
    assert alone[1].code != COC
    assert [r.code for r in missing[:4]] == [r.code for r in alone[:4]]  # 20 and 25: coasted, same alert
    statuses = [{t.aircraft_id: t for t in r.tracks}.get("threat") for r in missing]
    assert [s.status if s else None for s in statuses] == [TRACK_USED, TRACK_USED, TRACK_COASTING, TRACK_COASTING,
                                                           TRACK_NOT_USED, None]  # unheard 20 s at 35: gone
    assert missing[2].coasted_ids == ("threat",) and missing[3].intruder_ids == ("threat",)
    assert "past the 10 s coasting limit" in statuses[4].reason and missing[4].intruder_ids == ()
    assert missing[4].valid and missing[4].code == COC and missing[4].degraded  # a close threat lost: said so


def test_a_coasted_track_is_decided_on_its_dead_reckoned_state(advisor):
    cy = make_cycle(advisor, period_s=1.0, max_state_age_s=0.5)
    cy.offer_ownship(own(12.0), 12.0)
    cy.offer_intruder(intruder(9.0, x=1300.0), 9.0)
    result = cy.run(12.0)
    states = relative_states_at(Kinematics(12.0, 0.0, 0.0, 0.0, 15.0), [Kinematics(9.0, 1300.0, 100.0, math.pi, 15.0)],
                                12.0)
    code, _, q = advisor.decide_fused(states, INITIAL_MODE)
    assert result.coasted_ids == ("intruder_1",) and result.code == code and np.allclose(result.q_values, q)
    assert result.tracks[0].range_m == pytest.approx(math.hypot(1300.0 - 45.0, 100.0))


def test_a_bad_report_is_coasted_through_an_envelope_one_is_not(advisor):
    cy = make_cycle(advisor, period_s=1.0)
    cy.offer_ownship(own(10.0), 10.0)
    cy.offer_intruder(intruder(10.0), 10.0)
    cy.offer_intruder(intruder(10.0, "fastening"), 10.0)
    cy.offer_intruder(intruder(10.2, heading=math.nan), 10.2)  # garbled: the track coasts on its 10.0 state
    cy.offer_intruder(intruder(10.2, "fastening", speed=45.0), 10.2)  # it left the envelope: not used at once
    by_id = {t.aircraft_id: t for t in cy.run(11.0).tracks}
    assert by_id["intruder_1"].status == TRACK_COASTING and "last report refused" in by_id["intruder_1"].reason
    assert by_id["fastening"].status == TRACK_NOT_USED and by_id["fastening"].reason.startswith("out of the envelope")


def test_the_ages_are_one_ordered_set():
    with pytest.raises(ValueError, match="max_state_age_s .* <= coast_limit_s"):
        CycleLimits(max_state_age_s=2.0, coast_limit_s=1.0)
    with pytest.raises(ValueError, match="coast_limit_s .* <= intruder_timeout_s"):
        CycleLimits(coast_limit_s=20.0, intruder_timeout_s=15.0)
    assert CycleLimits().problems(coast_limit_s=0.5) and not CycleLimits().problems(coast_limit_s=12.0)


def test_only_a_track_that_could_be_a_threat_degrades(advisor):
    def fast(t, z, unknown=False):
        return StateReport("fast", t, "map", 1500.0, 500.0, math.pi, 60.0, z, 0.0, unknown)

    def degraded(report_at):
        cy = make_cycle(advisor, period_s=1.0)
        cy.offer_ownship(StateReport("ownship", 10.0, "map", 0.0, 0.0, 0.0, 15.0, 100.0, 0.0), 10.0)
        cy.offer_intruder(report_at(10.0), 10.0)
        result = cy.run(10.0)
        assert result.valid and result.tracks[0].status == TRACK_NOT_USED
        return result.degraded

    assert not degraded(lambda t: fast(t, 100.0 + 350.0))  # 350 m above: known to be vertically far
    assert degraded(lambda t: fast(t, 100.0 + 250.0))
    assert degraded(lambda t: fast(t, 0.0, unknown=True))  # no altitude: never known to be far
    assert not degraded(lambda t: StateReport("fast", t, "map", 5200.0, 0.0, math.pi, 60.0, 100.0))  # past 5 km


def test_an_internal_error_gives_an_invalid_advisory_and_keeps_the_schedule(advisor):
    class Broken:
        space, policy, model_config, coc_margin, fusion = advisor.space, advisor.policy, advisor.model_config, 0, ""

        def decide_fused_rows(self, *args, **kwargs):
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
    assert problems == [("unknown frame", "unknown frame 'odom' (expected 'map')")]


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


# ---------------------------------------------------------------- the belief over each intruder's kind
@pytest.fixture(scope="module")
def kinds_advisor(tmp_path_factory):
    """A network of the intruder's two kinds (untrained: what is checked is the bookkeeping)."""
    import torch

    from acas_dqn_ros.core.advisor import NUM_MODES, output_space
    from acas_dqn_ros.core.model import EncounterModel
    from acas_dqn_ros.core.network import QNetwork
    from acas_dqn_ros.core.weights_file import save_weights

    from acas_dqn_ros.core.config import EncounterModelConfig

    model = EncounterModel(EncounterModelConfig(intruder_bank_noise_deg=10.0))  # the turning kind's model
    torch.manual_seed(4)
    network = QNetwork([32, 32], model.input_mean, model.input_range, 2 * NUM_MODES, model.input_dim, (1, 2), 2, 0.3)
    path = save_weights(tmp_path_factory.mktemp("kinds") / "kinds.pt", network, model.config,
                        outputs=output_space("coherent").metadata())
    return Advisor(QNetworkPolicy.from_file(path))


def test_each_track_carries_its_own_belief_over_its_kind_and_the_decision_mixes_by_it(kinds_advisor):
    belief = kinds_advisor.kind_belief
    cy = make_cycle(kinds_advisor)
    turn_per_period = math.radians(25.0)
    expected = {"straight": belief.initial(1), "turning": belief.initial(1)}
    mode_before = INITIAL_MODE
    for k in range(8):
        t = 10.0 + 5.0 * k
        cy.offer_ownship(own(t), t)
        cy.offer_intruder(intruder(t, "straight", x=1500.0 - 30.0 * k), t)
        cy.offer_intruder(intruder(t, "turning", x=900.0, y=-600.0, heading=math.pi / 2 + k * turn_per_period), t)
        result = cy.step(t)
        assert result is not None and result.valid
        if k:  # the first cycle sees each track for the first time: its prior
            expected["straight"] = belief.update(expected["straight"], 0.0, 15.0)
            expected["turning"] = belief.update(expected["turning"], turn_per_period, 15.0)
        shares = {tr.aircraft_id: tr.straight_belief for tr in result.tracks}
        for who in expected:
            assert shares[who] == pytest.approx(float(expected[who][0]), abs=1e-12)
        # the advisory is the advisor's for these intruders at these beliefs
        states = relative_states_at(cy.ownship, [cy.tracks[w].kin for w in sorted(cy.tracks)], t)
        code, mode, q = kinds_advisor.decide_fused(states, mode_before, kind_share=np.array(
            [shares[w] for w in sorted(cy.tracks)]))
        assert code == result.code and mode == result.mode
        np.testing.assert_allclose(q, result.q_values, atol=1e-6)
        at_prior = kinds_advisor.decide_fused(states, mode_before)[2]
        if k >= 2:  # the beliefs have moved off the prior, and so have the values
            assert np.abs(at_prior - result.q_values).max() > 1e-4
        mode_before = result.mode
    assert shares["straight"] > 0.9 and shares["turning"] < 0.1
    # a new track starts from the prior (the others are not heard this period: the cycle runs
    # when its wait ends)
    cy.offer_intruder(intruder(50.0, "late", x=2000.0), 50.0)
    cy.offer_ownship(own(50.0), 50.0)
    result = cy.step(50.6)
    assert {tr.aircraft_id: tr.straight_belief for tr in result.tracks}["late"] == pytest.approx(0.3)


def test_a_belief_takes_a_feed_faster_than_the_period_as_one_change_per_period(kinds_advisor):
    """A 1 Hz feed turning 5 deg/s: the cycle every 5 s sees a 25-deg change per period."""
    belief = kinds_advisor.kind_belief
    cy = make_cycle(kinds_advisor)
    expected = belief.initial(1)
    for second in range(10, 31):
        t = float(second)
        cy.offer_ownship(own(t), t)
        cy.offer_intruder(intruder(t, heading=math.pi + math.radians(5.0) * (second - 10)), t)
        result = cy.step(t)
        if result is not None and t > 10.0:
            expected = belief.update(expected, math.radians(25.0), 15.0)
        if result is not None:
            assert result.tracks[0].straight_belief == pytest.approx(float(expected[0]), abs=1e-9)
    assert expected[0] < 0.1


def test_a_policy_without_kinds_reports_no_belief():
    from acas_dqn_ros.core.policy import _weights_dir

    one_kind = QNetworkPolicy.from_file(_weights_dir() / "acas_dqn_coherent_qlearning.pt")
    assert one_kind.kind_belief is None
    cy = make_cycle(Advisor(one_kind))
    cy.offer_ownship(own(10.0), 10.0)
    cy.offer_intruder(intruder(10.0), 10.0)
    result = cy.step(10.0)
    assert result.valid and math.isnan(result.tracks[0].straight_belief)
