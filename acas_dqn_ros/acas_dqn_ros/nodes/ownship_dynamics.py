"""ownship_dynamics: the ownship following the advisories with the paper's pilot model.

Each advisory period the true bank is drawn around the advised bank (around 0 under COC or
without a valid advisory); the aircraft flies straight through the period and turns at
its end, exactly as the trainer's model (core.world). It publishes its state at
publish_rate_hz on the ROS clock (sim time under acas-sim), period by period as every
aircraft node does (aircraft_runner). With output odometry it publishes what a drone
stack's state estimator would instead: nav_msgs/Odometry (REP 105: pose in the odometry
frame, twist in the child frame) on ownship/odometry (for the traffic_adapter).
"""
from __future__ import annotations

import math

from nav_msgs.msg import Odometry
from std_msgs.msg import Header

from acas_msgs_py.msg import Advisory, AircraftState

from .. import topics
from ..common import declare, fill_state_msg, run_node, s_to_stamp, stamp_to_s
from ..core.actions import COC, NUM_ACTIONS
from ..core.world import OwnshipPilot, noise_stream
from ..qos import ADVISORY_SUB_QOS, APPLIED_QOS, STATE_QOS
from .aircraft_runner import AircraftRunner


class OwnshipDynamics(AircraftRunner):
    noise_name = "pilot-model noise"

    def __init__(self):
        self.code = COC
        self.pilot: OwnshipPilot | None = None
        super().__init__("ownship_dynamics")

    def declare_own_parameters(self) -> None:
        self.follow = declare(self, "follow_advisories", True, "false: fly unequipped (COC throughout)",
                              read_only=True)
        self.output = declare(self, "output", "state", "state (AircraftState) or odometry (nav_msgs/Odometry, as a "
                              "drone stack publishes it)", read_only=True, choices=("state", "odometry"))
        self.child_frame = declare(self, "child_frame_id", "base_link", "child frame of the odometry twist",
                                   read_only=True)
        aircraft_id = declare(self, "aircraft_id", "", "which of the scenario's aircraft this node flies: empty for "
                              "its ownship, or an equipped intruder's id (a scenario with equipped_intruders: each "
                              "aircraft in its own namespace)", read_only=True)
        self.noise_index, self.spec = self.scenario.aircraft(aircraft_id)
        if self.noise_index > 0 and not self.scenario.equipped_intruders:
            raise ValueError(f"aircraft_id {aircraft_id!r} is an intruder of scenario {self.scenario.name}, which does "
                             "not equip its intruders (intruder_sim flies it)")

    def create_streams(self) -> None:
        if self.output == "odometry":
            self.pub = self.create_publisher(Odometry, topics.OWNSHIP_ODOMETRY, STATE_QOS)
        else:
            self.pub = self.create_publisher(AircraftState, topics.OWNSHIP_STATE, STATE_QOS)
        self.create_subscription(Advisory, topics.ADVISORY, self._on_advisory, ADVISORY_SUB_QOS)
        self.pub_applied = self.create_publisher(Header, topics.ADVISORY_APPLIED, APPLIED_QOS)

    def start_aircraft(self, t_s: float) -> None:
        self.pilot = OwnshipPilot(self.model, self.spec.kinematics(t_s), noise_stream(self.seed, self.noise_index),
                                  self.spec.vertical_plan())
        self.pilot.begin_period(self.code)

    def end_period(self) -> None:
        self.pilot.end_period()
        self.pilot.begin_period(self.code)

    def publish_at(self, t_s: float) -> None:
        kin = self.pilot.state.at(t_s)
        if self.output == "odometry":
            self.pub.publish(self._odometry(kin))
            return
        self.pub.publish(fill_state_msg(AircraftState(), kin, self.spec.aircraft_id, self.frame_id,
                                        self.pilot.true_bank_deg))

    def _odometry(self, kin) -> Odometry:
        """No wind in the model: the aircraft points along its track, so the child-frame twist
        is forward speed only."""
        msg = Odometry()
        s_to_stamp(kin.t_s, msg.header.stamp)
        msg.header.frame_id, msg.child_frame_id = self.frame_id, self.child_frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = float(kin.x_m), float(kin.y_m)
        msg.pose.pose.position.z = float(kin.z_m)
        msg.twist.twist.linear.z = float(kin.vz_mps)  # no pitch in the model: body z is up
        msg.pose.pose.orientation.z = math.sin(kin.heading_rad / 2.0)
        msg.pose.pose.orientation.w = math.cos(kin.heading_rad / 2.0)
        msg.twist.twist.linear.x = float(kin.speed_mps)
        return msg

    def _on_advisory(self, msg: Advisory) -> None:
        try:
            code = int(msg.code) if (msg.valid and self.follow and 0 <= msg.code < NUM_ACTIONS) else COC
            t = stamp_to_s(msg.header.stamp)
            if not self.started or not math.isfinite(t) or t < self.start_s:
                return
            self.advance_to(t)
            self.code = code
            if self.periods.index_at(t) == self.periods.index_at(self.period_start_s):
                # late inside its own period: the bank acts only at the period's end
                self.pilot.set_advisory(code)
            self.pub_applied.publish(Header(stamp=msg.header.stamp, frame_id=str(code)))
        except Exception as exc:  # never die on a message
            self.get_logger().warn(f"ignored advisory: {exc!r}")


def main(args=None) -> int:
    return run_node(OwnshipDynamics, args)


if __name__ == "__main__":
    raise SystemExit(main())
