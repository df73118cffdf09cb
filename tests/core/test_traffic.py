"""Drone-stack inputs in the core: geodesy against an independent ECEF computation, the
heading unit trap of PX4 (radians) and MAVROS (degrees), bad reports and their reasons,
the ownship from odometry (twist in the child frame) and from a GNSS fix."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from acas_dqn_ros.core.traffic import (DROP_REASONS, NO_VELOCITY_REASONS, GeodeticReference, Traffic, enu_to_geodetic,
                                       from_mavros_adsb_vehicle, from_px4_transponder_report, geodetic_to_enu,
                                       heading_to_track_rad, ownship_from_fix, ownship_from_odometry,
                                       traffic_to_state, track_to_heading_rad)

WGS84_A = 6378137.0
WGS84_F = 1 / 298.257223563
WGS84_E2 = WGS84_F * (2 - WGS84_F)
REF = GeodeticReference(47.3977, 8.5456, 488.0)  # PX4's default SITL home, Zurich


def ecef_of(lat_deg, lon_deg, h):
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    n = WGS84_A / math.sqrt(1 - WGS84_E2 * math.sin(lat) ** 2)
    return np.array([(n + h) * math.cos(lat) * math.cos(lon), (n + h) * math.cos(lat) * math.sin(lon),
                     (n * (1 - WGS84_E2) + h) * math.sin(lat)])


def geodetic_of_ecef(p):
    """Textbook fixed-point iteration, independent of pymap3d."""
    x, y, z = p
    lon = math.atan2(y, x)
    r = math.hypot(x, y)
    lat = math.atan2(z, r * (1 - WGS84_E2))
    for _ in range(20):
        n = WGS84_A / math.sqrt(1 - WGS84_E2 * math.sin(lat) ** 2)
        h = r / math.cos(lat) - n
        lat = math.atan2(z, r * (1 - WGS84_E2 * n / (n + h)))
    return math.degrees(lat), math.degrees(lon), h


def enu_point(ref, e, n, u):
    """The WGS84 point at ENU (e, n, u) of ref, computed without pymap3d."""
    lat, lon = math.radians(ref.latitude_deg), math.radians(ref.longitude_deg)
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.array([-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)])
    up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    return geodetic_of_ecef(ecef_of(ref.latitude_deg, ref.longitude_deg, ref.altitude_m) + e * east + n * north
                            + u * up)


@pytest.mark.parametrize("ref", [REF, GeodeticReference(-33.9, 151.2, 30.0), GeodeticReference(0.0, -179.99, 0.0)])
def test_a_point_1_km_north_and_100_m_up_lands_at_0_1000_100(ref):
    lat, lon, alt = enu_point(ref, 0.0, 1000.0, 100.0)
    e, n, u = geodetic_to_enu(lat, lon, alt, ref)
    assert abs(e) < 0.01 and abs(n - 1000.0) < 0.01 and abs(u - 100.0) < 0.01, (e, n, u)
    lat2, lon2, alt2 = enu_to_geodetic(e, n, u, ref)
    assert abs(lat2 - lat) < 1e-9 and abs(lon2 - lon) < 1e-9 and abs(alt2 - alt) < 1e-3
    # and the meridian arc: 1 km north is about 0.009 deg of latitude at 47 deg
    if ref is REF:
        assert 0.0089 < lat - ref.latitude_deg < 0.0091 and abs(lon - ref.longitude_deg) < 1e-9


def test_track_and_heading_conventions():
    assert track_to_heading_rad(0.0) == pytest.approx(math.pi / 2)  # north
    assert track_to_heading_rad(math.pi / 2) == pytest.approx(0.0)  # east
    assert track_to_heading_rad(math.pi) == pytest.approx(-math.pi / 2)  # south
    for heading in np.linspace(-3.1, 3.1, 13):
        assert track_to_heading_rad(heading_to_track_rad(heading)) == pytest.approx(heading)


def px4(**kw):
    base = dict(icao_address=0xABC123, callsign=b"TEST1\0\0\0\0", lat=47.40, lon=8.55, altitude=600.0,
                heading=math.pi / 2, hor_velocity=15.0, ver_velocity=1.5, tslc=1, flags=1 | 2 | 4 | 8 | 128,
                altitude_type=1, emitter_type=14, squawk=1200)
    base.update(kw)
    return SimpleNamespace(**base)


def mavros(**kw):
    base = dict(icao_address=0xABC123, callsign="TEST1", latitude=47.40, longitude=8.55, altitude=600.0,
                heading=90.0, hor_velocity=15.0, ver_velocity=1.5, tslc=SimpleNamespace(sec=1, nanosec=0),
                flags=1 | 2 | 4 | 8 | 128, altitude_type=1, emitter_type=14, squawk=1200)
    base.update(kw)
    return SimpleNamespace(**base)


def test_the_heading_unit_trap_px4_radians_mavros_degrees():
    """PX4 gives the heading in radians, MAVROS in degrees: the same aircraft flying east
    comes out heading east (0 rad ENU) from both, with the same position and speeds."""
    a, why_a = traffic_to_state(from_px4_transponder_report(px4(), 100.0), REF)
    b, why_b = traffic_to_state(from_mavros_adsb_vehicle(mavros(), 100.0), REF)
    assert why_a == why_b == ""
    for s in (a, b):
        assert s.heading_rad == pytest.approx(0.0, abs=1e-12) and s.ground_speed_mps == 15.0
        assert s.vertical_speed_mps == 1.5 and not s.altitude_unknown and s.t_s == 99.0  # its data is 1 s old
        assert s.aircraft_id == "icao_abc123"
    assert (a.x_m, a.y_m, a.z_m) == pytest.approx((b.x_m, b.y_m, b.z_m))
    assert from_px4_transponder_report(px4(), 0.0).callsign == "TEST1"
    # read the wrong way round, 90 "radians" would point somewhere else entirely
    wrong, _ = traffic_to_state(from_px4_transponder_report(px4(heading=90.0), 100.0), REF)
    assert abs(wrong.heading_rad) > 0.1


def report(**kw):
    base = dict(icao_address=0x123456, callsign="X", t_s=50.0, latitude_deg=47.40, longitude_deg=8.55,
                position_valid=True, altitude_m=600.0, altitude_valid=True, track_rad=1.0, track_valid=True,
                horizontal_speed_mps=14.0, horizontal_velocity_valid=True, vertical_speed_mps=-2.0,
                vertical_velocity_valid=True, time_since_last_contact_s=0.5)
    base.update(kw)
    return Traffic(**base)


@pytest.mark.parametrize("fields, reason", [
    ({"position_valid": False}, "position invalid"),
    ({"latitude_deg": math.nan}, "position not finite"),
    ({"longitude_deg": math.inf}, "position not finite"),
    ({"latitude_deg": 91.0}, "latitude out of range"),
    ({"longitude_deg": -180.5}, "longitude out of range"),
    ({"time_since_last_contact_s": math.nan}, "no data time"),
    ({"t_s": math.inf}, "no data time"),
    ({"icao_address": 0xFFFFFF}, "own transponder"),
])
def test_bad_reports_give_no_state_and_say_why(fields, reason):
    state, why = traffic_to_state(report(**fields), REF, ownship_icao_address=0xFFFFFF)
    assert state is None and why == reason and why in DROP_REASONS


@pytest.mark.parametrize("fields, reason", [
    ({"horizontal_velocity_valid": False}, "velocity invalid"),
    ({"track_valid": False}, "velocity invalid"),
    ({"track_rad": math.nan}, "velocity not finite"),
    ({"horizontal_speed_mps": -1.0}, "velocity not finite"),
])
def test_a_placed_report_without_velocity_is_forwarded_without_it(fields, reason):
    """The advisory node must know the track is there (it may be close) even when it cannot
    use it: the state keeps the position and says why it has no velocity."""
    state, why = traffic_to_state(report(**fields), REF)
    good, _ = traffic_to_state(report(), REF)
    assert why == reason and why in NO_VELOCITY_REASONS
    assert math.isnan(state.heading_rad) and math.isnan(state.ground_speed_mps)
    assert (state.x_m, state.y_m, state.t_s) == (good.x_m, good.y_m, good.t_s)


def test_the_age_of_a_report_is_not_judged_here():
    """The node's CycleLimits owns the ages: an old report is forwarded with its data time."""
    state, why = traffic_to_state(report(time_since_last_contact_s=9.0), REF)
    assert why == "" and state.t_s == pytest.approx(50.0 - 9.0)


def test_no_reference_no_state_and_a_good_report_is_placed():
    assert traffic_to_state(report(), None) == (None, "no geodetic reference")
    state, why = traffic_to_state(report(), REF)
    e, n, u = geodetic_to_enu(47.40, 8.55, 600.0, REF)
    assert why == "" and (state.x_m, state.y_m, state.z_m) == pytest.approx((e, n, u))
    assert state.t_s == 49.5 and state.heading_rad == pytest.approx(math.pi / 2 - 1.0)


def test_a_report_without_altitude_is_an_unknown_altitude_state():
    state, _ = traffic_to_state(report(altitude_valid=False), REF)
    assert state.altitude_unknown and state.z_m == 0.0 and state.vertical_speed_mps == 0.0
    state, _ = traffic_to_state(report(altitude_m=math.nan), REF)
    assert state.altitude_unknown
    state, _ = traffic_to_state(report(vertical_velocity_valid=False), REF)
    assert not state.altitude_unknown and state.vertical_speed_mps == 0.0


def test_ownship_from_odometry_rotates_the_child_frame_twist():
    yaw = math.pi / 2  # facing north
    q = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    s = ownship_from_odometry(12.0, (10.0, 20.0, 30.0), q, (15.0, 0.0, 2.0))  # forward 15 m/s, climbing 2
    assert s.heading_rad == pytest.approx(math.pi / 2) and s.ground_speed_mps == pytest.approx(15.0)
    assert s.vertical_speed_mps == pytest.approx(2.0) and (s.x_m, s.y_m, s.z_m) == (10.0, 20.0, 30.0)
    crab = ownship_from_odometry(0.0, (0, 0, 0), q, (15.0, 3.0, 0.0))  # wind: course is not yaw
    assert crab.heading_rad == pytest.approx(math.pi / 2 + math.atan2(3.0, 15.0))
    hover = ownship_from_odometry(0.0, (0, 0, 0), q, (0.1, 0.0, 0.0))
    assert hover.heading_rad == pytest.approx(yaw)  # no track: the yaw
    with pytest.raises(ValueError, match="non-finite"):
        ownship_from_odometry(0.0, (math.nan, 0, 0), q, (1, 0, 0))
    with pytest.raises(ValueError, match="unit quaternion"):
        ownship_from_odometry(0.0, (0, 0, 0), (0, 0, 0, 0), (1, 0, 0))


def test_ownship_from_a_fix_and_an_enu_velocity():
    lat, lon, alt = enu_point(REF, 300.0, -400.0, 50.0)
    s = ownship_from_fix(3.0, lat, lon, alt, (0.0, -12.0, 0.5), REF)
    assert (s.x_m, s.y_m, s.z_m) == pytest.approx((300.0, -400.0, 50.0), abs=0.01)
    assert s.heading_rad == pytest.approx(-math.pi / 2) and s.ground_speed_mps == 12.0
    with pytest.raises(ValueError, match="latitude"):
        ownship_from_fix(3.0, 95.0, lon, alt, (1, 0, 0), REF)
    with pytest.raises(ValueError, match="latitude"):
        GeodeticReference(-91.0, 0.0, 0.0)
