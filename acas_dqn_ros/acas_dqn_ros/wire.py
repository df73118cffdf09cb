"""The advisory node's messages on the wire: CDR read and written without rosidl's Python
message objects.

rclpy turns every message it takes into a Python object, field by field through checking
setters (an AircraftState costs 30-40 us here, an Advisory with 20 tracks 110 us to build and
another 110 us to serialize), and most of the advisory node's time over its floor went there.
The node subscribes to its state streams raw (serialized bytes) and reads them here straight
into the core's `StateReport`, and publishes its Advisory as bytes written here. The bytes on
the topics are the very CDR a rosidl message would be: any subscriber, `ros2 topic echo`, bags
and rclcpp read them as acas_msgs_py messages (tests/test_wire.py checks both ways against
rclpy's own serialization). Only the layouts of AircraftState, AircraftStateArray and Advisory
are here; a change to those .msg files must change this module (the tests fail otherwise).

Plain (XCDR1) CDR as rmw_fastrtps writes it: a 4-byte encapsulation header (0x0001 little
endian, 0x0000 big endian), each primitive aligned to its size from the end of that header,
strings as a uint32 length counting a final NUL, sequences as a uint32 count. Importing this
module imports neither rclpy nor the messages.
"""
from __future__ import annotations

import math
import struct

from .core.advisor import MODE_NAMES, MODE_SENSE
from .core.cycle import CycleResult, StateReport
from .core.timing import sec_nanosec
from .core.world import alert_bank

HEADER_LE = b"\x00\x01\x00\x00"
BODY_START = 4
MAX_STRING_BYTES = 1 << 16
"""Longest string a state message may carry (an aircraft id, a frame id): longer is refused."""
MAX_STATES = 10_000
"""Most states one AircraftStateArray may carry."""


class WireError(ValueError):
    """Bytes that are not the message they should be (truncated, bad lengths, bad text)."""


class _Layout:
    """The struct formats of one byte order."""

    def __init__(self, order: str):
        self.u32 = struct.Struct(order + "I")
        self.stamp = struct.Struct(order + "iI")
        self.state_values = struct.Struct(order + "7d")
        self.f64 = struct.Struct(order + "d")
        self.f32 = struct.Struct(order + "f")
        self.q6 = struct.Struct(order + "6f")
        self.track_values = struct.Struct(order + "ff?")
        self.track_block = struct.Struct(order + "ff?3xI")  # age, range, threat, padding, refused


_LE, _BE = _Layout("<"), _Layout(">")


def _layout(buf) -> _Layout:
    if len(buf) < BODY_START:
        raise WireError(f"{len(buf)} bytes: shorter than the CDR header")
    kind = bytes(buf[:2])
    if kind == b"\x00\x01":
        return _LE
    if kind == b"\x00\x00":
        return _BE
    raise WireError(f"encapsulation {kind.hex()}: not plain CDR (0000 or 0001)")


def _aligned(pos: int, n: int) -> int:
    return pos + (-(pos - BODY_START)) % n


def _string(buf, pos: int, lay: _Layout) -> tuple[str, int]:
    pos = _aligned(pos, 4)
    (n,) = lay.u32.unpack_from(buf, pos)
    pos += 4
    if n == 0 or n > MAX_STRING_BYTES or pos + n > len(buf):
        raise WireError(f"string of {n} bytes at byte {pos - 4} of {len(buf)}")
    if buf[pos + n - 1] != 0:
        raise WireError(f"string at byte {pos - 4} not NUL-terminated")
    try:
        return bytes(buf[pos:pos + n - 1]).decode("utf-8"), pos + n
    except UnicodeDecodeError as exc:
        raise WireError(f"string at byte {pos - 4}: {exc}") from None


def _state(buf, pos: int, lay: _Layout, stamp_default=None) -> tuple[StateReport, int]:
    pos = _aligned(pos, 4)
    sec, nanosec = lay.stamp.unpack_from(buf, pos)
    frame_id, pos = _string(buf, pos + 8, lay)
    aircraft_id, pos = _string(buf, pos, lay)
    pos = _aligned(pos, 8)
    x, y, z, heading, speed, vz, _bank = lay.state_values.unpack_from(buf, pos)
    pos += 56
    if pos >= len(buf):
        raise WireError(f"state ends at byte {pos - 4}, the message has {len(buf) - 4}")
    altitude_unknown = buf[pos] != 0
    if stamp_default is not None and sec == 0 and nanosec == 0:
        (sec, nanosec), frame_id = stamp_default[0], frame_id or stamp_default[1]
    return StateReport(aircraft_id, sec + nanosec * 1e-9, frame_id, x, y, heading, speed, z, vz,
                       altitude_unknown), pos + 1


def read_state(buf) -> StateReport:
    """An AircraftState's bytes as the core's StateReport (WireError: what is wrong)."""
    try:
        return _state(buf, BODY_START, _layout(buf))[0]
    except struct.error as exc:
        raise WireError(f"truncated AircraftState ({len(buf)} bytes): {exc}") from None


def read_state_array(buf) -> list[StateReport]:
    """An AircraftStateArray's states; a state stamped zero takes the array's stamp and, when
    its own is empty, its frame_id (WireError: what is wrong)."""
    lay = _layout(buf)
    try:
        stamp = lay.stamp.unpack_from(buf, BODY_START)
        frame_id, pos = _string(buf, BODY_START + 8, lay)
        pos = _aligned(pos, 4)
        (count,) = lay.u32.unpack_from(buf, pos)
        if count > MAX_STATES:
            raise WireError(f"{count} states (at most {MAX_STATES})")
        pos += 4
        states = []
        for _ in range(count):
            state, pos = _state(buf, pos, lay, (stamp, frame_id))
            states.append(state)
        return states
    except struct.error as exc:
        raise WireError(f"truncated AircraftStateArray ({len(buf)} bytes): {exc}") from None


# ---------------------------------------------------------------------------- writing
_U32 = _LE.u32.pack
_F32 = _LE.f32.pack


_ZEROS = tuple(b"\x00" * n for n in range(8))


def _pad(out: bytearray, n: int) -> None:
    r = (len(out) - BODY_START) % n
    if r:
        out += _ZEROS[n - r]


def _put_string(out: bytearray, text: str) -> None:
    data = text.encode("utf-8")
    _pad(out, 4)
    out += _U32(len(data) + 1)
    out += data
    out += b"\x00"


def _put_strings(out: bytearray, texts) -> None:
    _pad(out, 4)
    out += _U32(len(texts))
    for text in texts:
        _put_string(out, text)


def advisory_bytes(result: CycleResult, frame_id: str, policy: str, fusion: str) -> bytes:
    """The Advisory of a cycle's result, serialized (little-endian CDR): the message that
    `nodes.advisory_messages.advisory_msg` builds, field for field."""
    out = bytearray(HEADER_LE)
    out += _LE.stamp.pack(*sec_nanosec(result.t_s))
    _put_string(out, frame_id)
    out.append(int(result.code))
    _pad(out, 8)
    out += _LE.f64.pack(alert_bank(result.code) if result.valid else math.nan)
    out += _LE.q6.pack(*(float(v) for v in result.q_values))  # float32[6]: aligned 4 already
    _put_strings(out, result.intruder_ids)
    _pad(out, 4)
    out += _U32(len(result.tau_s))
    for v in result.tau_s:
        out += _F32(v)
    _put_strings(out, result.co_altitude_assumed)
    out.append(bool(result.valid))
    _put_string(out, result.reason)
    _put_string(out, policy)
    _put_string(out, fusion)
    _pad(out, 4)
    out += _U32(len(result.tracks))
    block = _LE.track_block.pack
    for aircraft_id, status, age_s, range_m, threat_possible, reason, refused_reports, belief in result.tracks:
        _put_string(out, aircraft_id)
        out.append(int(status))
        _pad(out, 4)
        out += block(age_s, range_m, bool(threat_possible), min(int(refused_reports), 2**32 - 1))
        reason = reason.encode("utf-8")  # aligned 4 after the block
        out += _U32(len(reason) + 1)
        out += reason
        out += b"\x00"
        _pad(out, 4)
        out += _F32(belief)
    out.append(bool(result.degraded))
    out += struct.pack("<bB", int(MODE_SENSE[result.mode]), int(result.mode))
    _put_string(out, MODE_NAMES[result.mode])
    return bytes(out)


def read_advisory_stamp_s(buf) -> float:
    """The header stamp of a serialized Advisory (or any message that starts with a Header)."""
    sec, nanosec = _layout(buf).stamp.unpack_from(buf, BODY_START)
    return sec + nanosec * 1e-9


def read_advisory(buf) -> dict:
    """A serialized Advisory as a dict of its fields (tracks as dicts), for readers that
    need a few fields fast (acas-bench-ros) and for the tests of `advisory_bytes`."""
    lay = _layout(buf)
    try:
        sec, nanosec = lay.stamp.unpack_from(buf, BODY_START)
        out: dict = {"stamp_s": sec + nanosec * 1e-9}
        out["frame_id"], pos = _string(buf, BODY_START + 8, lay)
        out["code"] = buf[pos]
        pos = _aligned(pos + 1, 8)
        (out["commanded_bank_deg"],) = lay.f64.unpack_from(buf, pos)
        out["q_values"] = list(lay.q6.unpack_from(buf, pos + 8))
        pos += 32

        def strings(pos):
            pos = _aligned(pos, 4)
            (n,) = lay.u32.unpack_from(buf, pos)
            pos += 4
            items = []
            for _ in range(n):
                s, pos = _string(buf, pos, lay)
                items.append(s)
            return items, pos

        out["intruder_ids"], pos = strings(pos)
        pos = _aligned(pos, 4)
        (n,) = lay.u32.unpack_from(buf, pos)
        out["tau_s"] = [lay.f32.unpack_from(buf, pos + 4 + 4 * i)[0] for i in range(n)]
        out["co_altitude_assumed"], pos = strings(pos + 4 + 4 * n)
        out["valid"] = buf[pos] != 0
        out["reason"], pos = _string(buf, pos + 1, lay)
        out["policy"], pos = _string(buf, pos, lay)
        out["fusion"], pos = _string(buf, pos, lay)
        pos = _aligned(pos, 4)
        (n,) = lay.u32.unpack_from(buf, pos)
        pos += 4
        tracks = []
        for _ in range(n):
            track: dict = {}
            track["aircraft_id"], pos = _string(buf, pos, lay)
            track["status"] = buf[pos]
            pos = _aligned(pos + 1, 4)
            track["age_s"], track["range_m"], track["threat_possible"] = lay.track_values.unpack_from(buf, pos)
            pos = _aligned(pos + 9, 4)
            (track["refused_reports"],) = lay.u32.unpack_from(buf, pos)
            track["reason"], pos = _string(buf, pos + 4, lay)
            pos = _aligned(pos, 4)
            (track["straight_belief"],) = lay.f32.unpack_from(buf, pos)
            pos += 4
            tracks.append(track)
        out["tracks"] = tracks
        out["degraded"] = buf[pos] != 0
        out["last_sense"], out["mode"] = struct.unpack_from(lay.u32.format[0] + "bB", buf, pos + 1)
        out["mode_name"], pos = _string(buf, pos + 3, lay)
        return out
    except (struct.error, IndexError) as exc:
        raise WireError(f"truncated Advisory ({len(buf)} bytes): {exc}") from None
