"""rosbag2 recordings of an encounter without rosbag2's C++: MCAP storage written and read
with the `rosbags` package, messages kept as the CDR bytes DDS delivered, with their full
message definitions (so `ros2 bag info`, Foxglove and rosbags read them).

ROS-side helper (imports rclpy lazily); the recorder node and `acas-replay` use it.
"""
from __future__ import annotations

from pathlib import Path



def typestore():
    """Jazzy's standard types plus this project's messages, read from the installed .msg files."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = _share_dir("acas_msgs_py") / "msg"
    types = {}
    for path in sorted(msg_dir.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"acas_msgs_py/msg/{path.stem}"))
    if not types:
        raise FileNotFoundError(f"no acas_msgs_py message definitions in {msg_dir}")
    store.register(types)
    return store


def _share_dir(package: str) -> Path:
    """<prefix>/share/<package>: from the ament index, or next to the installed Python
    package (a venv without AMENT_PREFIX_PATH, a colcon install space)."""
    import importlib

    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package))
    except (OSError, LookupError, ValueError):
        prefix = Path(importlib.import_module(package).__file__).resolve().parents[4]  # lib/pythonX.Y/site-packages/pkg
        return prefix / "share" / package


def msg_class(type_name: str):
    """The rclpy message class of 'pkg/msg/Name'."""
    import importlib

    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def read_bag(path: str | Path) -> list[tuple[str, str, int, bytes]]:
    """Every message of a bag as (topic, type, log time in ns, CDR bytes), in log-time order."""
    from rosbags.rosbag2 import Reader

    out = []
    with Reader(Path(path)) as reader:
        for connection, timestamp, raw in reader.messages():
            out.append((connection.topic, connection.msgtype, int(timestamp), bytes(raw)))
    out.sort(key=lambda m: m[2])
    return out
