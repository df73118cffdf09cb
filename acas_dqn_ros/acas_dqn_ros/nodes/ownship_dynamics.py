"""ownship_dynamics: the ownship following the advisories with the paper's pilot model.

Each advisory period the true bank is drawn around the advised bank (around 0 under COC or
without a valid advisory); the aircraft flies straight through the period and turns at
its end, exactly as the trainer's model (core.world). It publishes its state at
publish_rate_hz on the ROS clock (sim time under acas-sim).
"""
from __future__ import annotations

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from acas_msgs_py.msg import Advisory, AircraftState

from ..common import (
    TOPIC_ADVISORY,
    TOPIC_OWNSHIP_STATE,
    StartupError,
    declare,
    fill_state_msg,
    now_s,
    reject_runtime_changes,
    run_node,
    stamp_to_s,
)
from ..core.actions import COC, NUM_ACTIONS
from ..core.world import OwnshipPilot, noise_stream, period_start_at
from ..qos import ADVISORY_SUB_QOS, STATE_QOS
from ._model_params import declare_flight


class OwnshipDynamics(Node):
    def __init__(self):
        super().__init__("ownship_dynamics")
        try:
            self.model, scenario, seed = declare_flight(self, "pilot-model noise")
            self.follow = declare(self, "follow_advisories", True, "false: fly unequipped (COC throughout)",
                                  read_only=True)
        except (ValueError, FileNotFoundError) as exc:
            raise StartupError(f"ownship_dynamics: {exc}") from exc
        reject_runtime_changes(self)
        self.aircraft_id = scenario.ownship.aircraft_id
        self.spec = scenario.ownship
        self.rng = noise_stream(seed, 0)
        self.code = COC
        self.pilot = None
        if self.start_s > 0.0:
            self._start(self.start_s)
        self.pub = self.create_publisher(AircraftState, TOPIC_OWNSHIP_STATE, STATE_QOS)
        self.create_subscription(Advisory, TOPIC_ADVISORY, self._on_advisory, ADVISORY_SUB_QOS)
        self.create_timer(1.0 / self.rate_hz, self._on_timer)
        # While the sim clock holds at the start, repeat the initial state on the wall clock,
        # so a subscriber that matches late still has the state that opens the first cycle.
        self.create_timer(0.2, self._repeat_initial_state, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _start(self, t_s: float) -> None:
        self.start_s = t_s
        self.pilot = OwnshipPilot(self.model, self.spec.kinematics(t_s), self.rng)
        self.period_start_s = t_s
        self.pilot.begin_period(self.code)

    def _advance_to(self, t_s: float, publish: bool = True) -> None:
        dt = self.model.config.dt_s
        while t_s >= self.period_start_s + dt - 1e-9:
            self.pilot.end_period()
            self.period_start_s += dt
            self.pilot.begin_period(self.code)
            if publish:  # the state at the boundary completes the advisory node's cycle at once
                self._publish(self.pilot.state)

    def _repeat_initial_state(self) -> None:
        if self.pilot is not None and abs(now_s(self) - self.start_s) < 1e-9:
            self._publish(self.pilot.state)

    def _publish(self, kin) -> None:
        self.pub.publish(fill_state_msg(AircraftState(), kin, self.aircraft_id, self.frame_id,
                                        self.pilot.true_bank_deg))

    def _on_advisory(self, msg: Advisory) -> None:
        try:
            code = int(msg.code) if (msg.valid and self.follow and 0 <= msg.code < NUM_ACTIONS) else COC
            t = stamp_to_s(msg.header.stamp)
            if self.pilot is None or not np.isfinite(t) or t < self.start_s:
                return
            self._advance_to(t)
            self.code = code
            if self.period_start_s - 1e-6 <= t < self.period_start_s + self.model.config.dt_s:
                self.pilot.set_advisory(code)
        except Exception as exc:  # never die on a message
            self.get_logger().warn(f"ignored advisory: {exc!r}")

    def _on_timer(self) -> None:
        now = now_s(self)
        if self.pilot is None and now > 0.0:
            dt = self.model.config.dt_s
            self._start(period_start_at(now, dt))
        if self.pilot is None or now < self.start_s:
            return
        self._advance_to(now)
        self._publish(self.pilot.state.at(now))


def main(args=None) -> int:
    return run_node(OwnshipDynamics, args)


if __name__ == "__main__":
    raise SystemExit(main())
