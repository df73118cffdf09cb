"""Shared ROS glue: parameter declaration with descriptors, message conversion, process
lifecycle. Thin on purpose: the encounter model lives in `core`."""
from __future__ import annotations

import faulthandler
import gc
import math
import os
import signal
import sys
import threading
import traceback
from typing import Any, Callable

import rclpy
import rclpy.executors
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from . import dds_shm, topics
from .core.timing import sec_nanosec
from .core.world import Kinematics

ADVISORY_LISTENERS = ("ownship_dynamics", "encounter_monitor")
"""The nodes of an equipped encounter graph that subscribe to the advisories."""


def encounter_graph_ready(node: Node, equipped: bool, extra_subscribers: int = 0,
                          listens_to_advisories: bool = False, drone_stack: bool = False) -> bool:
    """Every stream of an encounter (relative names: the graph in node's namespace) has its
    publisher and its subscribers: states heard by the monitor (and the advisory node when
    equipped), advisories by ADVISORY_LISTENERS; extra_subscribers more on every stream (a
    bag recorder), and `node` itself on the advisories when it listens to them; with
    drone_stack, the traffic reports and the odometry heard by traffic_adapter too."""
    state_listeners = 1 + int(equipped) + extra_subscribers
    ready = all(node.count_publishers(t) >= 1 and node.count_subscribers(t) >= state_listeners
                for t in (topics.OWNSHIP_STATE, topics.INTRUDER_ARRAY))
    if drone_stack:
        ready = ready and all(node.count_publishers(t) >= 1 and node.count_subscribers(t) >= 1 + extra_subscribers
                              for t in (topics.TRAFFIC_REPORT_ARRAY, topics.OWNSHIP_ODOMETRY))
    if equipped:
        advisory_listeners = len(ADVISORY_LISTENERS) + extra_subscribers + int(listens_to_advisories)
        ready = (ready and node.count_publishers(topics.ADVISORY) >= 1
                 and node.count_subscribers(topics.ADVISORY) >= advisory_listeners)
    return ready


def pair_graph_ready(node: Node, namespaces: list[str], equipped: bool, extra_subscribers: int = 0,
                     listens_to_advisories: bool = False) -> bool:
    """Every stream of an encounter whose aircraft each fly as an ownship in their own
    namespace (a scenario with equipped_intruders): each ownship state heard by every
    aircraft's monitor, and when equipped its advisory node (its own and the others', who see
    it as their intruder), each advisory by its aircraft's ADVISORY_LISTENERS;
    extra_subscribers more on every stream, `node` on the advisories when it listens."""
    per_aircraft = 1 + int(equipped)
    for ns in namespaces:
        state, advisory = f"/{ns}/{topics.OWNSHIP_STATE}", f"/{ns}/{topics.ADVISORY}"
        if not (node.count_publishers(state) >= 1
                and node.count_subscribers(state) >= per_aircraft * len(namespaces) + extra_subscribers):
            return False
        if equipped and not (node.count_publishers(advisory) >= 1 and node.count_subscribers(advisory) >= (
                len(ADVISORY_LISTENERS) + extra_subscribers + int(listens_to_advisories))):
            return False
    return True


def declare(node: Node, name: str, default: Any, description: str, *, read_only: bool = False,
            min_value: float | None = None, max_value: float | None = None,
            choices: tuple[str, ...] | None = None) -> Any:
    """Declare a parameter with a descriptor (range, read-only) and return its value,
    checked against the range or choices; a bad value raises ValueError at start."""
    desc = ParameterDescriptor(description=description, read_only=read_only)
    if choices:
        desc.additional_constraints = f"one of: {', '.join(choices)}"
    if min_value is not None and max_value is not None:
        if isinstance(default, bool):
            pass
        elif isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(min_value), to_value=int(max_value), step=0)]
        elif isinstance(default, float):
            desc.floating_point_range = [FloatingPointRange(from_value=float(min_value), to_value=float(max_value),
                                                            step=0.0)]
    try:
        value = node.declare_parameter(name, default, desc).value
    except Exception as exc:  # rclpy raises several types for out-of-range or mistyped overrides
        raise ValueError(f"parameter {name}: {exc}") from exc
    if choices and value not in choices:
        raise ValueError(f"parameter {name} = {value!r}: must be one of {', '.join(choices)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"parameter {name} must be finite, got {value}")
    return value


def reject_runtime_changes(node: Node, allowed: tuple[str, ...] = ()) -> None:
    """Parameters not in `allowed` are fixed after start (use_sim_time excepted)."""
    def check(params) -> SetParametersResult:
        for p in params:
            if p.name not in allowed and p.name != "use_sim_time":
                return SetParametersResult(successful=False, reason=f"{p.name} cannot change at run time")
        return SetParametersResult(successful=True)
    node.add_on_set_parameters_callback(check)


def stamp_to_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def s_to_stamp(t_s: float, stamp) -> None:
    stamp.sec, stamp.nanosec = sec_nanosec(t_s)


def fill_state_msg(msg, kin: Kinematics, aircraft_id: str, frame_id: str, bank_deg: float = 0.0):
    s_to_stamp(kin.t_s, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.aircraft_id = aircraft_id
    msg.position.x = float(kin.x_m)
    msg.position.y = float(kin.y_m)
    msg.position.z = float(kin.z_m) if kin.altitude_known else float("nan")
    msg.heading_rad = float(kin.heading_rad)
    msg.ground_speed_mps = float(kin.speed_mps)
    msg.vertical_speed_mps = float(kin.vz_mps) if kin.altitude_known else float("nan")
    msg.altitude_unknown = not kin.altitude_known
    msg.bank_deg = float(bank_deg)
    return msg


def now_s(node: Node) -> float:
    # through the clock's handle: Clock.now() builds a Time object per call, the largest
    # per-message cost of a burst of states in the advisory node
    return node.get_clock().handle.get_now().nanoseconds * 1e-9


EXECUTOR_KINDS = ("events", "single_threaded")


def make_executor(kind: str):
    """rclpy's SingleThreadedExecutor, or its EventsExecutor (C++, Jazzy 7.1.4+: a fraction
    of the per-callback overhead, which is what a burst of intruder states pays for)."""
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # older rclpy: the classic executor still works
            return rclpy.executors.SingleThreadedExecutor()
        return EventsExecutor()
    if kind == "single_threaded":
        return rclpy.executors.SingleThreadedExecutor()
    raise ValueError(f"unknown executor {kind!r}; expected one of {EXECUTOR_KINDS}")


def _participant_guard() -> Node:
    """A hidden node with no endpoints of its own that keeps the process's DDS participant alive
    while the real node is destroyed (see run_node)."""
    from rclpy.parameter import Parameter

    return rclpy.create_node(f"_acas_participant_guard_{os.getpid()}", enable_rosout=False,
                             start_parameter_services=False, use_global_arguments=False,
                             parameter_overrides=[Parameter("start_type_description_service", value=False)])


def run_node(make_node: Callable[[], Node], args=None, on_shutdown: Callable[[Node], None] | None = None) -> int:
    """Init, spin, and tear down a node in a console-script process; SIGINT and SIGTERM end it
    through `finally:`, where `on_shutdown` can still publish. Does not return: the process
    ends with os._exit(status) once the node has left the graph.

    Why the participant is not destroyed: with the Fast DDS 2.14 of the PyPI wheels, destroying
    the last node of a context deletes the DDS participant, whose set_listener(nullptr) can spin
    on its mutex while a discovery callback (another process of the graph leaving at the same
    time) waits for that mutex: seen with gdb, 1 teardown in 9 of an encounter graph
    (eProsima/Fast-DDS#6513). A hidden guard node (no topics, services or rosout) keeps the
    participant, so destroying the real node only removes its endpoints and its name from the
    graph, which never waited; the process then exits without deleting the participant, which
    its peers drop when its lease runs out. Its shared-memory files, which only deleting the
    participant would remove, the process removes itself as it ends (`dds_shm`), also when the
    teardown watchdog has to end it."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)

    spinning = threading.Event()
    stop = threading.Event()

    def terminate(signum, frame):
        # A node that has not ended 8 s after being asked writes every thread's stack to its
        # log (stop_process kills it at 10 s): a hang at teardown says where it is.
        faulthandler.dump_traceback_later(8.0, exit=False)
        # While spinning, only a flag: an exception raised from a signal handler can land in
        # the Python half of rclpy's message conversion, where pybind11 turns it into a
        # RuntimeError ("Unable to convert call argument") that kills the node with status 1.
        if spinning.is_set():
            stop.set()
        else:
            raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminate)
    signal.signal(signal.SIGINT, terminate)
    node = None
    executor = None
    code = 0
    shm_files: list = []
    try:
        guard = _participant_guard()  # noqa: F841 (held, never destroyed)
        shm_files = dds_shm.owned_files()  # the participant's own: removed when the process ends
        node = make_node()
        # Start-up objects (rclpy, numpy, torch) leave the garbage collector's view, so
        # collections while spinning only scan what the callbacks create.
        gc.collect()
        gc.freeze()
        executor = make_executor(getattr(node, "executor_kind", "single_threaded"))
        executor.add_node(node)
        spinning.set()
        # A bounded wait returns to Python often, so a stop request is seen within 0.1 s
        # even when the sim clock has stopped and no timer fires.
        while rclpy.ok() and not stop.is_set() and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    except StartupError as exc:
        print(f"[FATAL] {exc}", file=sys.stderr, flush=True)
        code = 1
    except BaseException:  # the process exits below: say why here
        traceback.print_exc()
        code = 1
    finally:
        try:
            if node is not None:
                if on_shutdown is not None:
                    try:
                        on_shutdown(node)
                    except Exception as exc:  # teardown must not mask the exit
                        print(f"[WARN] shutdown hook failed: {exc}", file=sys.stderr)
                if executor is not None:
                    # The executor keeps the iterator of its last wait between spin_once calls, and
                    # with it the node's entities in use: destroy_node would wait for them forever
                    # (seen: ownship_dynamics hung there after SIGINT, 1 encounter in 6).
                    try:
                        executor.shutdown(timeout_sec=2.0)
                    except Exception as exc:
                        print(f"[WARN] executor shutdown failed: {exc}", file=sys.stderr)
                sys.stdout.flush()
                sys.stderr.flush()
                watchdog = _teardown_watchdog(TEARDOWN_LIMIT_S, shm_files)
                try:
                    node.destroy_node()
                finally:
                    try:  # the shell and its sleep: neither may keep the node's stderr open
                        os.killpg(watchdog.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                    watchdog.wait()
        finally:
            faulthandler.cancel_dump_traceback_later()
            dds_shm.remove(set(shm_files) | set(dds_shm.owned_files()))
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)


TEARDOWN_LIMIT_S = 5.0
"""How long destroying a node's DDS entities may take at process exit before the process ends
by SIGINT's default action (see _teardown_watchdog)."""


def _teardown_watchdog(limit_s: float, shm_files=()):
    """Bound the DDS teardown: Fast DDS 2.14 can also deadlock deleting an endpoint while a
    discovery callback runs (seen: sim_clock inside destroy_service, 1 ROS suite in 2), in a C
    call that holds the GIL, so no Python thread can step in. A separate process sends SIGINT
    after limit_s, and SIGINT is set back to its default action first: the node, whose last
    messages are out and acknowledged by then, ends as terminated by the stop signal it was
    sent (status -SIGINT), saying why on stderr. Killed as soon as the teardown returns. From
    here on a second SIGINT ends the process at once (whoever stops a node sends one: see
    stop_process); SIGTERM keeps its handler. Once the process is gone the watchdog removes its
    shared-memory files (shm_files), which the process ended that way could not."""
    import shlex
    import subprocess

    signal.signal(signal.SIGINT, signal.SIG_DFL)
    pid = os.getpid()
    message = (f"[WARN] DDS teardown still running after {limit_s:g} s (a Fast DDS deadlock at entity deletion); "
               "ending the process by SIGINT")
    cleanup = " ".join(shlex.quote(str(p)) for p in shm_files)
    after = (f"; i=0; while kill -0 {pid} 2>/dev/null && [ $i -lt 50 ]; do sleep 0.1; i=$((i+1)); done; "
             f"rm -f {cleanup}") if cleanup else ""
    return subprocess.Popen(["/bin/sh", "-c", f'sleep {limit_s:g}; kill -0 {pid} 2>/dev/null && '
                             f'{{ echo "{message}" >&2; kill -INT {pid}{after}; }}'], stdin=subprocess.DEVNULL,
                            start_new_session=True)


def stop_process(proc, timeout_s: float = 10.0, signaled: bool = False) -> int:
    """SIGINT a node process (its `finally:` teardown runs) unless `signaled` (sent already:
    one SIGINT only, a second one during the teardown ends it at once), SIGKILL it if it does
    not end within timeout_s; returns its exit status."""
    import subprocess

    if proc.poll() is None and not signaled:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


class StartupError(RuntimeError):
    """A node cannot start: bad parameter, missing or mismatched weights, bad scenario."""
