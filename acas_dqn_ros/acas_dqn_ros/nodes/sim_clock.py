"""sim_clock: publishes /clock at a multiple of real time, so a three-minute encounter
takes seconds. Every other node of the graph runs with use_sim_time."""
from __future__ import annotations

import time
from functools import partial

from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from acas_msgs_py.msg import Advisory, EncounterStatus

from .. import topics
from ..common import (
    StartupError,
    declare,
    encounter_graph_ready,
    pair_graph_ready,
    reject_runtime_changes,
    run_node,
    s_to_stamp,
    stamp_to_s,
)
from ..core.config import EncounterModelConfig
from ..core.timing import DEFAULT_ENCOUNTER_START_S
from ..qos import ADVISORY_SUB_QOS, APPLIED_QOS, CLOCK_QOS, STATUS_QOS


class SimClock(Node):
    def __init__(self):
        super().__init__("sim_clock")
        try:
            self.scale = declare(self, "time_scale", 20.0, "simulated seconds per real second", read_only=True,
                                 min_value=0.01, max_value=1000.0)
            self.step_s = declare(self, "step_s", 0.05, "simulated seconds per /clock message", read_only=True,
                                  min_value=0.001, max_value=1.0)
            self.t_s = declare(self, "start_s", DEFAULT_ENCOUNTER_START_S, "simulated time of the first /clock message, s",
                               read_only=True, min_value=0.0, max_value=1.0e10)
            self.end_s = declare(self, "end_s", 0.0, "stop advancing at this simulated time (0: never), s",
                                 read_only=True, min_value=0.0, max_value=1.0e10)
            self.hold_s = declare(self, "hold_real_s", 1.0,
                                  "real seconds at start_s before the clock advances (lets subscribers connect)",
                                  read_only=True, min_value=0.0, max_value=60.0)
            self.wait_for_graph = declare(self, "wait_for_graph", False,
                                          "hold at start_s until the encounter's streams are connected (states, "
                                          "and when equipped the advisory of the start's cycle), then hold_real_s",
                                          read_only=True)
            self.equipped = declare(self, "equipped", True, "an advisory node takes part (wait_for_graph, lockstep)",
                                    read_only=True)
            self.lockstep = declare(self, "lockstep", False,
                                    "hold the clock half-way through a period until that period's advisory "
                                    "is out (equipped graphs: deterministic on a loaded machine)", read_only=True)
            self.period_s = declare(self, "advisory_period_s", EncounterModelConfig().dt_s,
                                    "the advisory period (lockstep), s; default: the model's dt",
                                    read_only=True, min_value=0.01, max_value=600.0)
            self.extra_subscribers = declare(self, "extra_subscribers", 0, "further subscribers of every stream "
                                             "to wait for (a bag recorder: 1)", read_only=True,
                                             min_value=0, max_value=100)
            self.namespaces = [n.strip("/") for n in declare(
                self, "aircraft_namespaces", [""], "namespaces of the aircraft when every aircraft is equipped, each "
                "in its own (two_equipped: [uav1, uav2]); empty: one aircraft's graph, in this node's namespace",
                read_only=True) if n.strip("/")]
        except ValueError as exc:
            raise StartupError(f"sim_clock: {exc}") from exc
        reject_runtime_changes(self)
        self.pub = self.create_publisher(Clock, topics.CLOCK, CLOCK_QOS)
        self.t0_real = None if self.wait_for_graph else time.monotonic() + self.hold_s
        self.start_s = self.t_s
        keys = self.namespaces or [""]
        self.first_cycle_done = dict.fromkeys(keys, False)
        self.monitor_heard_advisory = dict.fromkeys(keys, False)
        self.last_advisory_s: dict[str, float | None] = dict.fromkeys(keys, None)
        self.last_applied_s: dict[str, float | None] = dict.fromkeys(keys, None)
        self.listens = (self.wait_for_graph or self.lockstep) and self.equipped
        if self.listens:
            for key in keys:
                prefix = f"/{key}/" if key else ""
                # The advisory node computes the start's cycle while the clock holds, once it
                # has every state stamped at the start: that advisory says the graph carries data.
                self.create_subscription(Advisory, prefix + topics.ADVISORY, partial(self._on_advisory, key),
                                         ADVISORY_SUB_QOS)
                # The graph counts say a reader exists, not that the advisory node's writer has
                # matched it: the monitor's own word that it heard the start's advisory closes
                # that gap (a monitor matched late once missed the first advisories of an encounter).
                self.create_subscription(EncounterStatus, prefix + topics.ENCOUNTER_STATUS,
                                         partial(self._on_status, key), STATUS_QOS)
                # The ownship's word that it flies the advisory: the clock that has an advisory
                # need not be the aircraft that has it (a loaded machine once delivered it to
                # the ownship after its period had ended, and the graph left the core's path).
                self.create_subscription(Header, prefix + topics.ADVISORY_APPLIED, partial(self._on_applied, key),
                                         APPLIED_QOS)
        self.create_timer(self.step_s / self.scale, self._tick)

    def _on_advisory(self, key: str, msg: Advisory) -> None:
        t = stamp_to_s(msg.header.stamp)
        if t >= self.start_s - 1e-6:
            self.first_cycle_done[key] = self.first_cycle_done[key] or msg.valid
            self.last_advisory_s[key] = max(t, self.last_advisory_s[key] or t)

    def _on_applied(self, key: str, msg: Header) -> None:
        t = stamp_to_s(msg.stamp)
        if t >= self.start_s - 1e-6:
            self.last_applied_s[key] = max(t, self.last_applied_s[key] or t)

    def _on_status(self, key: str, msg: EncounterStatus) -> None:
        if stamp_to_s(msg.header.stamp) >= self.start_s - 1e-6 and msg.advisories_received > 0:
            self.monitor_heard_advisory[key] = True

    def graph_ready(self) -> bool:
        """The encounter's streams are connected and, when equipped, the advisory of the
        start's cycle is out and the monitor has heard it (the graph carries data, not only
        endpoints)."""
        if self.namespaces:
            connected = pair_graph_ready(self, self.namespaces, self.equipped, self.extra_subscribers, self.listens)
        else:
            connected = encounter_graph_ready(self, self.equipped, self.extra_subscribers, self.listens)
        return connected and (not self.equipped or (all(self.first_cycle_done.values())
                                                    and all(self.monitor_heard_advisory.values())))

    def _tick(self) -> None:
        if self.t0_real is None:
            if not self.graph_ready():
                msg = Clock()
                s_to_stamp(self.start_s, msg.clock)
                self.pub.publish(msg)
                return
            self.get_logger().info(f"graph connected: starting the clock at {self.start_s:g} s after "
                                   f"{self.hold_s:g} s, {self.scale:g}x real time")
            self.t0_real = time.monotonic() + self.hold_s
        now_real = time.monotonic()
        elapsed = max(0.0, now_real - self.t0_real)
        # time follows the wall clock times the scale, in whole steps, so a slow tick
        # does not stretch simulated time
        t = self.start_s + int(elapsed * self.scale / self.step_s + 1e-9) * self.step_s
        if self.lockstep and self.listens:
            # a period ends only once its advisory is out and its aircraft flies it: a process
            # that stalls (a loaded machine, a high time scale) holds the simulation instead
            # of its advisory arriving after its period was flown. Nothing heard yet holds
            # the clock at the start.
            heard = [*self.last_advisory_s.values(), *self.last_applied_s.values()]
            oldest = self.start_s - 1.5 * self.period_s if None in heard else min(heard)
            cap = oldest + 1.5 * self.period_s
            if t > cap:
                t = self.start_s + int((cap - self.start_s) / self.step_s + 1e-9) * self.step_s
                self.t0_real = now_real - (t - self.start_s) / self.scale  # resume from here, no jump
        if self.end_s > 0.0:
            t = min(t, self.end_s)
        msg = Clock()
        s_to_stamp(t, msg.clock)
        self.pub.publish(msg)


def main(args=None) -> int:
    return run_node(SimClock, args)


if __name__ == "__main__":
    raise SystemExit(main())
