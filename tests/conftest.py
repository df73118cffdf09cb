"""Test-wide settings: DDS stays on loopback, and the suite has a ROS domain of its own."""
import os

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", "77")

from pathlib import Path  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parent.parent


def _ros2_cli_installed() -> bool:
    import importlib.util
    import sys

    return (Path(sys.prefix) / "bin" / "ros2").exists() and importlib.util.find_spec("launch_ros") is not None


def pytest_runtest_setup(item):
    """Tests of the real ros2 client need its wheels: skipped with how to get them, except
    where ACAS_REQUIRE_ROS2_CLI is set (CI), where their absence is a failure."""
    import pytest

    if item.get_closest_marker("ros2cli") and not _ros2_cli_installed():
        how = "install them with ./setup.sh --install-only --ros2-cli ../shared/ros2-cli"
        if os.environ.get("ACAS_REQUIRE_ROS2_CLI"):
            pytest.fail(f"the ros2 command line and launch are not installed, and this run requires them: {how}")
        pytest.skip(f"needs the ros2 command line and launch (upstream wheels): {how}")
