"""Inputs as real drone stacks publish them, turned into the product's local-frame states.

Traffic arrives from ADS-B receivers in WGS84 (PX4 `TransponderReport`, MAVROS
`mavros_msgs/ADSBVehicle`, both carried here as `acas_msgs_py/TrafficReport`), the ownship as
`nav_msgs/Odometry` (REP 105: pose in the odometry frame, twist in the child frame) or as a
GNSS fix (`sensor_msgs/NavSatFix`) with a velocity. This module is ROS-free: it works on the
messages' values, so the `traffic_adapter` node is a thin adapter and the conversions are
tested without DDS.

Geodetic to local ENU goes through `pymap3d` (WGS84 ellipsoid) around one stated reference
point (`GeodeticReference`); every node of a vehicle must use the same one, which is why the
adapter publishes the reference it uses.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import wrap_angle

ADSB_FLAG_VALID_COORDS = 1
ADSB_FLAG_VALID_ALTITUDE = 2
ADSB_FLAG_VALID_HEADING = 4
ADSB_FLAG_VALID_VELOCITY = 8
ADSB_FLAG_VERTICAL_VELOCITY_VALID = 128
"""MAVLink ADSB_FLAGS bits, as PX4's TransponderReport and MAVROS' ADSBVehicle carry them."""

DROP_REASONS = ("position invalid", "position not finite", "latitude out of range", "longitude out of range",
                "no data time", "no geodetic reference", "own transponder")
"""Why a traffic report gives no intruder state (counted per reason by the adapter)."""
NO_VELOCITY_REASONS = ("velocity invalid", "velocity not finite")
"""Why a placed report has no usable velocity. Such a report is still forwarded, with NaN
heading and ground speed: the advisory node then lists its track as not used (a bad report)
and flags the advisory degraded when the track is close (counted per reason by the adapter)."""

SIM_REFERENCE = (47.397742, 8.545594, 488.0)
"""The geodetic origin simulated drone-stack inputs use by default (PX4's SITL home)."""

MIN_SPEED_FOR_COURSE_MPS = 0.5
"""Below this ground speed an ownship's course is its yaw (a hovering drone has no track)."""


@dataclass(frozen=True)
class GeodeticReference:
    """The WGS84 point (degrees, metres above the ellipsoid) at the origin of the local ENU frame."""

    latitude_deg: float
    longitude_deg: float
    altitude_m: float

    def __post_init__(self) -> None:
        check_geodetic(self.latitude_deg, self.longitude_deg, self.altitude_m, "the geodetic reference")


def position_problem(latitude_deg: float, longitude_deg: float) -> str:
    """Why a WGS84 position is unusable (one of DROP_REASONS), or "" when it is usable."""
    if not (math.isfinite(latitude_deg) and math.isfinite(longitude_deg)):
        return "position not finite"
    if not -90.0 <= latitude_deg <= 90.0:
        return "latitude out of range"
    if not -180.0 <= longitude_deg <= 180.0:
        return "longitude out of range"
    return ""


def check_geodetic(latitude_deg: float, longitude_deg: float, altitude_m: float, what: str) -> None:
    """ValueError unless the point is a finite WGS84 point."""
    problem = position_problem(latitude_deg, longitude_deg)
    if problem == "position not finite" or not math.isfinite(altitude_m):
        raise ValueError(f"{what}: non-finite latitude, longitude or altitude "
                         f"({latitude_deg}, {longitude_deg}, {altitude_m})")
    if problem == "latitude out of range":
        raise ValueError(f"{what}: latitude {latitude_deg} deg outside -90..90")
    if problem == "longitude out of range":
        raise ValueError(f"{what}: longitude {longitude_deg} deg outside -180..180")


def geodetic_to_enu(latitude_deg, longitude_deg, altitude_m, ref: GeodeticReference):
    """East, north, up (m) of WGS84 points in the reference's local tangent plane."""
    import pymap3d

    e, n, u = pymap3d.geodetic2enu(latitude_deg, longitude_deg, altitude_m, ref.latitude_deg, ref.longitude_deg,
                                   ref.altitude_m)
    return float(e), float(n), float(u)


def enu_to_geodetic(east_m, north_m, up_m, ref: GeodeticReference):
    """The inverse of geodetic_to_enu: latitude, longitude (deg) and altitude (m)."""
    import pymap3d

    lat, lon, alt = pymap3d.enu2geodetic(east_m, north_m, up_m, ref.latitude_deg, ref.longitude_deg, ref.altitude_m)
    return float(lat), float(lon), float(alt)


def track_to_heading_rad(track_rad: float) -> float:
    """Course clockwise from true north (aviation) to REP 103 heading counter-clockwise from east."""
    return float(wrap_angle(math.pi / 2.0 - track_rad))


def heading_to_track_rad(heading_rad: float) -> float:
    """REP 103 heading to course clockwise from true north, 0..2pi."""
    return float((math.pi / 2.0 - heading_rad) % (2.0 * math.pi))


@dataclass(frozen=True)
class Traffic:
    """One traffic report's values (the fields of acas_msgs_py/TrafficReport)."""

    icao_address: int
    callsign: str
    t_s: float
    """When the report was received (its header stamp)."""
    latitude_deg: float
    longitude_deg: float
    position_valid: bool
    altitude_m: float
    altitude_valid: bool
    track_rad: float
    track_valid: bool
    horizontal_speed_mps: float
    horizontal_velocity_valid: bool
    vertical_speed_mps: float
    vertical_velocity_valid: bool
    time_since_last_contact_s: float = 0.0

    @property
    def aircraft_id(self) -> str:
        """The state's aircraft_id: the ICAO address, as ADS-B identifies an aircraft."""
        return f"icao_{int(self.icao_address) & 0xFFFFFF:06x}"


@dataclass(frozen=True)
class LocalState:
    """A state in the local ENU frame, what acas_msgs_py/AircraftState carries."""

    aircraft_id: str
    t_s: float
    x_m: float
    y_m: float
    z_m: float
    heading_rad: float
    ground_speed_mps: float
    vertical_speed_mps: float
    altitude_unknown: bool


def traffic_to_state(report: Traffic, ref: GeodeticReference | None,
                     ownship_icao_address: int = 0) -> tuple[LocalState | None, str]:
    """(the report as a local state, "" or one of NO_VELOCITY_REASONS) or (None, the reason it
    gives none: DROP_REASONS).

    The state is stamped with the time of its data (the report's stamp less its time since
    last contact), so consumers extrapolate it like any other state. How old a state may be is
    the advisory node's to judge (`core.cycle.CycleLimits`, the one owner of the ages), not
    this conversion's. A missing altitude gives a state whose altitude is unknown (treated as
    co-altitude by altitude-aware logic); a missing vertical speed is 0; a missing or
    non-finite horizontal velocity gives NaN heading and speed and says why."""
    if ownship_icao_address and (int(report.icao_address) & 0xFFFFFF) == (ownship_icao_address & 0xFFFFFF):
        return None, "own transponder"
    if not report.position_valid:
        return None, "position invalid"
    problem = position_problem(report.latitude_deg, report.longitude_deg)
    if problem:
        return None, problem
    age_s = report.time_since_last_contact_s if math.isfinite(report.time_since_last_contact_s) else math.inf
    t_data = report.t_s - max(age_s, 0.0)
    if not math.isfinite(t_data):
        return None, "no data time"
    if ref is None:
        return None, "no geodetic reference"
    altitude_known = report.altitude_valid and math.isfinite(report.altitude_m)
    e, n, u = geodetic_to_enu(report.latitude_deg, report.longitude_deg,
                              report.altitude_m if altitude_known else ref.altitude_m, ref)
    vz = report.vertical_speed_mps
    vz = vz if altitude_known and report.vertical_velocity_valid and math.isfinite(vz) else 0.0
    why = ""
    if not (report.horizontal_velocity_valid and report.track_valid):
        why = "velocity invalid"
    elif not (math.isfinite(report.track_rad) and math.isfinite(report.horizontal_speed_mps)
              and report.horizontal_speed_mps >= 0.0):
        why = "velocity not finite"
    heading, speed = ((track_to_heading_rad(report.track_rad), float(report.horizontal_speed_mps)) if not why
                      else (math.nan, math.nan))
    return LocalState(report.aircraft_id, t_data, e, n, u if altitude_known else 0.0, heading, speed, float(vz),
                      not altitude_known), why


# ---------------------------------------------------------------- the sources' own messages
def _flag(flags: int, bit: int) -> bool:
    return bool(int(flags) & bit)


def _seconds(value) -> float:
    """A plain number of seconds, or a builtin_interfaces/Duration (MAVROS' tslc)."""
    if hasattr(value, "sec"):
        return float(value.sec) + float(getattr(value, "nanosec", 0)) * 1e-9
    return float(value)


def _text(value) -> str:
    if isinstance(value, (bytes, bytearray)):
        value = value.decode("ascii", "replace")
    if isinstance(value, (list, tuple, np.ndarray)):  # char[9] arrays (px4_msgs): ints or 1-char strings
        value = "".join(c if isinstance(c, str) else chr(int(c)) for c in value)
    return str(value).split("\0")[0].strip()


def from_px4_transponder_report(msg, received_s: float) -> Traffic:
    """PX4 `px4_msgs/TransponderReport` (uXRCE-DDS): heading in **radians**, 0..2pi from north;
    lat/lon in degrees; altitude m; velocities m/s, vertical up positive; tslc s; MAVLink flags."""
    flags = int(msg.flags)
    return Traffic(int(msg.icao_address), _text(msg.callsign), received_s, float(msg.lat), float(msg.lon),
                   _flag(flags, ADSB_FLAG_VALID_COORDS), float(msg.altitude), _flag(flags, ADSB_FLAG_VALID_ALTITUDE),
                   float(msg.heading), _flag(flags, ADSB_FLAG_VALID_HEADING), float(msg.hor_velocity),
                   _flag(flags, ADSB_FLAG_VALID_VELOCITY), float(msg.ver_velocity),
                   _flag(flags, ADSB_FLAG_VERTICAL_VELOCITY_VALID), _seconds(msg.tslc))


def from_mavros_adsb_vehicle(msg, received_s: float) -> Traffic:
    """MAVROS `mavros_msgs/ADSBVehicle`: heading in **degrees**, 0..360 from north; altitude m
    AMSL; velocities m/s; tslc a Duration; MAVLink flags."""
    flags = int(msg.flags)
    return Traffic(int(msg.icao_address), _text(msg.callsign), received_s, float(msg.latitude),
                   float(msg.longitude), _flag(flags, ADSB_FLAG_VALID_COORDS), float(msg.altitude),
                   _flag(flags, ADSB_FLAG_VALID_ALTITUDE), math.radians(float(msg.heading)),
                   _flag(flags, ADSB_FLAG_VALID_HEADING), float(msg.hor_velocity), _flag(flags, ADSB_FLAG_VALID_VELOCITY),
                   float(msg.ver_velocity), _flag(flags, ADSB_FLAG_VERTICAL_VELOCITY_VALID), _seconds(msg.tslc))


# ---------------------------------------------------------------- the ownship
def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad, counter-clockwise about up) of an orientation quaternion."""
    return float(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def rotate_by_quaternion(v, q) -> np.ndarray:
    """v (3,) rotated by the unit quaternion q = (x, y, z, w): child frame to parent frame."""
    x, y, z, w = q
    u = np.array([x, y, z], dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def ownship_from_odometry(t_s: float, position, orientation, twist_linear, aircraft_id: str = "ownship") -> LocalState:
    """nav_msgs/Odometry (REP 105): the pose in the odometry frame (ENU), the twist in the
    child frame (base_link). The velocity is rotated into the odometry frame; heading is the
    course over ground, or the yaw when the aircraft hovers."""
    values = [*position, *orientation, *twist_linear]
    if not all(math.isfinite(float(v)) for v in values):
        raise ValueError("non-finite odometry field")
    norm = math.sqrt(sum(float(c) ** 2 for c in orientation))
    if not 0.9 < norm < 1.1:
        raise ValueError(f"orientation is not a unit quaternion (norm {norm:.3g})")
    q = [float(c) / norm for c in orientation]
    v = rotate_by_quaternion(twist_linear, q)
    speed = float(math.hypot(v[0], v[1]))
    heading = math.atan2(v[1], v[0]) if speed >= MIN_SPEED_FOR_COURSE_MPS else yaw_of_quaternion(*q)
    return LocalState(aircraft_id, t_s, float(position[0]), float(position[1]), float(position[2]),
                      float(wrap_angle(heading)), speed, float(v[2]), False)


def ownship_from_fix(t_s: float, latitude_deg: float, longitude_deg: float, altitude_m: float,
                     velocity_enu, ref: GeodeticReference, aircraft_id: str = "ownship") -> LocalState:
    """sensor_msgs/NavSatFix and an ENU velocity (geometry_msgs/TwistStamped linear: x east,
    y north, z up, as MAVROS' global_position/raw/gps_vel)."""
    check_geodetic(latitude_deg, longitude_deg, altitude_m, "ownship fix")
    ve, vn, vu = (float(c) for c in velocity_enu)
    if not all(math.isfinite(c) for c in (ve, vn, vu)):
        raise ValueError("non-finite ownship velocity")
    e, n, u = geodetic_to_enu(latitude_deg, longitude_deg, altitude_m, ref)
    return LocalState(aircraft_id, t_s, e, n, u, float(math.atan2(vn, ve)), float(math.hypot(ve, vn)), vu, False)
