"""Test-wide settings: DDS stays on loopback, and the suite has a ROS domain of its own."""
import os

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", "77")
# Parallel workers (pytest-xdist, ./run_tests.sh) each get a domain of their own, next to the
# suite's: one worker's graphs never see another's (gw0 -> domain + 1, gw1 -> domain + 2, ...).
if os.environ.get("PYTEST_XDIST_WORKER", "").startswith("gw"):
    _base = int(os.environ.get("ACAS_TEST_BASE_DOMAIN_ID", os.environ["ROS_DOMAIN_ID"]))
    os.environ["ACAS_TEST_BASE_DOMAIN_ID"] = str(_base)
    os.environ["ROS_DOMAIN_ID"] = str(_base + 1 + int(os.environ["PYTEST_XDIST_WORKER"][2:]))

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


SPREAD_FILES = {"test_encounters.py", "test_ros2_cli.py", "test_sweep.py"}
"""Files of independent long tests (each its own graph or study, no module fixtures): parallel
workers share their tests out one by one. Every other file goes to one worker as a whole, so
its module fixtures (a colcon workspace, a running graph) are made once."""


def pytest_xdist_make_scheduler(config, log):
    """Parallel runs (./run_tests.sh): a file to one worker, a SPREAD_FILES test to any. (Not
    xdist's loadgroup: with pytest 9 its group marks no longer reach the scheduler.)"""
    from xdist.scheduler import LoadScopeScheduling

    class FileOrTestScheduling(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            path = nodeid.split("::", 1)[0]
            return nodeid if path.rsplit("/", 1)[-1] in SPREAD_FILES else path

    return FileOrTestScheduling(config, log)
