"""The colcon path, as the README gives it: a workspace whose src/ holds this repository,
`colcon build`, `source install/setup.bash`, then `ros2 pkg prefix`, `ros2 run`, `ros2 launch`
and `ros2 interface show` from the install space, and `colcon test`. Marked ros2cli: needs the
ros2 command line and colcon (`./setup.sh --ros2-cli DIR`)."""
from __future__ import annotations

import filecmp
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import REPO_ROOT

from .conftest import ros_env

pytestmark = [pytest.mark.ros, pytest.mark.ros2cli]
VENV = Path(sys.prefix)
EXECUTABLES = ("advisory_node", "intruder_sim", "ownship_dynamics", "encounter_monitor", "sim_clock", "traffic_adapter")
MESSAGES = ("Advisory", "AircraftState", "AircraftStateArray", "EncounterStatus", "IntruderSeparation", "TrafficReport",
            "TrafficReportArray")


def shell_env() -> dict:
    """The README's shell: the venv activated, its prefix for ament and CMake."""
    env = ros_env()
    env.update(VIRTUAL_ENV=str(VENV), AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV))
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env['PATH']}"
    for var in ("PYTHONPATH", "COLCON_PREFIX_PATH"):
        env.pop(var, None)
    return env


def sourced(ws: Path, command: str, timeout: float = 300, **popen) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", f"source install/setup.bash && {command}"], cwd=ws, env=shell_env(),
                          capture_output=True, text=True, timeout=timeout, **popen)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    if shutil.which("colcon", path=str(VENV / "bin")) is None:
        pytest.skip("needs colcon: ./setup.sh --install-only --ros2-cli ../shared/ros2-cli installs it")
    ws = tmp_path_factory.mktemp("colcon_ws")
    (ws / "src").mkdir()
    (ws / "src" / "acas-dqn").symlink_to(REPO_ROOT, target_is_directory=True)
    built = subprocess.run([str(VENV / "bin" / "colcon"), "build", "--event-handlers", "console_direct-"], cwd=ws,
                           env=shell_env(), capture_output=True, text=True, timeout=600)
    assert built.returncode == 0, built.stdout[-4000:] + built.stderr[-4000:]
    assert "2 packages finished" in built.stdout, built.stdout[-2000:]
    return ws


def test_the_trainer_stays_out_of_the_workspace(workspace):
    listed = subprocess.run([str(VENV / "bin" / "colcon"), "list", "--names-only"], cwd=workspace, env=shell_env(),
                            capture_output=True, text=True, timeout=60)
    assert sorted(listed.stdout.split()) == ["acas_dqn_ros", "acas_msgs_py"], listed.stdout + listed.stderr
    assert (REPO_ROOT / "trainer" / "COLCON_IGNORE").is_file()


def test_pkg_prefix_and_imports_point_into_the_install_space(workspace):
    for pkg in ("acas_dqn_ros", "acas_msgs_py"):
        out = sourced(workspace, f"ros2 pkg prefix {pkg}")
        assert out.returncode == 0 and out.stdout.strip() == str(workspace / "install" / pkg), out.stdout + out.stderr
    where = sourced(workspace, "python -c 'import acas_dqn_ros, acas_msgs_py; "
                               "print(acas_dqn_ros.__file__); print(acas_msgs_py.__file__)'")
    assert all(line.startswith(str(workspace / "install")) for line in where.stdout.split()), where.stdout


def test_interface_show_of_every_message_from_the_install(workspace):
    for name in MESSAGES:
        out = sourced(workspace, f"ros2 interface show acas_msgs_py/msg/{name}")
        assert out.returncode == 0 and out.stdout.strip(), out.stderr
    assert "string mode_name" in sourced(workspace, "ros2 interface show acas_msgs_py/msg/Advisory").stdout


def test_installed_files_are_the_repositorys(workspace):
    share = workspace / "install" / "acas_dqn_ros" / "share" / "acas_dqn_ros"
    pairs = [(share / "launch" / "encounter.launch.py", REPO_ROOT / "acas_dqn_ros" / "launch" / "encounter.launch.py"),
             (share / "config" / "params.yaml", REPO_ROOT / "config" / "params.yaml"),
             (share / "package.xml", REPO_ROOT / "acas_dqn_ros" / "package.xml")]
    pairs += [(share / "config" / "scenarios" / p.name, p) for p in (REPO_ROOT / "config" / "scenarios").glob("*.yaml")]
    site = next((workspace / "install" / "acas_dqn_ros" / "lib").glob("python3*/site-packages/acas_dqn_ros"))
    weights = REPO_ROOT / "acas_dqn_ros" / "acas_dqn_ros" / "weights"
    pairs += [(site / "weights" / p.name, p) for p in weights.iterdir() if p.suffix in (".pt", ".npz", ".onnx", ".nnet")]
    assert len(pairs) > 20
    for installed, source in pairs:
        assert installed.is_file() and filecmp.cmp(installed, source, shallow=False), installed


@pytest.mark.parametrize("exe", EXECUTABLES)
def test_each_executable_runs_from_the_install_and_stops_on_sigint(workspace, exe, tmp_path, test_node):
    ns = f"/colcon_{exe}_{os.getpid()}"
    extra = {"intruder_sim": " -p encounter_start_s:=0.0", "ownship_dynamics": " -p encounter_start_s:=0.0",
             "traffic_adapter": " -p reference.latitude_deg:=47.4 -p reference.longitude_deg:=8.5"}.get(exe, "")
    log = tmp_path / f"{exe}.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen(["bash", "-c", "source install/setup.bash && exec ros2 run acas_dqn_ros "
                                 f"{exe} --ros-args -r __ns:={ns} -p use_sim_time:=false{extra}"],
                                cwd=workspace, env=shell_env(), stdout=fh, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        assert test_node.spin_until(lambda: any(n == exe and s == ns for n, s in
                                                test_node.get_node_names_and_namespaces()), 40.0), log.read_text()
        os.killpg(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=20) == 0, log.read_text()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_launch_from_the_install_completes_an_encounter(workspace, tmp_path):
    summary = tmp_path / "summary.json"
    out = sourced(workspace, "ros2 launch acas_dqn_ros encounter.launch.py scenario:=head_on time_scale:=20 "
                             f"summary_path:={shlex.quote(str(summary))}", timeout=240)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    result = json.loads(summary.read_text())
    assert result["complete"] and result["invalid_advisories"] == 0 and result["alert_onsets"] >= 1


def test_colcon_test_runs_the_package_tests(workspace):
    start = time.monotonic()
    tested = sourced(workspace, "colcon test --event-handlers console_direct- && colcon test-result --all --verbose",
                     timeout=300)
    assert tested.returncode == 0, tested.stdout[-4000:] + tested.stderr[-2000:]
    assert "0 errors, 0 failures" in tested.stdout and "test_interface_constants" in tested.stdout, tested.stdout[-2000:]
    assert "build/acas_dqn_ros/pytest.xml: 1 test" in tested.stdout
    assert time.monotonic() - start < 300
