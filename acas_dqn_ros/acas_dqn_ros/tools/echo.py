"""acas-echo: print messages of any topic as YAML (`ros2 topic echo` is not on PyPI).

The type is discovered from the graph (or given with --type), and the subscription takes
the publisher's reliability and durability, so a transient-local advisory is received
even when acas-echo starts after it was published.
"""
from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time

import numpy as np
import yaml


def message_to_dict(msg):
    """A rosidl message as plain Python data (what rosidl_runtime_py would give)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: message_to_dict(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or (hasattr(msg, "__len__") and hasattr(msg, "typecode")):
        return [message_to_dict(v) for v in msg]
    if isinstance(msg, np.ndarray):
        return [message_to_dict(v) for v in msg.tolist()]
    if isinstance(msg, (np.floating, float)):
        value = float(msg)
        return value if math.isfinite(value) else str(value)
    if isinstance(msg, np.integer):
        return int(msg)
    if isinstance(msg, bytes):
        return list(msg)
    return msg


def import_type(type_name: str):
    """'acas_msgs_py/msg/Advisory' -> the message class."""
    parts = type_name.split("/")
    if len(parts) != 3:
        raise ValueError(f"type must look like package/msg/Name, got {type_name!r}")
    module = importlib.import_module(f"{parts[0]}.{parts[1]}")
    return getattr(module, parts[2])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-echo", description=__doc__.split("\n\n")[0])
    parser.add_argument("topic", help="topic name, e.g. advisory or /uav1/advisory")
    parser.add_argument("--type", default=None, help="message type package/msg/Name (default: from the graph)")
    parser.add_argument("--count", "-n", type=int, default=0, help="exit after this many messages (0: never)")
    parser.add_argument("--timeout", type=float, default=0.0, help="exit with status 1 after this many seconds "
                        "without the requested messages (0: wait forever)")
    parser.add_argument("--use-sim-time", action="store_true", help="use /clock for the node's time")
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("acas_echo", parameter_overrides=[
        Parameter("use_sim_time", Parameter.Type.BOOL, args.use_sim_time)])
    topic = node.resolve_topic_name(args.topic)
    deadline = time.monotonic() + args.timeout if args.timeout > 0 else math.inf
    received = 0
    try:
        type_name = args.type
        infos = []
        while time.monotonic() < deadline:
            infos = node.get_publishers_info_by_topic(topic)
            if infos and type_name is None:
                type_name = infos[0].topic_type
            if type_name and (infos or args.type):
                break
            time.sleep(0.05)
        if type_name is None:
            print(f"acas-echo: no publisher on {topic} within {args.timeout} s", file=sys.stderr)
            return 1
        msg_type = import_type(type_name)
        qos = QoSProfile(depth=10)
        if infos:
            pub_qos = infos[0].qos_profile
            qos.reliability = (ReliabilityPolicy.RELIABLE if pub_qos.reliability == ReliabilityPolicy.RELIABLE
                               else ReliabilityPolicy.BEST_EFFORT)
            qos.durability = (DurabilityPolicy.TRANSIENT_LOCAL
                              if pub_qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else DurabilityPolicy.VOLATILE)

        def on_msg(msg):
            nonlocal received
            received += 1
            sys.stdout.write(yaml.safe_dump(message_to_dict(msg), sort_keys=False, default_flow_style=None))
            sys.stdout.write("---\n")
            sys.stdout.flush()

        node.create_subscription(msg_type, topic, on_msg, qos)
        while (args.count == 0 or received < args.count) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        return 0 if args.count == 0 or received >= args.count else 1
    except KeyboardInterrupt:
        return 0
    except (ValueError, ImportError, AttributeError) as exc:
        print(f"acas-echo: {exc}", file=sys.stderr)
        return 2
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    raise SystemExit(main())
