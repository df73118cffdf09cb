"""The real ROS 2 client against the install: `ros2 launch`, `ros2 run`, `ros2 topic echo`,
`ros2 param`, `ros2 interface`, as a ROS user types them (upstream wheels, see
../shared/ros2-cli). Marked ros2cli: skipped with a reason where the wheels are not installed,
a failure in CI (ACAS_REQUIRE_ROS2_CLI=1)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from acas_dqn_ros.core.timing import DEFAULT_ENCOUNTER_START_S
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import default_policy_path, load_policy_file
from acas_dqn_ros.core.scenario import fly_scenario, load_scenario

from .conftest import StateFeeder, ros_env

pytestmark = [pytest.mark.ros, pytest.mark.ros2cli]
PREFIX = Path(sys.prefix)
ROS2 = str(PREFIX / "bin" / "ros2")
EXECUTABLES = ("advisory_node", "intruder_sim", "ownship_dynamics", "encounter_monitor", "sim_clock")


def user_env(**extra) -> dict:
    """What a user's shell has: the ament prefix of the install, DDS on loopback, a domain
    of the suite's own, and NO activated venv (PATH without the venv's bin)."""
    env = ros_env(**extra)
    env.pop("VIRTUAL_ENV", None)
    env["PATH"] = os.pathsep.join(p for p in env["PATH"].split(os.pathsep) if p != str(PREFIX / "bin")) or "/usr/bin:/bin"
    env["AMENT_PREFIX_PATH"] = str(PREFIX)
    return env


def ros2(*args, timeout=60, **extra) -> subprocess.CompletedProcess:
    return subprocess.run([ROS2, *args], capture_output=True, text=True, timeout=timeout, env=user_env(**extra))


def launch(tmp_path, *args, timeout=240) -> tuple[subprocess.CompletedProcess, dict | None]:
    summary = tmp_path / f"summary-{time.monotonic_ns()}.json"
    proc = ros2("launch", "acas_dqn_ros", "encounter.launch.py", *args, f"summary_path:={summary}", timeout=timeout)
    return proc, (json.loads(summary.read_text()) if summary.exists() else None)


def core_reference(scenario: str, variant: str = "coherent", policy_type: str = "dqn"):
    from acas_dqn_ros.core.advisor import Advisor

    policy = load_policy_file(default_policy_path(policy_type, variant))
    return fly_scenario(load_scenario(scenario), EncounterModel(policy.model_config), Advisor(policy),
                        start_time_s=DEFAULT_ENCOUNTER_START_S)


def _outcome(summary: dict) -> tuple:
    codes = [a["code"] for a in summary["advisories"]]
    return round(summary["overall_min_separation_m"]), summary["alert_onsets"], codes


@pytest.mark.parametrize("args, scenario, policy_type", [
    (("scenario:=head_on", "time_scale:=20"), "head_on", "dqn"),  # the README's commands, as written there
    (("scenario:=crossing", "policy_type:=table"), "crossing", "table"),
])
def test_readme_launch_commands_complete_and_match_the_core_model(tmp_path, args, scenario, policy_type):
    proc, summary = launch(tmp_path, *args)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert summary is not None and summary["complete"] and summary["invalid_advisories"] == 0, summary
    ref = core_reference(scenario, policy_type=policy_type)
    assert [a["code"] for a in summary["advisories"]][:len(ref.advisories)] == ref.advisories
    assert abs(summary["overall_min_separation_m"] - ref.overall_min_separation_m) < 1.0
    assert "encounter ended" in proc.stdout + proc.stderr


def test_typed_launch_arguments_reach_the_nodes(tmp_path):
    """Integer-looking values of float parameters (the README's time_scale:=20 among them)."""
    bag = tmp_path / "launch_bag"
    proc, summary = launch(tmp_path, "scenario:=crossing", "time_scale:=25", "duration_s:=60",
                           "encounter_start_s:=5", "policy_type:=table", "seed:=3", f"record:={bag}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert summary["invalid_advisories"] == 0
    assert "storage_identifier: mcap" in (bag / "metadata.yaml").read_text()  # the launch's record:=
    assert summary["advisories"][0]["t_s"] == 5.0 and len(summary["advisories"]) >= 12


def test_a_namespace_does_not_change_the_outcome(tmp_path):
    plain, a = launch(tmp_path, "scenario:=head_on", "time_scale:=20", "policy_variant:=paper")
    spaced, b = launch(tmp_path, "scenario:=head_on", "time_scale:=20", "policy_variant:=paper", "namespace:=/uav1")
    assert plain.returncode == 0 and spaced.returncode == 0, spaced.stdout[-3000:] + spaced.stderr[-3000:]
    assert a["invalid_advisories"] == b["invalid_advisories"] == 0
    assert _outcome(a) == _outcome(b)
    ref = core_reference("head_on", "paper")
    assert abs(a["overall_min_separation_m"] - ref.overall_min_separation_m) < 1.0


def test_two_equipped_launch_flies_each_aircraft_in_its_namespace(tmp_path):
    """scenario:=two_equipped: /uav1 and /uav2, each aircraft's monitor writes its summary
    (summary_path with the aircraft's id), and both match the core's equipped pair."""
    summary = tmp_path / "pair.json"
    proc = ros2("launch", "acas_dqn_ros", "encounter.launch.py", "scenario:=two_equipped", f"summary_path:={summary}",
                timeout=240)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    ref = core_reference("two_equipped")
    out = proc.stdout + proc.stderr
    for aircraft_id, codes in (("uav1", ref.advisories), ("uav2", ref.intruder_advisories["uav2"])):
        got = json.loads((tmp_path / f"pair.{aircraft_id}.json").read_text())
        assert got["complete"] and got["invalid_advisories"] == 0, got
        assert [a["code"] for a in got["advisories"]][:len(codes)] == codes
        assert abs(got["overall_min_separation_m"] - ref.overall_min_separation_m) < 1.0
        assert f"/{aircraft_id}/advisory_node" in out or f"{aircraft_id}.advisory_node" in out
    assert "encounter ended" in out


@pytest.mark.parametrize("bad", ["weights_path:=/nonexistent/weights.pt", "policy_type:=neural"])
def test_a_node_that_dies_ends_the_launch_with_a_failure(tmp_path, bad):
    start = time.monotonic()
    proc, summary = launch(tmp_path, "scenario:=head_on", bad, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0, out[-3000:]
    assert "advisory_node exited with status 1" in out and "[FATAL]" in out, out[-3000:]
    assert summary is None or summary["complete"] is False  # never a finished encounter
    assert "encounter ended:" not in out  # the monitor never reports a finished encounter
    assert time.monotonic() - start < 60


def _wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)  # polling a subprocess's output file, not synchronizing with DDS
    raise AssertionError(f"timed out waiting for {what}")


@pytest.mark.parametrize("exe", EXECUTABLES + ("advisory_node --weights",))
def test_ros2_run_each_executable_without_an_activated_venv(exe, tmp_path, test_node):
    exe, _, with_weights = exe.partition(" ")
    ns = f"/run_{exe}_{os.getpid()}"
    params = ["-p", "use_sim_time:=false"]
    if with_weights:  # the README's `ros2 run acas_dqn_ros advisory_node --ros-args -p weights_path:=...`
        params += ["-p", f"weights_path:={default_policy_path('dqn', 'paper')}"]
    if exe in ("intruder_sim", "ownship_dynamics"):
        params += ["-p", "encounter_start_s:=0.0"]
    log = tmp_path / f"{exe}.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([ROS2, "run", "acas_dqn_ros", exe, "--ros-args", "-r", f"__ns:={ns}", *params],
                                stdout=fh, stderr=subprocess.STDOUT, env=user_env(), start_new_session=True)
    try:
        topic = {"advisory_node": f"{ns}/advisory", "intruder_sim": f"{ns}/intruders/state_array",
                 "ownship_dynamics": f"{ns}/ownship/state", "encounter_monitor": f"{ns}/encounter/status",
                 "sim_clock": "/clock"}[exe]
        assert test_node.spin_until(lambda: bool(test_node.get_publishers_info_by_topic(topic))
                                    and (exe != "sim_clock" or any(n == exe and s == ns for n, s in
                                                                   test_node.get_node_names_and_namespaces())),
                                    40.0), log.read_text()
        os.killpg(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=20) == 0, log.read_text()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert "No module named" not in log.read_text()


class _Fed(StateFeeder):
    """An advisory node in its own namespace, fed ownship and intruder states by the test."""

    def __init__(self, node, start_node, ns, params=None):
        from acas_dqn_ros.qos import ADVISORY_SUB_QOS

        from acas_msgs_py.msg import Advisory

        self.proc = start_node("advisory_node", {"use_sim_time": False, "advisory_period_s": 0.25, "max_wait_s": 0.1,
                                                 **(params or {})}, namespace=ns)
        super().__init__(node, ns)
        self.advisories = []
        node.create_subscription(Advisory, f"{ns}/advisory", self.advisories.append, ADVISORY_SUB_QOS)
        assert node.spin_until(lambda: sum(m.valid for m in self.advisories) >= 3, 30.0), self.proc.output()


def test_topic_echo_once_prints_the_advisory_in_force(test_node, start_node):
    """A late `ros2 topic echo --once` gets the advisory in force (transient local, a history
    of one): here the invalid one that followed many valid ones, not an older valid one."""
    fed = _Fed(test_node, start_node, f"/echo{os.getpid()}")
    fed.feed_ownship = False  # the ownship's state goes stale: the advisory in force turns invalid
    n = len(fed.advisories)
    assert test_node.spin_until(lambda: any(not m.valid and "old" in m.reason for m in fed.advisories[n:]), 20.0)
    echo = subprocess.Popen([ROS2, "topic", "echo", "--once", "--no-daemon", "--spin-time", "5", f"{fed.ns}/advisory",
                             "acas_msgs_py/msg/Advisory"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=user_env())
    # spin (and so keep feeding states) until the echo has printed its one message
    finished = test_node.spin_until(lambda: echo.poll() is not None, 60.0)
    if not finished:
        echo.kill()
    out, err = echo.communicate(timeout=10)
    assert echo.returncode == 0, err
    # a late reader of a history-of-one stream may be told of the samples before the one it got
    # ("A message was lost!!!", printed with a separator of its own): that is not a message
    assert out.count("---") - out.count("A message was lost!!!") == 1, out
    assert "valid: false" in out and "ownship state" in out and "mode_name:" in out, out
    assert "tracks:" in out and "aircraft_id: intruder_1" in out and "degraded:" in out, out  # per-track status


def test_param_set_refusals_change_nothing(test_node, start_node):
    fed = _Fed(test_node, start_node, f"/param{os.getpid()}")
    node_name = f"{fed.ns}/advisory_node"
    read_only = ros2("param", "set", "--no-daemon", "--timeout", "10", node_name, "policy_type", "table")
    assert "failed" in (read_only.stdout + read_only.stderr).lower(), read_only.stdout + read_only.stderr
    out_of_range = ros2("param", "set", "--no-daemon", "--timeout", "10", node_name, "coc_margin", "20.0")
    assert "failed" in (out_of_range.stdout + out_of_range.stderr).lower()
    bad_choice = ros2("param", "set", "--no-daemon", "--timeout", "10", node_name, "fusion_mode", "average")
    assert "failed" in (bad_choice.stdout + bad_choice.stderr).lower()
    assert ros2("param", "get", "--no-daemon", "--timeout", "10", node_name, "fusion_mode").stdout.strip().endswith("max_sum")
    assert ros2("param", "get", "--no-daemon", "--timeout", "10", node_name, "policy_type").stdout.strip().endswith("dqn")
    ok = ros2("param", "set", "--no-daemon", "--timeout", "10", node_name, "fusion_mode", "max_min")
    assert "successful" in ok.stdout.lower(), ok.stdout + ok.stderr
    n = len(fed.advisories)
    assert test_node.spin_until(lambda: any(m.fusion == "max_min" for m in fed.advisories[n:]), 20.0)
    described = ros2("param", "describe", "--no-daemon", "--timeout", "10", node_name, "coc_margin")
    assert "Min value: 0.0" in described.stdout and "Max value: 10.0" in described.stdout, described.stdout


def test_interface_show_of_every_message():
    for name in ("Advisory", "AircraftState", "AircraftStateArray", "EncounterStatus", "IntruderSeparation"):
        shown = ros2("interface", "show", f"acas_msgs_py/msg/{name}")
        assert shown.returncode == 0 and shown.stdout.strip(), shown.stderr
    advisory = ros2("interface", "show", "acas_msgs_py/msg/Advisory").stdout
    assert "uint8 COC = 5" in advisory and "int8 last_sense" in advisory and "string mode_name" in advisory


def _lifecycle(*args) -> str:
    """`ros2 lifecycle ...` without the daemon. Each call is a fresh process whose discovery
    can miss a node that is there (seen once in a run: "Node not found" right after a `get`
    had found it); that answer comes before any service call, so asking again is safe."""
    for _ in range(4):
        out = ros2("lifecycle", *args[:1], "--no-daemon", "--spin-time", "3", *args[1:])
        text = out.stdout + out.stderr
        if "Node not found" not in text:
            break
    return text


@pytest.mark.parametrize("weights_ok", [True, False])
def test_managed_advisory_node_under_ros2_lifecycle(test_node, tmp_path, weights_ok):
    """configure loads and checks the policy, activate starts advisories, deactivate publishes
    an invalid advisory saying so; a bad policy file fails configure and changes nothing."""
    from acas_msgs_py.msg import Advisory
    from acas_dqn_ros.qos import ADVISORY_SUB_QOS

    ns = f"/managed{os.getpid()}_{int(weights_ok)}"
    params = ["-p", "use_sim_time:=false", "-p", "advisory_period_s:=0.25", "-p", "max_wait_s:=0.1"]
    if not weights_ok:
        params += ["-p", f"weights_path:={tmp_path / 'missing.pt'}"]
    log = tmp_path / "managed.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([ROS2, "run", "acas_dqn_ros", "advisory_node_managed", "--ros-args", "-r",
                                 f"__ns:={ns}", *params], stdout=fh, stderr=subprocess.STDOUT, env=user_env(),
                                start_new_session=True)
    node_name = f"{ns}/advisory_node"
    advisories = []
    advisory_sub = test_node.create_subscription(Advisory, f"{ns}/advisory", advisories.append, ADVISORY_SUB_QOS)
    feeder = StateFeeder(test_node, ns)
    try:
        assert test_node.spin_until(lambda: any(n == "advisory_node" and s == ns for n, s in
                                                test_node.get_node_names_and_namespaces()), 40.0), log.read_text()
        assert "unconfigured" in _lifecycle("get", node_name)
        configured = _lifecycle("set", node_name, "configure")
        if not weights_ok:
            assert "Transitioning failed" in configured, configured
            assert "unconfigured" in _lifecycle("get", node_name)
            assert "configure failed" in log.read_text() and "weights file not found" in log.read_text()
            return
        assert "Transitioning successful" in configured, configured + log.read_text()
        assert "inactive" in _lifecycle("get", node_name)
        # configured, not active: its subscriptions hear the feed, its advisory publisher is
        # matched with ours, and still nothing is advised over several periods
        assert test_node.spin_until(lambda: feeder.connected() and test_node.count_publishers(f"{ns}/advisory") >= 1
                                    and advisory_sub.get_publisher_count() >= 1, 20.0)
        test_node.spin_until(lambda: bool(advisories), 8 * 0.25)
        assert not advisories, [m.reason for m in advisories]
        assert "Transitioning successful" in _lifecycle("set", node_name, "activate")
        assert test_node.spin_until(lambda: any(m.valid for m in advisories), 20.0), log.read_text()
        assert "Transitioning successful" in _lifecycle("set", node_name, "deactivate")
        assert test_node.spin_until(lambda: advisories and advisories[-1].reason == "advisory node deactivated",
                                    20.0), [m.reason for m in advisories[-3:]]
        n = len(advisories)
        test_node.spin_until(lambda: len(advisories) > n, 1.0)  # inactive: no further cycles
        assert len(advisories) == n, [m.reason for m in advisories[n:]]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            assert proc.wait(timeout=20) == 0, log.read_text()
