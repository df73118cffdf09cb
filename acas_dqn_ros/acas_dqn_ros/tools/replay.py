"""acas-replay: feed a recorded encounter (a bag from `acas-sim --record`) to an advisory node
running any policy file, and report where its advisories differ from the recorded ones.

The way a team checks a new policy against logged flights: the recorded ownship and intruder
states are published again on the recorded sim time (this tool publishes /clock), cycle by
cycle, and each recorded advisory is compared with the new node's advisory of the same cycle (its
validity, its code and its degraded flag).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .. import topics
from ..core.cycle import CycleLimits
from ..core.shipped import POLICY_TYPES, POLICY_VARIANTS


def replay(bag: Path, weights: str = "", policy_type: str = "dqn", policy_variant: str = "coherent",
           namespace: str = "/acas_replay", cycle_timeout_s: float = 20.0, echo=print,
           params_file: Path | None = None) -> dict:
    import rclpy
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock

    from acas_msgs_py.msg import Advisory, AircraftState, AircraftStateArray

    from ..bag import read_bag
    from ..common import s_to_stamp, stamp_to_s, stop_process
    from ..core.actions import advisory_label
    from ..qos import ADVISORY_SUB_QOS, CLOCK_QOS, STATE_QOS
    from .sim import default_params_file, node_command, node_parameters

    # Each message is replayed on its own stamp, not on its log time: the recorder logs on
    # its own view of the sim clock, which can trail the stamps, and across topics DDS keeps
    # no order, so an advisory can be logged before the state that completed its cycle.
    state_types = {topics.OWNSHIP_STATE: AircraftState, topics.INTRUDER_STATES: AircraftState,
                   topics.INTRUDER_ARRAY: AircraftStateArray}
    events, recorded = [], {}
    for topic, _, _, raw in read_bag(bag):
        name = topics.stream_of(topic)
        if name in state_types:
            t_s = stamp_to_s(deserialize_message(raw, state_types[name]).header.stamp)
            events.append((t_s, 0, name, raw))
        elif name == topics.ADVISORY:
            adv = deserialize_message(raw, Advisory)
            if adv.reason in (topics.SHUTDOWN_REASON, topics.DEACTIVATED_REASON):
                continue  # the recorded node's last word, not a cycle
            t_c = round(stamp_to_s(adv.header.stamp), 6)
            if t_c not in recorded:
                recorded[t_c] = adv
                events.append((t_c, 1, name, raw))  # after the states of its own stamp
    if not recorded:
        raise ValueError(f"{bag}: no advisories recorded (was the bag made by acas-sim --record?)")
    events.sort(key=lambda e: (e[0], e[1]))  # stable: ties keep the log order
    work = Path(tempfile.mkdtemp(prefix="acas_replay_"))
    params = {"use_sim_time": True, "weights_path": weights, "policy_type": policy_type,
              "policy_variant": policy_variant}
    params_file = params_file or default_params_file()
    # how long the replayed node waits for a cycle's states: what it runs with, not a guess
    max_wait_s = float(node_parameters("advisory_node", params_file, params).get("max_wait_s",
                                                                                  CycleLimits().max_wait_s))
    log_path = work / "advisory_node.log"
    log = open(log_path, "w")
    proc = subprocess.Popen(node_command("advisory_node", params_file, params, namespace, work),
                            stdout=log, stderr=subprocess.STDOUT, env=os.environ.copy())
    rclpy.init()
    node = rclpy.create_node("acas_replay", namespace=namespace)
    try:
        pub_clock = node.create_publisher(Clock, topics.CLOCK, CLOCK_QOS)
        pubs = {name: node.create_publisher(kind, name, STATE_QOS) for name, kind in state_types.items()}
        replayed: dict[float, object] = {}
        node.create_subscription(Advisory, topics.ADVISORY, lambda m: replayed.setdefault(
            round(stamp_to_s(m.header.stamp), 6), m), ADVISORY_SUB_QOS)

        clock = Clock()
        last_state: dict[str, bytes] = {}

        def spin_until(predicate, timeout: float, what: str | None, resend_every_s: float | None = None) -> bool:
            """Spin until predicate(); on timeout raise (what given) or return False."""
            start = time.monotonic()
            next_resend = start + (resend_every_s or timeout)
            while not predicate():
                pub_clock.publish(clock)  # best effort: repeat the time while waiting
                if proc.poll() is not None:
                    raise RuntimeError(f"the advisory node exited with {proc.returncode}:\n{log_path.read_text()[-2000:]}")
                now = time.monotonic()
                if now > start + timeout:
                    if what is None:
                        return False
                    raise RuntimeError(f"timed out waiting for {what}:\n{log_path.read_text()[-2000:]}")
                if resend_every_s and now > next_resend:
                    # a state sent before the node's reader matched our writer is lost to it; the
                    # newest state of each stream again is harmless (an equal stamp is accepted)
                    for stream, raw in last_state.items():
                        pubs[stream].publish(raw)
                    next_resend = now + resend_every_s
                rclpy.spin_once(node, timeout_sec=0.02)
            return True

        spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values())
                   and pub_clock.get_subscription_count() >= 1 and node.count_publishers(topics.ADVISORY) >= 1, 60.0,
                   "the advisory node's endpoints")
        differences, compared = [], 0
        for t_s, _, name, raw in events:
            if t_s > stamp_to_s(clock.clock):
                s_to_stamp(t_s, clock.clock)
                pub_clock.publish(clock)
            if name in pubs:
                pubs[name].publish(raw)  # the recorded CDR bytes, unchanged
                last_state[name] = raw
                continue
            t_c = t_s
            if not spin_until(lambda: t_c in replayed, cycle_timeout_s / 4, None, 0.5):
                # The recorded cycle ran without all its states (it waited max_wait_s): so may this one.
                s_to_stamp(t_c + max_wait_s + 0.01, clock.clock)
                spin_until(lambda: t_c in replayed, cycle_timeout_s, f"the advisory of cycle {t_c} s", 0.5)
            old, new = recorded.pop(t_c), replayed[t_c]
            compared += 1

            def label(m) -> str:
                return advisory_label(m.code, m.valid)

            if (old.valid, old.code, old.degraded) != (new.valid, new.code, new.degraded):
                differences.append({"t_s": t_c, "recorded": label(old), "replayed": label(new),
                                    "recorded_degraded": bool(old.degraded), "replayed_degraded": bool(new.degraded),
                                    "recorded_policy": old.policy, "replayed_mode": new.mode_name})
                flags = "".join(f" ({who} degraded)" for who, m in (("recorded", old), ("replayed", new)) if m.degraded)
                echo(f"t = {t_c:8.1f} s  recorded {label(old):<8} replayed {label(new):<8} (mode {new.mode_name})"
                     + flags)
        policy = next(iter(replayed.values())).policy if replayed else ""
    finally:
        node.destroy_node()
        rclpy.shutdown()
        stop_process(proc)
        log.close()
        shutil.rmtree(work, ignore_errors=True)  # errors above carry the log's tail already
    return {"bag": str(bag), "cycles_compared": compared, "differences": differences,
            "agreement": (1.0 - len(differences) / compared) if compared else None, "replayed_policy": policy}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="acas-replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", type=Path, help="a bag folder written by acas-sim --record (or the launch's record:=)")
    parser.add_argument("--weights", default="", help="policy file for the replayed node (default: the shipped one)")
    parser.add_argument("--policy-type", default="dqn", choices=POLICY_TYPES)
    parser.add_argument("--policy-variant", default="coherent", choices=tuple(POLICY_VARIANTS))
    parser.add_argument("--params-file", type=Path, default=None,
                        help="ROS params file of the replayed node (default: the installed config/params.yaml)")
    parser.add_argument("--namespace", default="/acas_replay", help="namespace of the replayed node")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (keep it off a live graph's)")
    parser.add_argument("--json", type=Path, default=None, help="write the report here")
    args = parser.parse_args(argv)
    if args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:
        report = replay(args.bag, args.weights, args.policy_type, args.policy_variant, args.namespace,
                        echo=lambda line: print(line, flush=True), params_file=args.params_file)
    except (RuntimeError, ValueError, OSError) as exc:
        print(f"acas-replay: error: {exc}", file=sys.stderr)
        return 1
    n, d = report["cycles_compared"], len(report["differences"])
    print(f"acas-replay: {n} cycles compared, {d} differ ({report['agreement']:.1%} agree); replayed policy "
          f"{report['replayed_policy']}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
