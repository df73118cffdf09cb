"""intruder_sim: the scenario's intruders with the paper's speed noise, in straight flight or
banking as the scenario's intruder_model says (random turns, manoeuvres),
published together, one AircraftStateArray on intruders/state_array per tick (all intruders
of a moment in one message, so no consumer ever sees a partial set), at publish_rate_hz,
period by period as every aircraft node does (aircraft_runner). With output
traffic_reports it publishes what an ADS-B receiver would instead: one TrafficReportArray
in WGS84 around a stated geodetic reference (for the traffic_adapter)."""
from __future__ import annotations

from acas_msgs_py.msg import AircraftState, AircraftStateArray, TrafficReport, TrafficReportArray

from .. import topics
from ..common import declare, fill_state_msg, run_node, s_to_stamp
from ..core.traffic import SIM_REFERENCE, GeodeticReference, enu_to_geodetic, heading_to_track_rad
from ..core.world import StraightFlyer, noise_stream

OUTPUTS = ("states", "traffic_reports")
ICAO_BASE = 0xAC0000
"""Simulated intruder i gets the ICAO address ICAO_BASE + i (1-based)."""
from ..qos import STATE_QOS
from .aircraft_runner import AircraftRunner


class IntruderSim(AircraftRunner):
    noise_name = "speed-noise"

    def __init__(self):
        self.intruders: list[tuple[str, StraightFlyer]] = []
        super().__init__("intruder_sim")
        self.get_logger().info(f"scenario {self.scenario.name}: {len(self.scenario.intruders)} intruder(s)")

    def declare_own_parameters(self) -> None:
        self.output = declare(self, "output", "states", "states (AircraftStateArray, local ENU) or traffic_reports "
                              "(TrafficReportArray, WGS84, as an ADS-B receiver)", read_only=True, choices=OUTPUTS)
        self.reference = GeodeticReference(
            declare(self, "reference.latitude_deg", SIM_REFERENCE[0], "WGS84 latitude of the local frame's origin "
                    "(traffic_reports)", read_only=True),
            declare(self, "reference.longitude_deg", SIM_REFERENCE[1], "WGS84 longitude of the origin", read_only=True),
            declare(self, "reference.altitude_m", SIM_REFERENCE[2], "altitude of the origin, m", read_only=True))

    def create_streams(self) -> None:
        if self.output == "traffic_reports":
            self.pub = self.create_publisher(TrafficReportArray, topics.TRAFFIC_REPORT_ARRAY, STATE_QOS)
        else:
            self.pub = self.create_publisher(AircraftStateArray, topics.INTRUDER_ARRAY, STATE_QOS)

    def start_aircraft(self, t_s: float) -> None:
        self.intruders = [(spec.aircraft_id, StraightFlyer(self.model, spec.kinematics(t_s),
                                                           noise_stream(self.seed, i + 1), self.scenario.intruder_model,
                                                           spec.vertical_plan()))
                          for i, spec in enumerate(self.scenario.intruders)]

    def end_period(self) -> None:
        for _, flyer in self.intruders:
            flyer.end_period()

    def publish_at(self, t_s: float) -> None:
        if self.output == "traffic_reports":
            self.pub.publish(self._reports_at(t_s))
            return
        arr = AircraftStateArray()
        s_to_stamp(t_s, arr.header.stamp)
        arr.header.frame_id = self.frame_id
        arr.states = [fill_state_msg(AircraftState(), flyer.state.at(t_s), aircraft_id, self.frame_id,
                                     flyer.true_bank_deg) for aircraft_id, flyer in self.intruders]
        self.pub.publish(arr)


    def _reports_at(self, t_s: float) -> TrafficReportArray:
        arr = TrafficReportArray()
        s_to_stamp(t_s, arr.header.stamp)
        for i, (aircraft_id, flyer) in enumerate(self.intruders):
            k = flyer.state.at(t_s)
            r = TrafficReport()
            r.header.stamp = arr.header.stamp
            r.icao_address, r.callsign = ICAO_BASE + i + 1, aircraft_id[:8]
            r.latitude_deg, r.longitude_deg, r.altitude_m = enu_to_geodetic(k.x_m, k.y_m, k.z_m, self.reference)
            r.altitude_type = TrafficReport.ALTITUDE_GEOMETRIC
            r.track_rad, r.horizontal_speed_mps, r.vertical_speed_mps = heading_to_track_rad(k.heading_rad), k.speed_mps, k.vz_mps
            r.position_valid = r.track_valid = True
            r.altitude_valid = bool(k.altitude_known)
            r.horizontal_velocity_valid = r.vertical_velocity_valid = True
            r.time_since_last_contact_s = 0.0
            arr.reports.append(r)
        return arr


def main(args=None) -> int:
    return run_node(IntruderSim, args)


if __name__ == "__main__":
    raise SystemExit(main())
