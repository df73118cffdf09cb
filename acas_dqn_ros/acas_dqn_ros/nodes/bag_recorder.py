"""bag_recorder: records the encounter's streams into a rosbag2 bag (MCAP storage, message
definitions included), the way `ros2 bag record` would, without rosbag2's C++."""
from __future__ import annotations

from pathlib import Path

from rclpy.node import Node

from .. import topics
from ..bag import msg_class, typestore
from ..common import StartupError, declare, reject_runtime_changes, run_node
from ..qos import ADVISORY_SUB_QOS, STATE_QOS, STATUS_QOS
from ..topics import RECORDED_TOPICS, TYPE_OF


class BagRecorder(Node):
    def __init__(self):
        super().__init__("bag_recorder")
        try:
            path = declare(self, "path", "", "folder of the bag to write (must not exist yet)", read_only=True)
            if not path:
                raise ValueError("parameter path is empty: give the bag folder to write")
            self.path = Path(path)
            if self.path.exists():
                raise ValueError(f"{self.path} exists already: rosbag2 bags are written into a new folder")
            from rosbags.rosbag2 import StoragePlugin, Writer
        except (ValueError, ImportError) as exc:
            raise StartupError(f"bag_recorder: {exc}") from exc
        reject_runtime_changes(self)
        store = typestore()
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.count = 0
        for topic in RECORDED_TOPICS:
            qos = {topics.ADVISORY: ADVISORY_SUB_QOS, topics.ENCOUNTER_STATUS: STATUS_QOS}.get(topic, STATE_QOS)
            full = self.resolve_topic_name(topic)
            connection = self.writer.add_connection(full, TYPE_OF[topic], typestore=store)
            self.create_subscription(msg_class(TYPE_OF[topic]), topic,
                                     lambda raw, c=connection: self._write(c, raw), qos, raw=True)
        self.get_logger().info(f"recording {', '.join(RECORDED_TOPICS)} to {self.path} (MCAP)")

    def _write(self, connection, raw: bytes) -> None:
        try:
            self.writer.write(connection, self.get_clock().now().nanoseconds, raw)
            self.count += 1
        except Exception as exc:  # a recorder must never take the graph down
            self.get_logger().warn(f"not recorded: {exc!r}")

    def close(self) -> None:
        self.writer.close()
        self.get_logger().info(f"bag {self.path}: {self.count} messages")


def main(args=None) -> int:
    return run_node(BagRecorder, args, on_shutdown=lambda node: node.close())


if __name__ == "__main__":
    raise SystemExit(main())
