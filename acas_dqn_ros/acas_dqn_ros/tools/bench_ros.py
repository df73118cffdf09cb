"""acas-bench-ros: ROS-side figures, printed (a benchmark, not a test).

1. Advisory latency over DDS: from publishing the state message that completes a cycle
   (the ownship state, sent after every intruder's) to receiving the advisory, p50 and
   p99, with 1 and with 20 intruders, the intruders as one message each or as one
   AircraftStateArray. The advisory node runs as its own process. Beside it, in the same
   run, the floor of rclpy and DDS here: a minimal rclpy relay process that answers each
   ownship state with an advisory at once (no policy), measured the same way.
2. Wall time of one closed-loop head-on encounter (acas-sim) at several time scales, and
   whether each still gives the core model's outcome (same advisories, separation within 1 m).
"""
from __future__ import annotations

import argparse
import gc
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .. import topics
from ..core.timing import DEFAULT_ENCOUNTER_START_S, PeriodClock


def platform_jitter(duration_s: float = 10.0) -> dict:
    """What the machine itself does to a latency tail, with no ROS at all.

    busy: a tight loop reading the clock; a gap is time the process did not run (the kernel
    or the hypervisor gave its CPU away). sleep: 1 ms sleeps; the oversleep is the wake-up
    delay every message hand-over between threads also pays. pipe: one-byte round trips
    between two processes, sampled like the latency runs.
    """
    gaps = []
    last = time.perf_counter()
    end = last + duration_s / 2
    while last < end:
        t = time.perf_counter()
        if t - last > 0.0005:
            gaps.append(t - last)
        last = t
    over = []
    end = time.perf_counter() + duration_s / 2
    while time.perf_counter() < end:
        t = time.perf_counter()
        time.sleep(0.001)
        over.append(time.perf_counter() - t - 0.001)
    round_trip = pipe_round_trips(300, 0.05)
    gaps_ms, over_ms = np.array(gaps) * 1e3, np.array(over) * 1e3
    half = duration_s / 2
    return {
        "busy_loop_s": half,
        "busy_gaps_over_5ms_per_s": round(float((gaps_ms > 5).sum()) / half, 2),
        "busy_max_gap_ms": round(float(gaps_ms.max()) if gaps_ms.size else 0.0, 1),
        "busy_lost_fraction": round(float(gaps_ms.sum()) / 1e3 / half, 4),
        "sleep_wakeups": int(over_ms.size),
        "sleep_oversleep_p50_ms": round(float(np.percentile(over_ms, 50)), 3),
        "sleep_oversleep_p99_ms": round(float(np.percentile(over_ms, 99)), 2),
        "sleep_wakeups_late_over_5ms_fraction": round(float((over_ms > 5).mean()), 4),
        "pipe_round_trips": int(round_trip.size),
        "pipe_round_trip_p50_ms": round(float(np.percentile(round_trip, 50)), 3),
        "pipe_round_trip_p99_ms": round(float(np.percentile(round_trip, 99)), 2),
    }


def pipe_round_trips(n: int, interval_s: float) -> np.ndarray:
    """Round trips of one byte between two processes over pipes, no ROS and no DDS: the
    floor under any hand-over between the benchmark and the node (ms)."""
    to_child, from_parent = os.pipe()
    to_parent, from_child = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: echo until told to stop
        try:
            while (b := os.read(to_child, 1)) != b"q":
                os.write(from_child, b)
        finally:
            os._exit(0)
    out = []
    try:
        for _ in range(n):
            time.sleep(interval_s)
            t = time.perf_counter()
            os.write(from_parent, b"x")
            os.read(to_parent, 1)
            out.append(time.perf_counter() - t)
    finally:
        os.write(from_parent, b"q")
        os.waitpid(pid, 0)
        for fd in (to_child, from_parent, to_parent, from_child):
            os.close(fd)
    return np.array(out) * 1e3


def relay_main() -> int:
    """The floor: a minimal rclpy node on the advisory node's executor and process set-up
    (`run_node`) that publishes an Advisory stamped like each ownship state it receives."""
    from rclpy.node import Node

    from acas_msgs_py.msg import Advisory, AircraftState

    from ..common import run_node
    from ..qos import ADVISORY_QOS, STATE_QOS

    class Relay(Node):
        executor_kind = "events"

        def __init__(self):
            super().__init__("acas_bench_relay")
            self.pub = self.create_publisher(Advisory, topics.ADVISORY, ADVISORY_QOS)
            self.create_subscription(AircraftState, topics.OWNSHIP_STATE, self.relay, STATE_QOS)

        def relay(self, msg: AircraftState) -> None:
            out = Advisory()
            out.header = msg.header
            out.valid = True
            self.pub.publish(out)

    return run_node(Relay)


def latency(n_intruders: int, cycles: int, period_s: float, executor: str = "events", array: bool = False,
            relay: bool = False) -> dict:
    import rclpy
    import rclpy.executors

    from acas_msgs_py.msg import Advisory, AircraftState, AircraftStateArray

    from ..common import s_to_stamp, stop_process
    from ..qos import ADVISORY_SUB_QOS, STATE_QOS
    from ..wire import read_advisory, read_advisory_stamp_s

    periods = PeriodClock(period_s)

    if relay:
        cmd = [sys.executable, "-m", "acas_dqn_ros.tools.bench_ros", "--relay"]
    else:
        cmd = [sys.executable, "-m", "acas_dqn_ros.nodes.advisory_node", "--ros-args",
               "-p", "use_sim_time:=false", "-p", f"advisory_period_s:={period_s}",
               "-p", "max_wait_s:=0.05", "-p", "max_state_age_s:=1.0", "-p", f"executor:={executor}",
               "-p", "diagnostics_rate_hz:=0.1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    node = rclpy.create_node(f"acas_bench_{n_intruders}")
    pub_own = node.create_publisher(AircraftState, topics.OWNSHIP_STATE, STATE_QOS)
    pub_int = node.create_publisher(AircraftState, topics.INTRUDER_STATES, STATE_QOS)
    pub_arr = node.create_publisher(AircraftStateArray, topics.INTRUDER_ARRAY, STATE_QOS)
    sent: dict[int, float] = {}
    lat: list[float] = []
    valid = [0]

    def on_adv(data: bytes) -> None:
        # raw: the sample is the advisory's arrival, before any deserialization of the
        # benchmark's own (an Advisory with 20 tracks costs rclpy's Python about 0.2 ms)
        arrived = time.perf_counter()
        key = periods.index_at(read_advisory_stamp_s(data))
        if key in sent:
            lat.append(arrived - sent.pop(key))
            valid[0] += bool(read_advisory(data)["valid"])

    node.create_subscription(Advisory, topics.ADVISORY, on_adv, ADVISORY_SUB_QOS, raw=True)
    # one executor for the whole run: rclpy.spin_once(node) would rebuild one per call and add
    # that overhead to every latency sample
    bench_executor = rclpy.executors.SingleThreadedExecutor()
    bench_executor.add_node(node)
    spin_once = bench_executor.spin_once

    def state(aircraft_id, x, y, heading, t):
        m = AircraftState()
        s_to_stamp(t, m.header.stamp)
        m.header.frame_id = "map"
        m.aircraft_id = aircraft_id
        m.position.x, m.position.y = x, y
        m.heading_rad, m.ground_speed_mps = heading, 15.0
        return m

    rng = np.random.default_rng(0)
    xy = rng.uniform(-2500, 2500, (n_intruders, 2))
    hd = rng.uniform(-math.pi, math.pi, n_intruders)
    try:
        deadline = time.monotonic() + 180
        while node.count_subscribers(topics.OWNSHIP_STATE) == 0 or node.count_publishers(topics.ADVISORY) == 0:
            spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                raise RuntimeError("advisory_node did not come up")
        warmup = 5
        gc.collect()
        gc.freeze()  # as the nodes do: the collector leaves start-up objects alone
        for k in range(cycles + warmup):
            now = node.get_clock().now().nanoseconds * 1e-9
            t_c = periods.next_boundary_after(now)
            while node.get_clock().now().nanoseconds * 1e-9 < t_c + 0.01:
                spin_once(timeout_sec=0.002)
            t = node.get_clock().now().nanoseconds * 1e-9
            states = [state(f"intruder_{i}", float(xy[i, 0]), float(xy[i, 1]), float(hd[i]), t)
                      for i in range(n_intruders)]
            if array:
                arr = AircraftStateArray()
                s_to_stamp(t, arr.header.stamp)
                arr.header.frame_id = "map"
                arr.states = states
                pub_arr.publish(arr)
            else:
                for m in states:
                    pub_int.publish(m)
            msg = state("ownship", 0.0, 0.0, 0.0, t)
            if k >= warmup:
                sent[periods.index_at(t_c)] = time.perf_counter()
            pub_own.publish(msg)
            end = time.monotonic() + period_s * 0.6
            while time.monotonic() < end:
                spin_once(timeout_sec=0.005)
    finally:
        bench_executor.shutdown()
        node.destroy_node()
        stop_process(proc, 15.0)
    ms = np.array(lat) * 1e3
    return {"intruders": n_intruders, "executor": "relay" if relay else executor, "input": "array" if array else
            "one message per intruder", "node": "minimal rclpy relay" if relay else "advisory_node",
            "cycles": len(ms), "valid": valid[0], "p50_ms": round(float(np.percentile(ms, 50)), 2),
            "p99_ms": round(float(np.percentile(ms, 99)), 2), "max_ms": round(float(ms.max()), 2)}


def encounter_wall(time_scales: list[float]) -> list[dict]:
    from ..core.advisor import Advisor
    from ..core.model import EncounterModel
    from ..core.policy import QNetworkPolicy, default_weights_path
    from ..core.scenario import fly_scenario, load_scenario
    from .sim import run_encounter

    policy = QNetworkPolicy.from_file(default_weights_path())
    ref = fly_scenario(load_scenario("head_on"), EncounterModel(policy.model_config), Advisor(policy),
                       start_time_s=DEFAULT_ENCOUNTER_START_S)
    rows = []
    for scale in time_scales:
        s = run_encounter("head_on", time_scale=scale, echo=lambda line: None)
        codes = [a["code"] for a in s["advisories"]][: len(ref.advisories)]
        same = codes == ref.advisories and abs(s["overall_min_separation_m"] - ref.overall_min_separation_m) <= 1.0
        if not same:
            print(f"  at {scale:g}x the graph's advisories {codes} differ from the core's {ref.advisories}", flush=True)
        rows.append({"time_scale": scale, "encounter_wall_s": s["encounter_wall_s"], "total_wall_s": s["total_wall_s"],
                     "min_separation_m": s["overall_min_separation_m"], "core_min_separation_m":
                     round(ref.overall_min_separation_m, 2), "same_outcome": bool(same)})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-bench-ros", description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=300, help="advisory cycles per latency figure")
    parser.add_argument("--period", type=float, default=0.1, help="advisory period of the latency runs, s")
    parser.add_argument("--time-scales", type=float, nargs="*", default=[10.0, 20.0, 50.0, 100.0],
                        help="time scales of the encounter runs; none: latency only")
    parser.add_argument("--executors", nargs="+", default=["events", "single_threaded"],
                        choices=["events", "single_threaded"], help="advisory node executors to measure")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--relay", action="store_true", help=argparse.SUPPRESS)  # the baseline's own process
    args = parser.parse_args(argv)
    if args.relay:
        return relay_main()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy

    rclpy.init()
    figures = {"platform": platform_jitter(), "latency": []}
    p = figures["platform"]
    print(f"platform, no ROS: a busy loop loses the CPU for > 5 ms {p['busy_gaps_over_5ms_per_s']} times/s "
          f"(max {p['busy_max_gap_ms']} ms, {100 * p['busy_lost_fraction']:.1f} % of the time); 1 ms sleeps wake "
          f"> 5 ms late in {100 * p['sleep_wakeups_late_over_5ms_fraction']:.2f} % of {p['sleep_wakeups']} "
          f"(oversleep p99 {p['sleep_oversleep_p99_ms']} ms); a pipe round trip between two processes: "
          f"p50 {p['pipe_round_trip_p50_ms']} ms, p99 {p['pipe_round_trip_p99_ms']} ms over {p['pipe_round_trips']}",
          flush=True)
    runs = [dict(n_intruders=n, executor=e) for e in args.executors for n in (1, 20)]
    runs += [dict(n_intruders=20, executor="events", array=True), dict(n_intruders=1, relay=True),
             dict(n_intruders=20, relay=True)]
    try:
        for run in runs:
            row = latency(cycles=args.cycles, period_s=args.period, **run)
            figures["latency"].append(row)
            print(f"latency, {row['node']}, {row['intruders']:2d} intruder(s) ({row['input']}), {row['executor']}: "
                  f"p50 {row['p50_ms']:.2f} ms, p99 {row['p99_ms']:.2f} ms, max {row['max_ms']:.2f} ms over "
                  f"{row['cycles']} cycles", flush=True)
    finally:
        rclpy.shutdown()
    figures["encounter"] = encounter_wall(args.time_scales)
    for row in figures["encounter"]:
        print(f"head-on encounter (100 s simulated) at {row['time_scale']:g}x: {row['encounter_wall_s']:.2f} s wall "
              f"({row['total_wall_s']:.1f} s with start-up), min sep {row['min_separation_m']} m vs core "
              f"{row['core_min_separation_m']} m: {'same outcome' if row['same_outcome'] else 'DIFFERENT outcome'}",
              flush=True)
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
