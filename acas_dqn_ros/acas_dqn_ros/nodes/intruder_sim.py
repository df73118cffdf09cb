"""intruder_sim: the scenario's intruders in straight flight with the paper's speed noise,
published together, one AircraftStateArray on intruders/state_array per tick (all intruders
of a moment in one message, so no consumer ever sees a partial set), at publish_rate_hz."""
from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from acas_msgs_py.msg import AircraftState, AircraftStateArray

from ..common import (TOPIC_INTRUDER_ARRAY, StartupError, fill_state_msg, now_s, reject_runtime_changes, run_node,
                      s_to_stamp)
from ..core.world import StraightFlyer, noise_stream, period_start_at
from ..qos import STATE_QOS
from ._model_params import declare_flight


class IntruderSim(Node):
    def __init__(self):
        super().__init__("intruder_sim")
        try:
            self.model, scenario, self.seed = declare_flight(self, "speed-noise")
        except (ValueError, FileNotFoundError) as exc:
            raise StartupError(f"intruder_sim: {exc}") from exc
        reject_runtime_changes(self)
        self.specs = scenario.intruders
        self.intruders = []
        if self.start_s > 0.0:
            self._start(self.start_s)
        self.pub = self.create_publisher(AircraftStateArray, TOPIC_INTRUDER_ARRAY, STATE_QOS)
        self.create_timer(1.0 / self.rate_hz, self._on_timer)
        # while the sim clock holds at the start, repeat the initial states (see ownship_dynamics)
        self.create_timer(0.2, self._repeat_initial_states, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"scenario {scenario.name}: {len(self.specs)} intruder(s)")

    def _start(self, t_s: float) -> None:
        self.start_s = self.period_start_s = t_s
        self.intruders = [(spec.aircraft_id, StraightFlyer(self.model, spec.kinematics(t_s),
                                                           noise_stream(self.seed, i + 1)))
                          for i, spec in enumerate(self.specs)]

    def _publish(self, t_s: float) -> None:
        """Every intruder at t_s (their states extrapolated inside the current period)."""
        arr = AircraftStateArray()
        s_to_stamp(t_s, arr.header.stamp)
        arr.header.frame_id = self.frame_id
        arr.states = [fill_state_msg(AircraftState(), flyer.state.at(t_s), aircraft_id, self.frame_id)
                      for aircraft_id, flyer in self.intruders]
        self.pub.publish(arr)

    def _repeat_initial_states(self) -> None:
        if self.intruders and abs(now_s(self) - self.start_s) < 1e-9:
            self._publish(self.start_s)

    def _on_timer(self) -> None:
        now = now_s(self)
        if not self.intruders and now > 0.0:
            dt = self.model.config.dt_s
            self._start(period_start_at(now, dt))
        if not self.intruders or now < self.start_s:
            return
        dt = self.model.config.dt_s
        while now >= self.period_start_s + dt - 1e-9:
            for _, flyer in self.intruders:
                flyer.end_period()
            self.period_start_s += dt
            # the states at the boundary complete the advisory node's cycle at once
            self._publish(self.period_start_s)
        self._publish(now)


def main(args=None) -> int:
    return run_node(IntruderSim, args)


if __name__ == "__main__":
    raise SystemExit(main())
