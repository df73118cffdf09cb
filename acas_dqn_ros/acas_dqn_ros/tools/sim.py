"""acas-sim: one closed-loop encounter as a ROS graph of separate processes over DDS.

Starts intruder_sim, ownship_dynamics, advisory_node and encounter_monitor on sim time,
then sim_clock; prints each advisory as it is issued and the monitor's summary at the
end. What `ros2 launch acas_dqn_ros encounter.launch.py` does, for installs without
`launch`.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from .. import topics
from ..core.advisor import FUSION_MODES
from ..core.shipped import POLICY_TYPES, POLICY_VARIANTS
from ..core.timing import DEFAULT_ENCOUNTER_START_S, PeriodClock
from ..core.traffic import SIM_REFERENCE

NODES = ("intruder_sim", "ownship_dynamics", "advisory_node", "encounter_monitor")
INPUTS = ("native", "drone_stack")
"""native: the nodes publish AircraftState; drone_stack: the intruders come as WGS84 traffic
reports and the ownship as nav_msgs/Odometry, through traffic_adapter."""


def node_parameters(name: str, params_file: Path | None, overrides: dict) -> dict:
    """The parameters a node process runs with: the params file's sections for all nodes
    and for this node, then the overrides (the node's own defaults for the rest)."""
    merged: dict = {}
    if params_file is not None:
        base = yaml.safe_load(params_file.read_text()) or {}
        for section in ("/**", name, f"/**/{name}"):
            merged.update((base.get(section) or {}).get("ros__parameters", {}))
    merged.update(overrides)
    return merged


def node_command(name: str, params_file: Path | None, overrides: dict, namespace: str, work: Path,
                 remaps: dict[str, str] | None = None, key: str | None = None) -> list[str]:
    """The command of one node process. Its parameters (`node_parameters`) go in one YAML
    file (rcl applies a params file over -p arguments, so overrides cannot travel as -p)."""
    merged = node_parameters(name, params_file, overrides)
    path = work / f"{(key or name).replace('/', '.')}.params.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": merged}}))  # one file per node process
    cmd = [sys.executable, "-m", f"acas_dqn_ros.nodes.{name}", "--ros-args", "--params-file", str(path)]
    if namespace:
        cmd += ["-r", f"__ns:={namespace}"]
    for source, target in (remaps or {}).items():
        cmd += ["-r", f"{source}:={target}"]
    return cmd


def aircraft_namespace(namespace: str, aircraft_id: str) -> str:
    """The namespace of one aircraft of an all-equipped scenario: its id, under namespace."""
    return f"{namespace.rstrip('/')}/{aircraft_id}" if namespace else f"/{aircraft_id}"


def pair_plan(spec, common: dict, model: dict, seed: int, equipped: bool, advisory: dict, monitor: dict,
              namespace: str, work: Path) -> list[tuple[str, str, str, dict, dict]]:
    """The processes of an all-equipped scenario: per aircraft, ownship_dynamics flying it,
    its advisory_node and its encounter_monitor in its own namespace, each seeing the other
    aircraft's ownship state as its intruder. (key, node, namespace, parameters, remaps)."""
    ids = spec.aircraft_ids
    if len(ids) != 2:
        raise ValueError(f"scenario {spec.name}: an all-equipped graph flies two aircraft, the scenario has {len(ids)}")
    plan = []
    for own_id, other_id in (ids, ids[::-1]):
        ns = aircraft_namespace(namespace, own_id)
        intruder = {topics.INTRUDER_STATES: f"{aircraft_namespace(namespace, other_id)}/{topics.OWNSHIP_STATE}"}
        plan.append((f"{own_id}/ownship_dynamics", "ownship_dynamics", ns,
                     {**common, **model, "seed": seed, "follow_advisories": equipped, "aircraft_id": own_id}, {}))
        if equipped:
            plan.append((f"{own_id}/advisory_node", "advisory_node", ns, advisory, intruder))
        plan.append((f"{own_id}/encounter_monitor", "encounter_monitor", ns,
                     {**monitor, "summary_path": str(work / f"{own_id}.summary.json")}, intruder))
    return plan


def default_params_file() -> Path | None:
    from ..core.scenario import config_dir
    try:
        path = config_dir() / "params.yaml"
    except FileNotFoundError:
        return None
    return path if path.is_file() else None


def run_encounter(scenario: str, *, time_scale: float = 20.0, weights: str = "", policy_type: str = "dqn",
                  policy_variant: str = "coherent", fusion: str = "max_sum", equipped: bool = True, seed: int = -1, namespace: str = "",
                  params_file: Path | None = None, model_overrides: dict | None = None, echo=print,
                  log_dir: Path | None = None, start_s: float = DEFAULT_ENCOUNTER_START_S, timeout_s: float | None = None,
                  record: Path | None = None, inputs: str = "native") -> dict:
    """Fly one scenario in a ROS graph; returns the monitor's summary (plus timing)."""
    import rclpy
    from rclpy.parameter import Parameter

    from acas_msgs_py.msg import Advisory

    from ..common import encounter_graph_ready, stop_process
    from ..core.actions import advisory_label
    from ..core.config import EncounterModelConfig
    from ..core.scenario import load_scenario
    from ..qos import ADVISORY_SUB_QOS

    from ..common import pair_graph_ready

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    spec = load_scenario(scenario)
    pair = spec.equipped_intruders
    dt_s = EncounterModelConfig(**{k: float(v) for k, v in (model_overrides or {}).items()}).dt_s
    duration_s = PeriodClock(dt_s).whole_periods(spec.duration_s)  # as the core flies them
    params_file = params_file or default_params_file()
    work = Path(tempfile.mkdtemp(prefix="acas_sim_"))
    log_dir = log_dir or work
    summary_path = work / "summary.json"
    common = {"scenario": spec.source, "encounter_start_s": start_s, "use_sim_time": True}
    model = {f"model.{k}": float(v) for k, v in (model_overrides or {}).items()}
    per_node = {
        "intruder_sim": {**common, **model, "seed": seed},
        "ownship_dynamics": {**common, **model, "seed": seed, "follow_advisories": equipped},
        "advisory_node": {"use_sim_time": True, "weights_path": weights, "policy_type": policy_type,
                          "policy_variant": policy_variant, "fusion_mode": fusion},
        "encounter_monitor": {"use_sim_time": True, "encounter_start_s": start_s, "duration_s": duration_s,
                              "advisory_period_s": dt_s,
                              "summary_path": str(summary_path), "scenario": spec.source},
    }
    if record is not None:
        per_node["bag_recorder"] = {"use_sim_time": True, "path": str(Path(record).resolve())}
    drone_stack = inputs == "drone_stack"
    if drone_stack:  # what a drone stack publishes, through the adapter
        per_node["intruder_sim"]["output"] = "traffic_reports"
        per_node["ownship_dynamics"]["output"] = "odometry"
        per_node["traffic_adapter"] = {"use_sim_time": True, "ownship_input": "odometry",
                                       **{f"reference.{k}": v for k, v in zip(
                                           ("latitude_deg", "longitude_deg", "altitude_m"), SIM_REFERENCE)}}
    elif inputs != "native":
        raise ValueError(f"inputs must be one of {INPUTS}, got {inputs!r}")
    if pair:
        if drone_stack or record is not None:
            raise ValueError(f"scenario {spec.name} equips every aircraft: --inputs drone_stack and --record "
                             "are for one aircraft's graph")
        plan = pair_plan(spec, common, model, seed, equipped, per_node["advisory_node"], per_node["encounter_monitor"],
                         namespace, work)
        namespaces = [aircraft_namespace(namespace, a).strip("/") for a in spec.aircraft_ids]
        summary_path = work / f"{spec.aircraft_ids[0]}.summary.json"
        summary_paths = {a: work / f"{a}.summary.json" for a in spec.aircraft_ids}
    else:
        names = ([n for n in NODES if equipped or n != "advisory_node"] + (["traffic_adapter"] if drone_stack else [])
                 + (["bag_recorder"] if record is not None else []))
        plan = [(n, n, namespace, per_node[n], {}) for n in names]
        namespaces = []
        summary_paths = {"": summary_path}
    procs: dict[str, subprocess.Popen] = {}
    logs = {}
    rclpy.init()
    node = rclpy.create_node("acas_sim", namespace=namespace or None,
                             parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    issued = []
    policies_seen: set[str] = set()

    def on_advisory(label: str, msg: Advisory) -> None:
        if msg.policy:
            policies_seen.add(msg.policy)
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9 - start_s
        if (label, t) in issued:
            return
        name = advisory_label(msg.code, msg.valid)
        issued.append((label, t))
        bank = "" if math.isnan(msg.commanded_bank_deg) else f" bank {msg.commanded_bank_deg:+.0f} deg"
        extra = f"  mode {msg.mode_name}" if msg.valid else f" ({msg.reason})"
        echo(f"t = {t:6.1f} s  {label + ': ' if label else ''}{name:<8}{bank:<14} vs {', '.join(msg.intruder_ids)}{extra}")

    for label, topic in ([(a, f"/{ns}/{topics.ADVISORY}") for a, ns in zip(spec.aircraft_ids, namespaces)]
                         if pair else [("", topics.ADVISORY)]):
        node.create_subscription(Advisory, topic, lambda msg, label=label: on_advisory(label, msg), ADVISORY_SUB_QOS)
    wall_start = time.monotonic()
    try:
        for key, name, ns, params, remaps in plan:
            logs[key] = open(log_dir / f"{key.replace('/', '.')}.log", "w")
            procs[key] = subprocess.Popen(node_command(name, params_file, params, ns, work, remaps, key),
                                          stdout=logs[key], stderr=subprocess.STDOUT, env=os.environ.copy())
        # Start the clock only once the graph is connected, so no node misses the first period.
        expected = {name for _, name, _, _, _ in plan}
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
            for name, p in procs.items():
                if p.poll() is not None:
                    raise RuntimeError(f"{name} exited with {p.returncode} during start-up:\n"
                                       + (log_dir / f"{name.replace('/', '.')}.log").read_text()[-2000:])
            if pair:
                ready = pair_graph_ready(node, namespaces, equipped, listens_to_advisories=True)
            else:
                ready = encounter_graph_ready(node, equipped, int(record is not None), listens_to_advisories=True,
                                              drone_stack=drone_stack)
            if expected <= set(node.get_node_names()) and ready:
                break
        else:
            raise RuntimeError(f"graph not ready within 60 s; nodes seen: {sorted(node.get_node_names())}")
        clock_overrides = {"time_scale": time_scale, "start_s": start_s, "use_sim_time": False,
                           "end_s": start_s + duration_s + 5.0, "hold_real_s": 3.0, "wait_for_graph": True,
                           "equipped": equipped, "lockstep": equipped, "advisory_period_s": dt_s,
                           "aircraft_namespaces": namespaces or [""]}
        # hold: endpoints seen from here need not yet be matched with each other
        logs["sim_clock"] = open(log_dir / "sim_clock.log", "w")
        procs["sim_clock"] = subprocess.Popen(node_command("sim_clock", params_file, clock_overrides,
                                                           "" if pair else namespace, work),
                                              stdout=logs["sim_clock"], stderr=subprocess.STDOUT)
        sim_start = time.monotonic()
        limit = timeout_s or (duration_s / time_scale * 4 + 60.0)
        while not all(p.exists() for p in summary_paths.values()):
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() - sim_start > limit:
                raise RuntimeError(f"encounter did not finish within {limit:.0f} s")
            for name, p in procs.items():
                if p.poll() is not None:
                    raise RuntimeError(f"{name} exited with {p.returncode}:\n"
                                       + (log_dir / f"{name.replace('/', '.')}.log").read_text()[-2000:])
        encounter_wall_s = time.monotonic() - sim_start
        summary = json.loads(summary_path.read_text())
        if pair:  # the first aircraft's figures at the top, every aircraft's under "aircraft"
            summary["aircraft"] = {a: json.loads(p.read_text()) for a, p in summary_paths.items()}
    finally:
        for p in procs.values():  # all asked at once, then each waited for
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            stop_process(p, signaled=True)
        for f in logs.values():
            f.close()
        node.destroy_node()
        rclpy.shutdown()
    bad = {n: p.returncode for n, p in procs.items() if p.returncode not in (0, -signal.SIGINT)}
    summary["exit_codes"] = {n: p.returncode for n, p in procs.items()}
    summary["clean_exit"] = not bad
    summary["time_scale"] = time_scale
    summary["encounter_wall_s"] = round(encounter_wall_s, 2)
    summary["total_wall_s"] = round(time.monotonic() - wall_start, 2)
    summary["equipped"] = equipped
    summary["policy"] = ", ".join(sorted(policies_seen)) if equipped else "none (COC)"
    summary["log_dir"] = str(log_dir)
    summary["bag"] = str(record) if record is not None else None
    return summary


def main(argv: list[str] | None = None) -> int:
    from ..core.scenario import scenario_names

    parser = argparse.ArgumentParser(prog="acas-sim", description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="head_on", help=f"one of {', '.join(scenario_names())}, or a YAML path")
    parser.add_argument("--time-scale", type=float, default=20.0, help="simulated seconds per real second")
    parser.add_argument("--weights", default="", help="policy file (default: the shipped weights)")
    parser.add_argument("--policy-type", default="dqn", choices=POLICY_TYPES,
                        help="the advisory node's policy: dqn (the network) or table (the score-table baseline)")
    parser.add_argument("--policy-variant", default="coherent", choices=tuple(POLICY_VARIANTS),
                        help="shipped policy when --weights is not given: coherent (the default: the advisory "
                             "in force is part of the state) or paper (the paper's memoryless MDP)")
    parser.add_argument("--fusion", default="max_sum", choices=FUSION_MODES)
    parser.add_argument("--unequipped", action="store_true", help="no advisory node: the ownship flies COC")
    parser.add_argument("--inputs", default="native", choices=INPUTS,
                        help="native (AircraftState) or drone_stack (intruders as WGS84 traffic reports, the ownship "
                             "as nav_msgs/Odometry, converted by traffic_adapter)")
    parser.add_argument("--seed", type=int, default=-1, help="noise seed (default: the scenario's)")
    parser.add_argument("--namespace", default="", help="namespace of the whole graph, e.g. /uav1")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID for the graph")
    parser.add_argument("--json", type=Path, default=None, help="write the summary here")
    parser.add_argument("--record", type=Path, default=None, metavar="DIR",
                        help="record the encounter's streams into a rosbag2 bag (MCAP) in this new folder")
    args = parser.parse_args(argv)
    if args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    print(f"acas-sim: scenario {args.scenario}, {'unequipped' if args.unequipped else 'equipped'}, "
          f"time scale {args.time_scale}x, ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}", flush=True)
    try:
        summary = run_encounter(args.scenario, time_scale=args.time_scale, weights=args.weights,
                                policy_type=args.policy_type, policy_variant=args.policy_variant,
                                fusion=args.fusion, equipped=not args.unequipped,
                                seed=args.seed, namespace=args.namespace, record=args.record, inputs=args.inputs,
                                echo=lambda line: print(line, flush=True))
    except (RuntimeError, FileNotFoundError, ValueError) as exc:
        print(f"acas-sim: error: {exc}", file=sys.stderr)
        return 1
    for aircraft_id, s in (summary.get("aircraft") or {"": summary}).items():
        seps = ", ".join(f"{k} {v:.0f} m" for k, v in s["min_separation_m"].items())
        print(f"\nsummary: scenario {s['scenario']}{': ' + aircraft_id if aircraft_id else ''}: minimum separation "
              f"{seps}; NMAC {'YES' if s['nmac'] else 'no'}, loss of separation "
              f"{'yes' if s['loss_of_separation'] else 'no'}; {s['alert_onsets']} alert(s) over {s['alert_periods']} "
              f"period(s), {s['reversals']} reversal(s), {s['invalid_advisories']} invalid")
    print(f"policy {summary['policy']}; {summary['encounter_wall_s']} s wall at {summary['time_scale']}x")
    if args.json:
        args.json.write_text(json.dumps(summary, indent=2))
    if not summary["clean_exit"]:
        codes = ", ".join(f"{n} {c}" for n, c in summary["exit_codes"].items() if c not in (0, -signal.SIGINT))
        print(f"acas-sim: a node did not end cleanly ({codes}); logs in {summary['log_dir']}", file=sys.stderr)
    return 0 if summary["clean_exit"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
