"""advisory_node_managed: the advisory node as a lifecycle (managed) node, as ros2/demos'
lifecycle talker: configure loads and checks the policy, activate enables the lifecycle
publisher and the cycles, deactivate publishes an invalid advisory saying so and disables
it, cleanup drops the policy and the streams."""
from __future__ import annotations

from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.timer import Timer

from .. import topics
from ..common import StartupError, run_node
from .advisory_node import AdvisoryAdapter


class ManagedAdvisoryNode(AdvisoryAdapter, LifecycleNode):

    active = False

    def __init__(self, **node_kwargs):
        super().__init__("advisory_node", **node_kwargs)
        self._setup()

    def on_configure(self, state) -> TransitionCallbackReturn:
        try:
            self._configure(self.create_lifecycle_publisher)
        except StartupError as exc:
            self.get_logger().error(f"configure failed: {exc}")
            self._destroy_streams()
            return TransitionCallbackReturn.FAILURE
        return super().on_configure(state)

    def on_activate(self, state) -> TransitionCallbackReturn:
        result = super().on_activate(state)  # the lifecycle publishers publish from here on
        self.active = True
        self.cycle.restart_schedule()  # cycles resume from the next period boundary
        self.get_logger().info("activated: issuing advisories")
        return result

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        self.active = False
        self.publish_final(topics.DEACTIVATED_REASON)
        self.get_logger().info("deactivated: advisories stopped")
        return super().on_deactivate(state)

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self._destroy_streams()
        return super().on_cleanup(state)

    def publish_final(self, reason: str) -> None:
        if self.pub is not None and self.pub.is_activated:
            super().publish_final(reason)

    def _destroy_streams(self) -> None:
        for entity in self._subscriptions_and_timers:
            (self.destroy_timer if isinstance(entity, Timer) else self.destroy_subscription)(entity)
        if self.pub is not None:
            self.destroy_lifecycle_publisher(self.pub)
        if self.diag_pub is not None:
            self.destroy_publisher(self.diag_pub)
        self._subscriptions_and_timers, self.pub, self.diag_pub, self.cycle = [], None, None, None


def main(args=None) -> int:
    """`ros2 lifecycle set <node> configure`, then `activate`."""
    return run_node(ManagedAdvisoryNode, args, on_shutdown=lambda node: node.publish_final(topics.SHUTDOWN_REASON))


if __name__ == "__main__":
    raise SystemExit(main())
