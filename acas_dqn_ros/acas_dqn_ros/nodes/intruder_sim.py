"""intruder_sim: the scenario's intruders in straight flight with the paper's speed noise,
published together, one AircraftStateArray on intruders/state_array per tick (all intruders
of a moment in one message, so no consumer ever sees a partial set), at publish_rate_hz,
period by period as every aircraft node does (aircraft_runner)."""
from __future__ import annotations

from acas_msgs_py.msg import AircraftState, AircraftStateArray

from .. import topics
from ..common import fill_state_msg, run_node, s_to_stamp
from ..core.world import StraightFlyer, noise_stream
from ..qos import STATE_QOS
from .aircraft_runner import AircraftRunner


class IntruderSim(AircraftRunner):
    noise_name = "speed-noise"

    def __init__(self):
        self.intruders: list[tuple[str, StraightFlyer]] = []
        super().__init__("intruder_sim")
        self.get_logger().info(f"scenario {self.scenario.name}: {len(self.scenario.intruders)} intruder(s)")

    def create_streams(self) -> None:
        self.pub = self.create_publisher(AircraftStateArray, topics.INTRUDER_ARRAY, STATE_QOS)

    def start_aircraft(self, t_s: float) -> None:
        self.intruders = [(spec.aircraft_id, StraightFlyer(self.model, spec.kinematics(t_s),
                                                           noise_stream(self.seed, i + 1)))
                          for i, spec in enumerate(self.scenario.intruders)]

    def end_period(self) -> None:
        for _, flyer in self.intruders:
            flyer.end_period()

    def publish_at(self, t_s: float) -> None:
        arr = AircraftStateArray()
        s_to_stamp(t_s, arr.header.stamp)
        arr.header.frame_id = self.frame_id
        arr.states = [fill_state_msg(AircraftState(), flyer.state.at(t_s), aircraft_id, self.frame_id)
                      for aircraft_id, flyer in self.intruders]
        self.pub.publish(arr)


def main(args=None) -> int:
    return run_node(IntruderSim, args)


if __name__ == "__main__":
    raise SystemExit(main())
