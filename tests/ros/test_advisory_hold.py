"""The advisory node holds a burst of intruder messages unread while no cycle can run before
the ownship's state, and reads them when it comes (AdvisoryAdapter.hold_intruder_states).
That must give the very cycles of a node that reads each message as it comes: two nodes in
this process take the same messages at the same times, one holding and one not, and every
advisory and counter must be equal."""
from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.ros

PERIOD_S = 1.0


def _state_bytes(aircraft_id: str, t_s: float, x: float, y: float, heading: float, speed: float,
                 frame: str = "map") -> bytes:
    from rclpy.serialization import serialize_message

    from acas_dqn_ros.common import s_to_stamp
    from acas_msgs_py.msg import AircraftState

    m = AircraftState()
    s_to_stamp(t_s, m.header.stamp)
    m.header.frame_id = frame
    m.aircraft_id = aircraft_id
    m.position.x, m.position.y = x, y
    m.heading_rad, m.ground_speed_mps = heading, speed
    return serialize_message(m)


def _array_bytes(t_s: float, states: list[tuple]) -> bytes:
    from rclpy.serialization import deserialize_message, serialize_message

    from acas_dqn_ros.common import s_to_stamp
    from acas_msgs_py.msg import AircraftState, AircraftStateArray

    arr = AircraftStateArray()
    s_to_stamp(t_s, arr.header.stamp)
    arr.header.frame_id = "map"
    arr.states = [deserialize_message(_state_bytes(*s), AircraftState) for s in states]
    return serialize_message(arr)


def _events(seed: int) -> list[tuple]:
    """(kind, now_s, bytes) in arrival order: a few periods of an ownship and eight intruders,
    with late, missing, refused, out-of-order, unreadable and array-borne states and timer ticks."""
    rng = np.random.default_rng(seed)
    events = []
    ids = [f"intruder_{i}" for i in range(8)]
    pos = {i: rng.uniform(-2500, 2500, 2) for i in ids}
    heading = {i: float(rng.uniform(-math.pi, math.pi)) for i in ids}
    for k in range(40):
        t_c = 100.0 + k * PERIOD_S
        now = t_c + float(rng.uniform(0.0, 0.02))
        order = list(rng.permutation(len(ids) + 1))  # the ownship (index 8) anywhere in the burst
        if rng.random() < 0.15:
            order.remove(len(ids))  # the ownship misses this cycle
        for j in order:
            now += float(rng.exponential(0.002))
            if j == len(ids):
                stamp = t_c + (0.0 if rng.random() < 0.9 else -0.5)  # sometimes stale
                speed = 15.0 if rng.random() < 0.95 else math.nan  # sometimes refused
                events.append(("ownship", now, _state_bytes("ownship", stamp, 0.0, 0.0, 0.0, speed)))
                continue
            who = ids[j]
            roll = rng.random()
            if roll < 0.1:
                continue  # this track misses its update (coasts)
            stamp = t_c + float(rng.uniform(0.0, 0.01))
            speed = 15.0
            frame = "map"
            if roll < 0.15:
                speed = float(rng.choice([math.nan, 150.0, -1.0]))
            elif roll < 0.18:
                frame = "odom"
            elif roll < 0.21:
                stamp -= 3.0  # out of order
            elif roll < 0.24:
                events.append(("intruder", now, b"\x00\x01\x00\x00\x07"))  # unreadable
                continue
            elif roll < 0.27:
                events.append(("array", now, _array_bytes(stamp, [(who, 0.0, *pos[who], heading[who], speed)])))
                continue
            events.append(("intruder", now, _state_bytes(who, stamp, *pos[who], heading[who], speed, frame)))
        for _ in range(int(rng.integers(0, 3))):  # timer ticks in the period, some past max_wait_s
            now += float(rng.uniform(0.01, 0.4))
            events.append(("timer", now, b""))
    return events


def _node(context, hold: bool):
    from rclpy.parameter import Parameter

    from acas_dqn_ros.nodes.advisory_node import AdvisoryNode

    node = AdvisoryNode(context=context, parameter_overrides=[
        Parameter("use_sim_time", value=False), Parameter("advisory_period_s", value=PERIOD_S),
        Parameter("max_wait_s", value=0.2), Parameter("envelope_bands", value="none")])
    node.hold_intruder_states = hold
    node.results = []
    node._publish = node.results.append  # the results themselves, not their bytes
    return node


def _feed(node, events) -> int:
    most_held = 0
    for kind, now, data in events:
        if kind == "timer":
            node._try_cycle(now)
        else:
            getattr(node, f"_on_{kind}")(data, now)
        most_held = max(most_held, len(node._held))
    node._try_cycle(events[-1][1] + 5.0)
    return most_held


def _comparable(result) -> tuple:
    q = tuple(None if math.isnan(v) else v for v in np.asarray(result.q_values, dtype=float))
    tau = tuple(None if math.isnan(v) else v for v in result.tau_s)
    tracks = tuple((t.aircraft_id, t.status, None if math.isnan(t.age_s) else t.age_s,
                    None if math.isnan(t.range_m) else t.range_m, t.threat_possible, t.reason, t.refused_reports)
                   for t in result.tracks)
    return (result.t_s, result.valid, result.code, result.mode, q, result.intruder_ids, result.reason, tau,
            tracks, result.degraded)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_holding_intruder_states_gives_the_same_cycles(rclpy_context, seed):
    import torch

    threads = torch.get_num_threads()
    events = _events(seed)
    held, plain = _node(rclpy_context, True), _node(rclpy_context, False)
    try:
        most_held = _feed(held, events)
        assert _feed(plain, events) == 0
        assert most_held >= 3, "the bursts before the ownship's state were not held"
        assert len(held.results) >= 30
        assert [_comparable(r) for r in held.results] == [_comparable(r) for r in plain.results]
        assert sum(r.valid for r in held.results) >= 10 and sum(not r.valid for r in held.results) >= 1
        assert held.cycle.counters == plain.cycle.counters
        assert sum(held.cycle.counters.refused.values()) >= 10
    finally:
        held.destroy_node()
        plain.destroy_node()
        torch.set_num_threads(threads)
