#!/bin/bash
# The ROS tests RUNS times in a row (default 10) on one clean clone of HEAD, with the README's
# test command (two workers): ./run_tests.sh tests/ros. The clone is set up once; its untracked
# score tables are copied from this checkout's (made by the same acas-solve-table, and each
# 3-14 min to re-solve) so the runs, not the solves, fill the time.
# usage: docs/results/ros_runs/run_one_clone.sh  (REPO, ROS2_CLI, RUNS_DIR, RUNS to override)
set -u
REPO=${REPO:-$(git -C "$(dirname "$0")" rev-parse --show-toplevel)}; ROS2_CLI=${ROS2_CLI:-$REPO/../shared/ros2-cli}
DIR=${RUNS_DIR:-/work/ros_runs}; RUNS=${RUNS:-10}
rm -rf "$DIR" && mkdir -p "$DIR" && cd "$DIR" || exit 1
git clone -q "$REPO" clone && cd clone || exit 1
cp "$REPO"/acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent{,_slow,_fast}.npz acas_dqn_ros/acas_dqn_ros/weights/
echo "clone of $(git log --oneline -1 | cut -c1-60), setup $(date +%H:%M)" > ../summary.txt
./setup.sh --install-only --ros2-cli "$ROS2_CLI" > ../setup.log 2>&1 || { echo "setup failed" >> ../summary.txt; exit 1; }
for i in $(seq 1 "$RUNS"); do
  start=$(date +%s)
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ACAS_TEST_DOMAIN_ID=$((40 + 3 * i)) ACAS_REQUIRE_ROS2_CLI=1 \
    timeout 1800 ./run_tests.sh tests/ros -q -p no:cacheprovider > ../run$i.log 2>&1
  rc=$?
  echo "run $i rc=$rc $(tail -1 ../run$i.log) $(( $(date +%s) - start )) s, participant segments in /dev/shm: $(ls /dev/shm | grep fastrtps | grep -vc port) $(date +%H:%M)" >> ../summary.txt
done
echo done >> ../summary.txt
