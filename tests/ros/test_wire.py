"""acas_dqn_ros.wire against rclpy's own serialization: what the node reads from raw bytes is
what the rosidl message says, and the Advisory it writes is the message `advisory_msg` builds."""
from __future__ import annotations

import array
import math
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytestmark = pytest.mark.ros

rclpy_serialization = pytest.importorskip("rclpy.serialization")
serialize_message, deserialize_message = rclpy_serialization.serialize_message, rclpy_serialization.deserialize_message

from acas_msgs_py.msg import Advisory, AircraftState, AircraftStateArray  # noqa: E402

from acas_dqn_ros import wire  # noqa: E402
from acas_dqn_ros.core.advisor import MODE_NAMES  # noqa: E402
from acas_dqn_ros.core.cycle import CycleResult, StateReport, TrackStatus  # noqa: E402
from acas_dqn_ros.nodes.advisory_messages import advisory_msg  # noqa: E402

TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)
FLOAT = st.floats(allow_nan=True, allow_infinity=True)
FLOAT32 = st.floats(width=32)  # the float32 fields: what they can hold, NaN and inf included


def same(a, b) -> bool:
    """Equal, NaN equal to NaN, -0.0 to 0.0 (floats compared as values)."""
    if isinstance(a, float) or isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return a == b


def state_msg(aircraft_id, frame_id, sec, nanosec, values, altitude_unknown) -> AircraftState:
    m = AircraftState()
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = sec, nanosec, frame_id
    m.aircraft_id = aircraft_id
    (m.position.x, m.position.y, m.position.z, m.heading_rad, m.ground_speed_mps, m.vertical_speed_mps,
     m.bank_deg) = (float(v) for v in values)
    m.altitude_unknown = altitude_unknown
    return m


STATES = st.builds(state_msg, TEXT, TEXT, st.integers(-2**31, 2**31 - 1), st.integers(0, 999_999_999),
                   st.lists(FLOAT, min_size=7, max_size=7), st.booleans())


def report_of(msg: AircraftState) -> StateReport:
    """What an AircraftState message says, as the core's report (the mapping `wire` must make)."""
    return StateReport(msg.aircraft_id, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, msg.header.frame_id,
                       msg.position.x, msg.position.y, msg.heading_rad, msg.ground_speed_mps, msg.position.z,
                       msg.vertical_speed_mps, bool(msg.altitude_unknown))


def assert_report_is(report, msg: AircraftState) -> None:
    expected = report_of(msg)
    for name in expected._fields:
        assert same(getattr(report, name), getattr(expected, name)), name


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(STATES)
def test_a_state_reads_as_rclpy_deserializes_it(msg):
    assert_report_is(wire.read_state(serialize_message(msg)), msg)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(STATES, max_size=6), TEXT, st.integers(0, 2**31 - 1), st.integers(0, 999_999_999),
       st.lists(st.booleans(), min_size=6, max_size=6))
def test_an_array_reads_as_the_node_took_it(states, frame_id, sec, nanosec, unstamped):
    arr = AircraftStateArray()
    arr.header.stamp.sec, arr.header.stamp.nanosec, arr.header.frame_id = sec, nanosec, frame_id
    for state, zero in zip(states, unstamped):
        if zero:
            state.header.stamp.sec = state.header.stamp.nanosec = 0
    arr.states = states
    reports = wire.read_state_array(serialize_message(arr))
    assert len(reports) == len(states)
    for report, state in zip(reports, states):
        if state.header.stamp.sec == 0 and state.header.stamp.nanosec == 0:  # takes the array's stamp
            state.header.stamp = arr.header.stamp
            state.header.frame_id = state.header.frame_id or frame_id
        assert_report_is(report, state)


def test_a_big_endian_state_reads_too():
    m = state_msg("icao_4ca123", "map", 12, 500_000_000, [1.0, -2.0, 30.0, 0.5, 15.0, -1.0, 5.0], False)
    body = struct.pack(">iI", 12, 500_000_000) + struct.pack(">I", 4) + b"map\x00" + struct.pack(">I", 12) \
        + b"icao_4ca123\x00" + struct.pack(">7d", 1.0, -2.0, 30.0, 0.5, 15.0, -1.0, 5.0) + b"\x00"
    assert_report_is(wire.read_state(b"\x00\x00\x00\x00" + body), m)


@pytest.mark.parametrize("cut", [0, 3, 4, 10, 20, 40, 84])
def test_truncated_or_broken_bytes_are_refused_with_the_reason(cut):
    good = serialize_message(state_msg("a", "map", 1, 0, [0.0] * 7, False))
    with pytest.raises(wire.WireError):
        wire.read_state(good[:cut])


def test_bad_lengths_headers_and_text_are_refused():
    good = bytearray(serialize_message(state_msg("ab", "map", 1, 0, [0.0] * 7, False)))
    bad_header = b"\x00\x07" + bytes(good[2:])  # not plain CDR
    long_string = bytes(good[:12]) + struct.pack("<I", 10**9) + bytes(good[16:])
    no_nul = bytearray(good)
    no_nul[19] = ord("x")  # the frame id's final NUL
    bad_utf8 = bytearray(good)
    bad_utf8[16] = 0xFF
    for data in (bad_header, long_string, bytes(no_nul), bytes(bad_utf8)):
        with pytest.raises(wire.WireError):
            wire.read_state(data)
    too_many = bytearray(serialize_message(AircraftStateArray()))
    too_many[-4:] = struct.pack("<I", wire.MAX_STATES + 1)
    with pytest.raises(wire.WireError):
        wire.read_state_array(bytes(too_many))


TRACKS = st.builds(TrackStatus, TEXT, st.integers(0, 2), FLOAT32, FLOAT32, st.booleans(), TEXT,
                   st.integers(0, 2**40), FLOAT32)
RESULTS = st.builds(
    lambda t_s, valid, code, mode, q, ids, taus, assumed, reason, tracks, degraded: CycleResult(
        t_s, valid, code, mode, np.array(q), tuple(ids), reason, tau_s=tuple(taus[:len(ids)]),
        co_altitude_assumed=tuple(assumed), tracks=tuple(tracks), degraded=degraded),
    st.floats(0, 2**31 - 1), st.booleans(), st.integers(0, 5), st.integers(0, len(MODE_NAMES) - 1),
    st.lists(FLOAT32, min_size=6, max_size=6), st.lists(TEXT, max_size=4), st.lists(FLOAT32, min_size=4, max_size=4),
    st.lists(TEXT, max_size=3), TEXT, st.lists(TRACKS, max_size=5), st.booleans())


def as_fields(msg) -> dict:
    """A message as nested plain values, float32 fields as the wire holds them."""
    out = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, "get_fields_and_field_types"):
            value = as_fields(value)
        elif isinstance(value, (list, tuple, np.ndarray)) and len(value) and hasattr(value[0], "get_fields_and_field_types"):
            value = [as_fields(v) for v in value]
        elif isinstance(value, (np.ndarray, array.array)):
            value = value.tolist()
        out[name] = value
    return out


def assert_same_fields(a, b, where="") -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same_fields(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_fields(x, y, f"{where}[{i}]")
    else:
        assert same(a, b), f"{where}: {a!r} != {b!r}"


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(RESULTS, TEXT, TEXT, st.sampled_from(["max_sum", "max_min"]))
def test_the_written_advisory_is_the_message_advisory_msg_builds(result, frame_id, policy, fusion):
    data = wire.advisory_bytes(result, frame_id, policy, fusion)
    expected = advisory_msg(result, frame_id, policy, fusion)
    # through rclpy both ways, so the float32 fields compare as the wire holds them
    reference = deserialize_message(serialize_message(expected), Advisory)
    assert_same_fields(as_fields(deserialize_message(data, Advisory)), as_fields(reference))
    mine = wire.read_advisory(data)
    assert mine["valid"] == result.valid and mine["mode_name"] == MODE_NAMES[result.mode]
    assert [t["aircraft_id"] for t in mine["tracks"]] == [t.aircraft_id for t in result.tracks]
    assert wire.read_advisory(serialize_message(expected))["reason"] == result.reason
    assert wire.read_advisory_stamp_s(data) == pytest.approx(result.t_s, abs=1e-9 * max(1.0, result.t_s))
