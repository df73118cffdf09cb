#!/usr/bin/env bash
# The test suite: core, trainer (with a short real training run) and the ROS graph over
# DDS on loopback. Sets up .venv/ first when it is missing.
set -euo pipefail
cd "$(dirname "$0")"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ACAS_TEST_DOMAIN_ID:-77}"
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import acas_msgs_py, acas_dqn_ros, acas_trainer, xdist" 2>/dev/null; then
  ./setup.sh --install-only
fi
export PATH="$PWD/.venv/bin:$PATH"  # as an activated venv: ros2-run executables use /usr/bin/env python3
# Two workers (pytest-xdist; ACAS_TEST_WORKERS=0 runs in one process), each in a ROS domain of
# its own; a file's tests stay on one worker, except the files of independent long tests
# (tests/conftest.py: SPREAD_FILES and its scheduler).
exec .venv/bin/python -m pytest -n "${ACAS_TEST_WORKERS:-2}" --dist loadscope "$@"
