"""sim_clock: publishes /clock at a multiple of real time, so a three-minute encounter
takes seconds. Every other node of the graph runs with use_sim_time."""
from __future__ import annotations

import time

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from ..common import StartupError, declare, reject_runtime_changes, run_node, s_to_stamp
from ..qos import CLOCK_QOS


class SimClock(Node):
    def __init__(self):
        super().__init__("sim_clock")
        try:
            self.scale = declare(self, "time_scale", 20.0, "simulated seconds per real second", read_only=True,
                                 min_value=0.01, max_value=1000.0)
            self.step_s = declare(self, "step_s", 0.05, "simulated seconds per /clock message", read_only=True,
                                  min_value=0.001, max_value=1.0)
            self.t_s = declare(self, "start_s", 10.0, "simulated time of the first /clock message, s",
                               read_only=True, min_value=0.0, max_value=1.0e10)
            self.end_s = declare(self, "end_s", 0.0, "stop advancing at this simulated time (0: never), s",
                                 read_only=True, min_value=0.0, max_value=1.0e10)
            self.hold_s = declare(self, "hold_real_s", 1.0,
                                  "real seconds at start_s before the clock advances (lets subscribers connect)",
                                  read_only=True, min_value=0.0, max_value=60.0)
        except ValueError as exc:
            raise StartupError(f"sim_clock: {exc}") from exc
        reject_runtime_changes(self)
        self.pub = self.create_publisher(Clock, "/clock", CLOCK_QOS)
        self.t0_real = time.monotonic() + self.hold_s
        self.start_s = self.t_s
        self.create_timer(self.step_s / self.scale, self._tick)

    def _tick(self) -> None:
        elapsed = max(0.0, time.monotonic() - self.t0_real)
        # time follows the wall clock times the scale, in whole steps, so a slow tick
        # does not stretch simulated time
        t = self.start_s + int(elapsed * self.scale / self.step_s) * self.step_s
        if self.end_s > 0.0:
            t = min(t, self.end_s)
        msg = Clock()
        s_to_stamp(t, msg.clock)
        self.pub.publish(msg)


def main(args=None) -> int:
    return run_node(SimClock, args)


if __name__ == "__main__":
    raise SystemExit(main())
