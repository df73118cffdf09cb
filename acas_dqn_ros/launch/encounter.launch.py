"""ros2 launch acas_dqn_ros encounter.launch.py scenario:=head_on [time_scale:=20] [namespace:=/uav1] ...

One closed-loop encounter on sim time: intruder_sim, ownship_dynamics, advisory_node,
encounter_monitor and sim_clock, in an optional namespace. A scenario that equips its
intruders (scenario:=two_equipped) gets one namespace per aircraft instead (/uav1, /uav2,
under namespace), each with ownship_dynamics, advisory_node and encounter_monitor, each
seeing the other aircraft's state as its intruder. sim_clock holds the clock until
the graph's streams are connected, so the first advisory period is never lost; the launch
ends when the monitor reports the encounter's end, and a node that dies ends it with an
error and a failure exit status. On a pip-only install `acas-sim` runs the same graph.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, RegisterEventHandler
from launch.conditions import IfCondition, UnlessCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from acas_dqn_ros import topics
from acas_dqn_ros.core.scenario import load_scenario
from acas_dqn_ros.core.timing import DEFAULT_ENCOUNTER_START_S
from acas_dqn_ros.core.traffic import SIM_REFERENCE

NODES = ("intruder_sim", "ownship_dynamics", "advisory_node", "encounter_monitor", "sim_clock", "bag_recorder",
         "traffic_adapter")


def _typed(name: str, value_type):
    """A launch argument as a parameter of the declared type (`time_scale:=20` is a float)."""
    return ParameterValue(LaunchConfiguration(name), value_type=value_type)


def _node_name(action) -> str:
    """`encounter_monitor` of a launch_ros Node (its process name carries a counter)."""
    try:
        return str(action.node_name).rsplit("/", 1)[-1]
    except Exception:  # not yet executed, or not a launch_ros Node
        return str(getattr(action, "name", "")).rsplit("-", 1)[0]


class _EncounterEnd:
    """The monitors ending is the encounter's end (every aircraft's monitor when each aircraft
    has its own); any other exit before shutdown is a failure."""

    def __init__(self):
        self.monitors = 1
        self.done = 0

    def __call__(self, event, context):
        if context.is_shutdown:
            return None
        name = _node_name(event.action)
        if name == "encounter_monitor" and event.returncode == 0:
            self.done += 1
            if self.done < self.monitors:
                return None
            return [LogInfo(msg="encounter ended: shutting the graph down"),
                    EmitEvent(event=Shutdown(reason="encounter ended"))]
        # raised inside the launch loop: logged, the launch shuts down and exits with status 1
        raise RuntimeError(f"{name} exited with status {event.returncode} before the encounter ended; "
                           f"see its log above")


def _aircraft_summary_path(path: str, aircraft_id: str) -> str:
    """out.json -> out.uav1.json (out -> out.uav1): one summary per aircraft."""
    if not path:
        return ""
    stem, dot, suffix = path.rpartition(".")
    return f"{stem}.{aircraft_id}.{suffix}" if dot and "/" not in suffix else f"{path}.{aircraft_id}"


def _pair_graph(context, params, common, flight, end):
    """Every aircraft equipped, each in its own namespace named after its id."""
    scenario = load_scenario(LaunchConfiguration("scenario").perform(context))
    ids = scenario.aircraft_ids
    if len(ids) != 2:
        raise RuntimeError(f"scenario {scenario.name}: an all-equipped graph flies two aircraft, not {len(ids)}")
    root = LaunchConfiguration("namespace").perform(context).rstrip("/")
    spaces = {a: f"{root}/{a}" for a in ids}
    equipped = LaunchConfiguration("equipped").perform(context).lower() in ("true", "1", "yes")
    end.monitors = len(ids)
    actions = []
    for own_id, other_id in (ids, ids[::-1]):
        intruder = [(topics.INTRUDER_STATES, f"{spaces[other_id]}/{topics.OWNSHIP_STATE}")]

        def node(executable, extra, remappings=(), ns=spaces[own_id]):
            return Node(package="acas_dqn_ros", executable=executable, name=executable, namespace=ns,
                        parameters=[params, common, extra], remappings=list(remappings), output="screen")

        actions.append(node("ownship_dynamics", {**flight, "follow_advisories": equipped, "aircraft_id": own_id}))
        if equipped:
            actions.append(node("advisory_node", {"weights_path": LaunchConfiguration("weights_path"),
                                                  "policy_type": LaunchConfiguration("policy_type"),
                                                  "policy_variant": LaunchConfiguration("policy_variant"),
                                                  "fusion_mode": LaunchConfiguration("fusion_mode")}, intruder))
        summary = LaunchConfiguration("summary_path").perform(context)
        actions.append(node("encounter_monitor", {
            "duration_s": _typed("duration_s", float), "scenario": LaunchConfiguration("scenario"), "exit_when_done": True,
            "summary_path": _aircraft_summary_path(summary, own_id)}, intruder))
    actions.append(Node(package="acas_dqn_ros", executable="sim_clock", name="sim_clock", namespace=root or None,
                        parameters=[params, common, {
                            "use_sim_time": False, "time_scale": _typed("time_scale", float),
                            "start_s": _typed("encounter_start_s", float), "wait_for_graph": True,
                            "equipped": equipped, "lockstep": equipped,
                            "aircraft_namespaces": [spaces[a].strip("/") for a in ids]}], output="screen"))
    return actions


def _graph(context, single_graph, params, common, flight, end):
    scenario = load_scenario(LaunchConfiguration("scenario").perform(context))
    if scenario.equipped_intruders:
        if LaunchConfiguration("record").perform(context) or LaunchConfiguration("inputs").perform(context) != "native":
            raise RuntimeError(f"scenario {scenario.name} equips every aircraft: record and inputs:=drone_stack "
                               "are for one aircraft's graph")
        return _pair_graph(context, params, common, flight, end)
    return single_graph()


def generate_launch_description():
    share = get_package_share_directory("acas_dqn_ros")
    params = os.path.join(share, "config", "params.yaml")
    scenario = LaunchConfiguration("scenario")
    namespace = LaunchConfiguration("namespace")
    equipped = LaunchConfiguration("equipped")
    inputs = LaunchConfiguration("inputs")
    # Nodes resolve a scenario name in <share>/config/scenarios through AMENT_PREFIX_PATH.
    common = {"use_sim_time": True, "encounter_start_s": _typed("encounter_start_s", float)}
    flight = {"scenario": scenario, "seed": _typed("seed", int)}

    end = _EncounterEnd()

    def node(executable, extra, **kwargs):
        return Node(package="acas_dqn_ros", executable=executable, name=executable, namespace=namespace,
                    parameters=[params, common, extra], output="screen", **kwargs)

    def single_graph():
        """One aircraft's graph: the scenario's intruders from intruder_sim."""
        return [
            node("intruder_sim", {**flight, "output": PythonExpression(
                ["'traffic_reports' if '", inputs, "' == 'drone_stack' else 'states'"])}),
            node("ownship_dynamics", {**flight, "follow_advisories": _typed("equipped", bool), "output": PythonExpression(
                ["'odometry' if '", inputs, "' == 'drone_stack' else 'state'"])}),
            node("traffic_adapter", {"ownship_input": "odometry", "reference.latitude_deg": SIM_REFERENCE[0],
                                     "reference.longitude_deg": SIM_REFERENCE[1], "reference.altitude_m": SIM_REFERENCE[2]},
                 condition=IfCondition(PythonExpression(["'", inputs, "' == 'drone_stack'"]))),
            node("advisory_node", {"weights_path": LaunchConfiguration("weights_path"),
                                   "policy_type": LaunchConfiguration("policy_type"),
                                   "policy_variant": LaunchConfiguration("policy_variant"),
                                   "fusion_mode": LaunchConfiguration("fusion_mode")},
                 condition=IfCondition(equipped)),
            node("encounter_monitor", {"duration_s": _typed("duration_s", float), "scenario": scenario,
                                       "exit_when_done": True, "summary_path": LaunchConfiguration("summary_path")}),
            node("sim_clock", {"use_sim_time": False, "time_scale": _typed("time_scale", float),
                               "start_s": _typed("encounter_start_s", float), "wait_for_graph": True,
                               "equipped": _typed("equipped", bool), "lockstep": _typed("equipped", bool),
                               "extra_subscribers": ParameterValue(
                                   PythonExpression(["1 if '", LaunchConfiguration("record"), "' else 0"]), value_type=int)}),
            node("bag_recorder", {"path": LaunchConfiguration("record")},
                 condition=IfCondition(PythonExpression(["'", LaunchConfiguration("record"), "' != ''"]))),
        ]

    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="head_on", description="scenario name or YAML path"),
        DeclareLaunchArgument("namespace", default_value="", description="namespace of the aircraft's graph"),
        DeclareLaunchArgument("time_scale", default_value="20.0", description="sim seconds per real second"),
        DeclareLaunchArgument("weights_path", default_value="",
                              description="policy file; empty: the shipped file of policy_type and policy_variant"),
        DeclareLaunchArgument("policy_type", default_value="dqn",
                              description="dqn (the network) or table (the score table)"),
        DeclareLaunchArgument("policy_variant", default_value="coherent",
                              description="coherent (the default) or paper (the paper's memoryless policy)"),
        DeclareLaunchArgument("fusion_mode", default_value="max_sum", description="max_sum or max_min"),
        DeclareLaunchArgument("equipped", default_value="true",
                              description="false: no advisory node, the ownship flies COC (same noise)"),
        DeclareLaunchArgument("seed", default_value="-1", description="noise seed; -1: the scenario's"),
        DeclareLaunchArgument("encounter_start_s", default_value=str(DEFAULT_ENCOUNTER_START_S),
                              description="sim time of the start (rounded up to an advisory period boundary)"),
        DeclareLaunchArgument("summary_path", default_value="",
                              description="write the monitor's encounter summary (JSON) here"),
        DeclareLaunchArgument("record", default_value="",
                              description="record the encounter into a rosbag2 bag (MCAP) in this new folder"),
        DeclareLaunchArgument("duration_s", default_value="0.0",
                              description="encounter length in s; 0: the scenario's duration"),
        DeclareLaunchArgument("inputs", default_value="native",
                              description="native (AircraftState) or drone_stack: intruders as WGS84 traffic "
                                          "reports, the ownship as nav_msgs/Odometry, through traffic_adapter"),
        OpaqueFunction(function=_graph, args=[single_graph, params, common, flight, end]),
        LogInfo(msg=["unequipped: no advisory node, the ownship flies COC"],
                condition=UnlessCondition(equipped)),
        RegisterEventHandler(OnProcessExit(target_action=lambda action: _node_name(action) in NODES,
                                           on_exit=end)),
        LogInfo(msg=["acas-dqn encounter: scenario ", scenario, ", time scale ", LaunchConfiguration("time_scale"),
                     "x, policy ", LaunchConfiguration("policy_type"), "/", LaunchConfiguration("policy_variant")]),
    ])
