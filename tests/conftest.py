"""Test-wide settings: DDS stays on loopback, and the suite has a ROS domain of its own."""
import os

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", "77")

from pathlib import Path  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parent.parent
