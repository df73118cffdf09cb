#!/bin/bash
# ROS-test runs on fresh clean clones of HEAD, two at a time (own domains), until 10 have run
# usage: docs/results/ros_runs/run.sh  (REPO, ROS2_CLI, RUNS_DIR to override)
REPO=${REPO:-$(git -C "$(dirname "$0")" rev-parse --show-toplevel)}; ROS2_CLI=${ROS2_CLI:-$REPO/../shared/ros2-cli}
mkdir -p "${RUNS_DIR:-/tmp/tenruns}"
cd ${RUNS_DIR:-/tmp/tenruns}
one() {
  i=$1
  rm -rf clone$i
  git clone -q "$REPO" clone$i
  ( cd clone$i && git log --oneline -1 && ./setup.sh --install-only --ros2-cli "$ROS2_CLI" >setup.log 2>&1 ) > run$i.log 2>&1
  ( cd clone$i && ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ACAS_TEST_DOMAIN_ID=$((40+3*i)) ACAS_TEST_WORKERS=0 ACAS_REQUIRE_ROS2_CLI=1 timeout 1800 ./run_tests.sh tests/ros -q -p no:cacheprovider ) >> run$i.log 2>&1
  echo "run $i rc=$? $(head -1 run$i.log | cut -c1-8) $(tail -1 run$i.log) $(date +%H:%M)" >> summary.txt
  mkdir -p keep$i && cp -r clone$i/setup.log keep$i/ 2>/dev/null
  rm -rf clone$i
}
for pair in "1 2" "3 4" "5 6" "7 8" "9 10"; do
  set -- $pair
  one $1 & one $2 & wait
done
echo done >> summary.txt
