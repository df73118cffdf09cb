"""advisory_node over real DDS: fuzzed inputs, missing topics, weights errors, restart,
and the safe last message."""
from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest
import torch
from acas_dqn_ros.core.advisor import INITIAL_MODE, MODE_NAMES, NEXT_MODE, mode_by_name
from acas_dqn_ros.core.world import Kinematics, relative_states_at
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.policy import default_table_path, default_weights_path, load_policy_file
from acas_dqn_ros.core.timing import PeriodClock
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .conftest import StateFeeder

pytestmark = pytest.mark.ros
SHIPPED_BANDS = "+score_table_coherent_slow.npz+score_table_coherent_fast.npz"
"""What the node names beside its main policy by default: the coherent variant's envelope bands."""

PERIOD_S = 0.25


class Rig(StateFeeder):
    """A running advisory node (wall time) in a namespace of its own, fed good states by the
    test process at 20 Hz; `advisories` holds (receipt time, message) of everything it said."""

    count = 0

    def __init__(self, node, start_node, params=None, feed_ownship=True, feed_intruder=True):
        from acas_dqn_ros.qos import ADVISORY_SUB_QOS

        from acas_msgs_py.msg import Advisory

        Rig.count += 1
        ns = f"/rig{os.getpid()}_{Rig.count}"  # a namespace per rig: no cross-talk between tests
        self.proc = start_node("advisory_node", {"use_sim_time": False, "advisory_period_s": PERIOD_S,
                                                 "max_wait_s": 0.1, **(params or {})}, namespace=ns)
        super().__init__(node, ns, feed_ownship=False, feed_intruder=False)
        self.advisories: list[tuple[float, object]] = []
        node.create_subscription(Advisory, f"{ns}/advisory", lambda m: self.advisories.append((time.monotonic(), m)),
                                 ADVISORY_SUB_QOS)
        # ready once both state publishers are matched with the node's subscriptions and an
        # advisory has come from it (a message sent before the endpoints match is lost)
        assert node.spin_until(lambda: self.connected() and bool(self.advisories), 30.0), self.proc.output()
        self.t_matched_s = self.now_s()
        self.feed_ownship, self.feed_intruder = feed_ownship, feed_intruder
        if feed_ownship and feed_intruder:  # and the node demonstrably hears both streams
            assert node.spin_until(lambda: sum(m.valid for _, m in self.advisories) >= 2, 30.0), self.proc.output()

    def next_advisories(self, n: int, timeout: float = 10.0, since_s: float | None = None):
        """The next n advisories received; with since_s, only those of cycles that can have
        seen a message sent at since_s (older ones may still sit in the reader's queue)."""
        start = len(self.advisories)

        def fresh():
            got = [m for _, m in self.advisories[start:]]
            if since_s is not None:
                got = [m for m in got if stamp_s(m) >= since_s - PERIOD_S]
            return got

        assert self.node.spin_until(lambda: len(fresh()) >= n, timeout), self.proc.output()[-3000:]
        return fresh()[:n]

    def first(self, predicate, since_s: float, timeout: float = 20.0):
        """The first advisory of a cycle that can have seen a message sent at since_s and
        satisfies predicate: waits for the event itself, not for a number of cycles (a
        loaded machine can take a few cycles to deliver a stream that has just matched)."""
        start = len(self.advisories)

        def found():
            return next((m for _, m in self.advisories[start:]
                         if stamp_s(m) >= since_s - PERIOD_S and predicate(m)), None)

        ok = self.node.spin_until(lambda: found() is not None, timeout)
        assert ok, ([(m.valid, m.reason[:200], list(m.intruder_ids)) for _, m in self.advisories[start:][-5:]],
                    self.proc.output()[-2000:])
        return found()


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


BAD_FLOAT = st.one_of(st.just(math.nan), st.just(math.inf), st.just(-math.inf))
HUGE = st.one_of(st.floats(min_value=2e6, max_value=1e300), st.floats(min_value=-1e300, max_value=-2e6))
# outside what the default node accepts: the ownship 8-30 m/s, intruders 0-80 m/s (the envelope
# bands), each widened by speed_tolerance_mps (2)
BAD_OWN_SPEED = st.one_of(st.floats(min_value=-1e9, max_value=5.9), st.floats(min_value=32.1, max_value=1e9))
BAD_INTRUDER_SPEED = st.one_of(st.floats(min_value=-1e9, max_value=-0.1), st.floats(min_value=82.1, max_value=1e9))

CASES = st.one_of(
    st.tuples(st.sampled_from(["ownship", "intruder_1"]), st.sampled_from(["x", "y", "heading", "speed"]),
              BAD_FLOAT).map(lambda c: (c, "non-finite")),
    st.tuples(st.sampled_from(["ownship", "intruder_1"]), st.sampled_from(["x", "y"]), HUGE).map(
        lambda c: (c, "beyond")),
    st.tuples(st.just("ownship"), st.just("speed"), BAD_OWN_SPEED).map(lambda c: (c, "outside")),
    st.tuples(st.just("intruder_1"), st.just("speed"), BAD_INTRUDER_SPEED).map(lambda c: (c, "outside")),
    st.tuples(st.sampled_from(["ownship", "intruder_1"]), st.just("frame"),
              st.text(min_size=0, max_size=12).filter(lambda s: s != "map")).map(lambda c: (c, "unknown frame")),
    st.tuples(st.sampled_from(["ownship", "intruder_1"]), st.just("stamp_back"),
              st.floats(min_value=0.2, max_value=1e6)).map(lambda c: (c, "out-of-order")),
    st.tuples(st.sampled_from(["ownship", "intruder_1"]), st.just("stamp_ahead"),
              st.floats(min_value=5.0, max_value=1e6)).map(lambda c: (c, "ahead of the clock")),
    st.tuples(st.just("intruder_1"), st.just("empty_id"), st.just(0.0)).map(lambda c: (c, "empty aircraft_id")),
)


@pytest.fixture(scope="module")
def fuzz_rig(rclpy_context, tmp_path_factory):
    from .conftest import ModuleGraph

    graph = ModuleGraph("acas_fuzz", rclpy_context, tmp_path_factory.mktemp("fuzz"))
    rig = Rig(graph.node, graph.start_node, params={"max_state_age_s": 5.0})  # staleness has its own test
    # end-to-end warm-up: a known bad message must come back flagged before fuzzing starts
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        t_sent = rig.now_s()
        rig.pub_own.publish(rig.state("ownship", x=math.nan))
        if any(not m.valid and "non-finite" in m.reason for m in rig.next_advisories(2, since_s=t_sent)):
            break
    else:
        raise AssertionError("the advisory node never flagged a NaN state: " + rig.proc.output()[-2000:])
    rig.next_advisories(2)
    yield rig
    code = rig.proc.stop()
    assert code == 0, rig.proc.output()[-3000:]
    graph.close()


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=CASES)
def test_fuzzed_inputs_flag_the_cycle_and_never_kill_the_node(fuzz_rig, case):
    (who, field, value), expected = case
    rig = fuzz_rig
    kwargs = {"x": 0.0, "y": 0.0, "heading": 0.0, "speed": 15.0} if who == "ownship" else \
        {"x": 1200.0, "y": 100.0, "heading": math.pi, "speed": 15.0}
    aircraft_id = who
    stamp, frame = None, "map"
    if field in ("x", "y", "heading", "speed"):
        kwargs[field] = value
    elif field == "frame":
        frame = value
    elif field == "stamp_back":
        stamp = rig.now_s() - value
    elif field == "stamp_ahead":
        stamp = rig.now_s() + value
    elif field == "empty_id":
        aircraft_id = ""
    msg = rig.state(aircraft_id, stamp_s=stamp, frame=frame, **kwargs)
    t_sent = rig.now_s()
    (rig.pub_own if who == "ownship" else rig.pub_int).publish(msg)
    if who == "ownship":  # a bad ownship state flags the cycle: its advisory must not be followed
        flagged = rig.first(lambda m: not m.valid and expected in m.reason, since_s=t_sent, timeout=10.0)
        assert flagged.code == flagged.INVALID and math.isnan(flagged.commanded_bank_deg)
    elif field == "empty_id":  # names no track: counted only, the advisories stay valid
        assert all(m.valid for m in rig.next_advisories(2, since_s=t_sent))
    else:  # a bad intruder report is counted against its track and never invalidates the advisory
        def refused(m):
            tracks = {t.aircraft_id: t for t in m.tracks}
            return "intruder_1" in tracks and tracks["intruder_1"].refused_reports >= 1
        counted = rig.first(refused, since_s=t_sent, timeout=10.0)
        assert counted.valid and "intruder" not in counted.reason, counted.reason
    assert rig.proc.alive(), rig.proc.output()[-3000:]
    # and the node recovers: good inputs give valid advisories again
    rig.first(lambda m: m.valid, since_s=rig.now_s())


def test_valid_advisory_content(test_node, start_node):
    rig = Rig(test_node, start_node)
    got = [m for m in rig.next_advisories(4) if m.valid]
    m = got[-1]
    assert list(m.intruder_ids) == ["intruder_1"]
    assert m.code < 6 and len(m.q_values) == 6 and np.isfinite(m.q_values).all()
    # q_values are what the node decided on: coherence costs and the COC margin included
    assert m.code == int(np.argmax(np.array(m.q_values, dtype=np.float64)))
    # the shipped policy with its envelope bands (envelope_bands: auto)
    assert m.fusion == "max_sum" and m.policy == "dqn:acas_dqn_coherent.pt" + SHIPPED_BANDS, m.policy
    # the mode is carried from cycle to cycle
    for before, after in zip(got, got[1:]):
        assert after.mode == NEXT_MODE[before.mode, after.code], (before.mode_name, after.code, after.mode_name)
        assert after.mode_name == MODE_NAMES[after.mode]
    t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
    assert abs(round(t / PERIOD_S) * PERIOD_S - t) < 1e-3  # stamped with its cycle time


def test_missing_topics_are_reported(test_node, start_node):
    rig = Rig(test_node, start_node, feed_ownship=False, feed_intruder=False)
    m = rig.next_advisories(1, since_s=rig.t_matched_s + PERIOD_S)[0]  # a cycle after the match, not history
    assert not m.valid and m.reason == "no ownship state received"  # validity is the ownship's alone
    rig.feed_ownship = True  # the ownship alone: valid, nothing to answer (COC), no track
    ownship_only = rig.first(lambda m: m.valid, since_s=rig.now_s())
    assert ownship_only.code == ownship_only.COC and list(ownship_only.tracks) == []
    rig.feed_intruder = True
    rig.first(lambda m: m.valid, since_s=rig.now_s())
    rig.feed_ownship = False  # the ownship topic goes silent: max_state_age_s (1 s) later it is stale
    t_silent = rig.now_s()
    stale = lambda m: not m.valid and "ownship state" in m.reason and "old" in m.reason  # noqa: E731
    assert test_node.spin_until(lambda: any(
        stale(m) and m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 >= t_silent + 1.0
        for _, m in rig.advisories), 15.0), [m.reason for _, m in rig.advisories[-5:]]


def test_shutdown_leaves_an_invalid_last_advisory(test_node, start_node):
    rig = Rig(test_node, start_node)
    code = rig.proc.stop()
    assert code == 0, rig.proc.output()
    test_node.spin_until(lambda: any("shutting down" in m.reason for _, m in rig.advisories), 5.0)
    last = rig.advisories[-1][1]
    assert not last.valid and "shutting down" in last.reason and last.code == last.INVALID


def test_restart_mid_encounter_resumes_within_one_period(test_node, start_node):
    period = 5.0  # the real advisory period
    rig = Rig(test_node, start_node, params={"advisory_period_s": period, "max_wait_s": 0.1})
    rig.proc.kill()
    restarted = start_node("advisory_node", {"use_sim_time": False, "advisory_period_s": period, "max_wait_s": 0.1},
                           namespace=rig.ns)
    # up = its start-up log line (a killed node's name can linger in the graph for a while)
    assert test_node.spin_until(lambda: "advisory node ready" in restarted.output(), 30.0), restarted.output()
    ros_up = rig.now_s()

    def new_valid():  # valid advisories of the restarted node (the killed one's may still be queued)
        return [m for _, m in rig.advisories if m.valid and stamp_s(m) >= ros_up]

    assert test_node.spin_until(lambda: new_valid(), 3 * period), restarted.output()
    # Its first cycle is the first period boundary after it came up; that cycle may still miss
    # the feed while the new participant is discovered, the next one may not.
    periods = PeriodClock(period)
    first = stamp_s(new_valid()[0])
    assert periods.is_boundary(first, 1e-3), first
    assert first <= periods.boundary_at_or_after(ros_up) + period + 1e-3, (first, ros_up)


def _start_expect_failure(start_node, weights_path):
    proc = start_node("advisory_node", {"use_sim_time": False, "weights_path": str(weights_path)})
    proc.proc.wait(timeout=60)
    return proc.proc.returncode, proc.output()


def test_missing_weights_stop_the_node(start_node, tmp_path):
    code, out = _start_expect_failure(start_node, tmp_path / "missing.pt")
    assert code != 0 and "weights file not found" in out


def test_a_table_not_made_yet_stops_the_node_with_the_command_that_makes_it(start_node, tmp_path):
    """The coherent score table is made on demand (not tracked): asked for and absent, the
    node stops at start and says how to make it."""
    proc = start_node("advisory_node", {"use_sim_time": False, "policy_type": "table",
                                        "weights_path": str(tmp_path / "score_table_coherent.npz")})
    proc.proc.wait(timeout=60)
    out = proc.output()
    assert proc.proc.returncode != 0 and "score-table file not found" in out
    assert "acas-solve-table --config config/table/coherent.yaml --out runs/table_coherent --ship coherent" in out


def test_a_band_table_not_made_yet_stops_the_node_with_the_command_that_makes_it(start_node, tmp_path):
    """The envelope bands are policy files too: one missing stops the node at start, naming
    the band and the command that makes it."""
    proc = start_node("advisory_node", {"use_sim_time": False,
                                        "envelope_bands": str(tmp_path / "score_table_coherent_fast.npz")})
    proc.proc.wait(timeout=60)
    out = proc.output()
    assert proc.proc.returncode != 0 and "cannot use envelope_bands" in out and "score-table file not found" in out
    assert "acas-solve-table --config config/table/coherent_fast.yaml --out runs/table_coherent_fast --ship coherent_fast" in out


def _kinds_network(path):
    """A network of the intruder's two kinds (untrained: the node's bookkeeping is what is tested)."""
    from acas_dqn_ros.core.advisor import NUM_MODES, output_space
    from acas_dqn_ros.core.config import EncounterModelConfig
    from acas_dqn_ros.core.model import EncounterModel
    from acas_dqn_ros.core.network import QNetwork
    from acas_dqn_ros.core.weights_file import save_weights

    model = EncounterModel(EncounterModelConfig(intruder_bank_noise_deg=10.0))
    torch.manual_seed(4)
    network = QNetwork([32, 32], model.input_mean, model.input_range, 2 * NUM_MODES, model.input_dim, (1, 2), 2, 0.3)
    return save_weights(path, network, model.config, outputs=output_space("coherent").metadata())


def test_a_network_of_the_intruders_kinds_reports_each_tracks_belief(test_node, start_node, tmp_path):
    """The node carries a belief over each intruder's kind for a policy of two kinds: it starts
    at the prior and, for the feeder's intruder flying straight, rises within a few seconds;
    every track's belief is on the Advisory."""
    rig = Rig(test_node, start_node, params={"weights_path": str(_kinds_network(tmp_path / "kinds.pt"))})

    def belief(m):
        tracks = {t.aircraft_id: t for t in m.tracks}
        return tracks["intruder_1"].straight_belief if m.valid and "intruder_1" in tracks else math.nan

    first = rig.first(lambda m: belief(m) == belief(m), since_s=rig.t_matched_s)
    assert 0.05 <= belief(first) <= 0.95
    risen = rig.first(lambda m: belief(m) > 0.6, since_s=rig.now_s(), timeout=30.0)
    assert belief(risen) <= 0.95 and rig.proc.alive()


def test_a_folder_of_the_intruders_kinds_without_one_kind_stops_the_node_with_what_it_lacks(start_node, tmp_path):
    (tmp_path / "kinds" / "kind_straight").mkdir(parents=True)
    (tmp_path / "kinds" / "kind_straight" / "weights.pt").write_bytes(default_weights_path().read_bytes())
    code, out = _start_expect_failure(start_node, tmp_path / "kinds")
    assert code != 0 and "kind_turning holds neither table.npz nor weights.pt" in out


def test_truncated_weights_stop_the_node(start_node, tmp_path):
    data = default_weights_path().read_bytes()
    bad = tmp_path / "truncated.pt"
    bad.write_bytes(data[: len(data) // 3])
    code, out = _start_expect_failure(start_node, bad)
    assert code != 0 and "truncated" in out


def test_wrong_action_order_stops_the_node(start_node, tmp_path):
    payload = torch.load(default_weights_path(), weights_only=True)
    payload["actions"] = payload["actions"][::-1]
    bad = tmp_path / "reordered.pt"
    torch.save(payload, bad)
    code, out = _start_expect_failure(start_node, bad)
    assert code != 0 and "action order" in out


@pytest.mark.parametrize("variant, file_name", [("coherent", "score_table_coherent.npz"),
                                                ("paper", "score_table_paper.npz")])
def test_score_table_policy_runs_in_the_node(test_node, start_node, variant, file_name):
    rig = Rig(test_node, start_node, params={"policy_type": "table", "policy_variant": variant})
    # The first valid advisory that used the intruder: decided in the initial mode (a valid one
    # before it, on a loaded machine a cycle that timed out before the intruder's first state
    # arrived, had no intruder, which resets the mode).
    def used_the_intruder(m) -> bool:
        return m.valid and len(m.intruder_ids) > 0

    assert test_node.spin_until(lambda: any(used_the_intruder(m) for _, m in rig.advisories), 20.0), \
        rig.proc.output()[-3000:]
    m = next(m for _, m in rig.advisories if used_the_intruder(m))
    assert m.policy == f"table:{file_name}" + (SHIPPED_BANDS if variant == "coherent" else ""), m.policy
    q = np.array(m.q_values, dtype=np.float64)
    assert np.isfinite(q).all() and q.shape == (6,) and m.code == int(np.argmax(q))
    # The node's Q is the table's at the fed geometry, extrapolated from the states' stamp to
    # the cycle time (back by up to one feed interval when the cycle ran on the states that
    # completed it, forward by less than max_state_age_s otherwise); the network's Q is another.
    own, intruder = (Kinematics(0.0, *rig.OWNSHIP[1:], 15.0), Kinematics(0.0, *rig.INTRUDER[1:], 15.0))
    ages = np.linspace(-0.25, 1.0, 501)

    def closest(path):
        advisor = Advisor(load_policy_file(path))
        return min(np.abs(q - advisor.decide_fused(relative_states_at(own, [intruder], age), INITIAL_MODE)[2]).max()
                   for age in ages)

    assert closest(default_table_path(variant)) < 2e-3, q
    assert closest(default_weights_path(variant)) > 0.02, q


def test_a_restarted_node_starts_from_its_stated_mode(test_node, start_node):
    rig = Rig(test_node, start_node, params={"initial_mode": "LEFT_10"}, feed_ownship=False)
    assert "starting in mode LEFT_10" in rig.proc.output()
    # the intruder is held before the ownship is heard: a valid cycle without it (its first
    # state late on a loaded machine) would rightly reset the mode, and the test would not
    # see the stated one
    assert test_node.spin_until(lambda: any(len(m.tracks) for _, m in rig.advisories), 20.0), rig.proc.output()
    rig.feed_ownship = True
    assert test_node.spin_until(lambda: any(m.valid for _, m in rig.advisories), 20.0), rig.proc.output()
    first = next(m for _, m in rig.advisories if m.valid)
    assert len(first.intruder_ids) == 1
    assert first.mode == NEXT_MODE[mode_by_name("LEFT_10"), first.code], (first.code, first.mode_name)


def test_bad_initial_mode_stops_the_node(start_node):
    proc = start_node("advisory_node", {"use_sim_time": False, "initial_mode": "LEFT_30"})
    proc.proc.wait(timeout=60)
    assert proc.proc.returncode != 0 and "initial_mode" in proc.output() and "COC/none" in proc.output()


def test_table_file_errors_stop_the_node(start_node, tmp_path):
    data = default_table_path().read_bytes()
    bad = tmp_path / "truncated.npz"
    bad.write_bytes(data[: len(data) // 2])
    proc = start_node("advisory_node", {"use_sim_time": False, "policy_type": "table", "weights_path": str(bad)})
    proc.proc.wait(timeout=60)
    assert proc.proc.returncode != 0 and "truncated" in proc.output(), proc.output()
    # a network weights file where a table is expected, and the other way round
    for policy_type, path, said in (("table", default_weights_path(), "looks like a dqn"),
                                    ("dqn", default_table_path(), "looks like a table")):
        proc = start_node("advisory_node", {"use_sim_time": False, "policy_type": policy_type,
                                            "weights_path": str(path)})
        proc.proc.wait(timeout=60)
        assert proc.proc.returncode != 0 and said in proc.output(), proc.output()


def test_bad_parameter_stops_the_node(start_node):
    proc = start_node("advisory_node", {"use_sim_time": False, "fusion_mode": "average"})
    proc.proc.wait(timeout=60)
    assert proc.proc.returncode != 0 and "fusion_mode" in proc.output()


def test_a_refused_parameter_set_changes_nothing(rclpy_context):
    """Validation happens before any change is applied: an atomic set with a read-only
    parameter in it is refused whole, and the cycles keep the old values."""
    from acas_dqn_ros.nodes.advisory_node import AdvisoryNode
    from rclpy.parameter import Parameter

    threads = torch.get_num_threads()  # the node sets one thread for itself
    node = AdvisoryNode(context=rclpy_context, parameter_overrides=[Parameter("use_sim_time", value=False)])
    try:
        before = node.cycle.advisor.coc_margin
        refused = node.set_parameters_atomically([Parameter("coc_margin", value=0.5),
                                                  Parameter("policy_type", value="table")])
        assert not refused.successful and "policy_type" in refused.reason
        assert node.cycle.advisor.coc_margin == before == node.get_parameter("coc_margin").value
        refused = node.set_parameters_atomically([Parameter("fusion_mode", value="max_min"),
                                                  Parameter("coc_margin", value=50.0)])  # out of range
        assert not refused.successful and node.cycle.advisor.fusion == "max_sum"
        accepted = node.set_parameters_atomically([Parameter("coc_margin", value=0.5),
                                                   Parameter("fusion_mode", value="max_min")])
        assert accepted.successful and node.cycle.advisor.coc_margin == 0.5 and node.cycle.advisor.fusion == "max_min"
    finally:
        node.destroy_node()
        torch.set_num_threads(threads)


def test_the_reversal_margin_is_a_runtime_parameter(rclpy_context):
    """reversal_margin: an online cost against a reversal (default: the one the shipped
    network's weights file records); a set changes the decision rule and keeps the other
    margin; a memoryless policy refuses any but 0."""
    from acas_dqn_ros.core.policy import default_policy_path, load_policy_file
    from acas_dqn_ros.nodes.advisory_node import AdvisoryNode
    from rclpy.parameter import Parameter

    recorded = load_policy_file(default_policy_path("dqn", "coherent")).default_reversal_margin
    assert recorded is not None and recorded > 0
    threads = torch.get_num_threads()
    node = AdvisoryNode(context=rclpy_context, parameter_overrides=[Parameter("use_sim_time", value=False)])
    try:
        assert node.get_parameter("reversal_margin").value == recorded == node.cycle.advisor.reversal_margin
        assert node.set_parameters_atomically([Parameter("reversal_margin", value=1.5)]).successful
        assert node.set_parameters_atomically([Parameter("coc_margin", value=0.1)]).successful
        assert node.cycle.advisor.reversal_margin == 1.5 and node.cycle.advisor.coc_margin == 0.1
        refused = node.set_parameters_atomically([Parameter("reversal_margin", value=-1.0)])
        assert not refused.successful and node.cycle.advisor.reversal_margin == 1.5
    finally:
        node.destroy_node()
    node = AdvisoryNode(context=rclpy_context, parameter_overrides=[
        Parameter("use_sim_time", value=False), Parameter("policy_variant", value="paper")])
    try:
        assert node.cycle.advisor.space.kind == "memoryless" and node.get_parameter("reversal_margin").value == 0.0
        refused = node.set_parameters_atomically([Parameter("reversal_margin", value=0.5)])
        assert not refused.successful and "memoryless" in refused.reason and node.cycle.advisor.reversal_margin == 0.0
    finally:
        node.destroy_node()
        torch.set_num_threads(threads)


def test_health_on_diagnostics(test_node, start_node):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    rig = Rig(test_node, start_node, params={"diagnostics_rate_hz": 5.0})
    mine = []
    test_node.create_subscription(DiagnosticArray, "/diagnostics",
                                  lambda a: mine.extend(s for s in a.status if s.name.startswith(rig.ns + "/")), 10)
    assert test_node.spin_until(lambda: any(s.level == DiagnosticStatus.OK for s in mine), 20.0), \
        [(s.level, s.message) for s in mine]
    ok = next(s for s in mine if s.level == DiagnosticStatus.OK)
    values = {kv.key: kv.value for kv in ok.values}
    assert values["policy"] == "dqn:acas_dqn_coherent.pt" + SHIPPED_BANDS and values["policy_kind"] == "coherent"
    assert values["envelope.own_speed_mps"] == "6..32" and values["envelope.intruder_speed_mps"] == "0..82"
    recorded = load_policy_file(default_weights_path("coherent")).default_reversal_margin
    assert values["coc_margin"] == "0" and values["reversal_margin"] == f"{recorded:g}" != "0"
    assert float(values["cycle_rate_hz_wall"]) > 0 and int(values["valid_cycles"]) > 0
    assert "input_age_s.ownship" in values and "input_age_s.intruder_1" in values
    rig.feed_ownship = False  # stale ownship: the node reports WARN with the reason
    n = len(mine)
    assert test_node.spin_until(lambda: any(s.level == DiagnosticStatus.WARN and "ownship state" in s.message
                                            for s in mine[n:]), 20.0), [(s.level, s.message) for s in mine[n:]]


def test_all_traffic_in_one_array_message(test_node, start_node):
    """A tracker's AircraftStateArray: every intruder is used, a bad one is flagged by id, and
    states without a stamp take the array's."""
    from acas_msgs_py.msg import AircraftStateArray

    from acas_dqn_ros.qos import STATE_QOS

    rig = Rig(test_node, start_node, feed_intruder=False)
    pub = test_node.create_publisher(AircraftStateArray, f"{rig.ns}/intruders/state_array", STATE_QOS)
    assert test_node.spin_until(lambda: pub.get_subscription_count() >= 1, 20.0)
    bad = {"value": False}

    def feed_array():
        arr = AircraftStateArray()
        arr.header = rig.state("x").header
        arr.states = [rig.state("intruder_a", 1500.0, 200.0, math.pi), rig.state("intruder_b", -900.0, 1200.0, -1.0)]
        unstamped = rig.state("intruder_c", 300.0, -2500.0, 1.5)
        unstamped.header.stamp.sec, unstamped.header.stamp.nanosec = 0, 0
        arr.states.append(unstamped)
        if bad["value"]:
            arr.states.append(rig.state("intruder_bad", math.nan, 0.0, 0.0))
        pub.publish(arr)

    test_node.create_timer(0.05, feed_array)
    # the first valid advisory once the node hears both streams: every intruder of the array in it
    # (a loaded machine can run a valid cycle on the ownship alone before the array's first
    # message is in: no track yet, so it waits for the first cycle that has tracks)
    first_valid = rig.first(lambda m: m.valid and len(m.tracks) > 0, since_s=rig.now_s())
    assert list(first_valid.intruder_ids) == ["intruder_a", "intruder_b", "intruder_c"], first_valid
    bad["value"] = True  # a bad state in the array: its track is listed, the advisory stays valid
    listed = rig.first(lambda m: "intruder_bad" in {t.aircraft_id for t in m.tracks}, since_s=rig.now_s() + PERIOD_S)
    bad_track = next(t for t in listed.tracks if t.aircraft_id == "intruder_bad")
    assert listed.valid and list(listed.intruder_ids) == ["intruder_a", "intruder_b", "intruder_c"]
    assert bad_track.status == bad_track.NOT_USED and "bad report: non-finite position.x" in bad_track.reason
    assert listed.degraded  # where it is is unknown: it could be a threat
