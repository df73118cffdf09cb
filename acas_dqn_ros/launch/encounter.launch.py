"""ros2 launch acas_dqn_ros encounter.launch.py scenario:=head_on [time_scale:=20] [weights_path:=...]

One closed-loop encounter on sim time: sim_clock, intruder_sim, ownship_dynamics,
advisory_node and encounter_monitor, in an optional namespace. Needs a ROS 2 Jazzy install
with launch_ros; on a pip-only install use `acas-sim` instead (same graph).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory("acas_dqn_ros")
    params = os.path.join(share, "config", "params.yaml")
    scenario = LaunchConfiguration("scenario")
    namespace = LaunchConfiguration("namespace")
    start = LaunchConfiguration("encounter_start_s")
    # Nodes resolve a scenario name in <share>/config/scenarios through AMENT_PREFIX_PATH.
    common = {"use_sim_time": True, "encounter_start_s": start}

    def node(executable, extra):
        return Node(package="acas_dqn_ros", executable=executable, name=executable, namespace=namespace,
                    parameters=[params, common, extra], output="screen")

    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="head_on", description="scenario name or YAML path"),
        DeclareLaunchArgument("namespace", default_value="", description="namespace of the aircraft's graph"),
        DeclareLaunchArgument("time_scale", default_value="20.0", description="sim seconds per real second"),
        DeclareLaunchArgument("weights_path", default_value="", description="policy file; empty: the shipped file of policy_type"),
        DeclareLaunchArgument("policy_type", default_value="dqn", description="dqn (the network) or table (the score-table baseline)"),
        DeclareLaunchArgument("fusion_mode", default_value="max_sum", description="max_sum or max_min"),
        DeclareLaunchArgument("encounter_start_s", default_value="10.0", description="sim time of the start"),
        DeclareLaunchArgument("duration_s", default_value="100.0", description="encounter length, s"),
        Node(package="acas_dqn_ros", executable="sim_clock", name="sim_clock", namespace=namespace,
             parameters=[params, {"use_sim_time": False, "time_scale": LaunchConfiguration("time_scale"),
                                  "start_s": start, "hold_real_s": 3.0}], output="screen"),
        node("intruder_sim", {"scenario": scenario}),
        node("ownship_dynamics", {"scenario": scenario}),
        node("advisory_node", {"weights_path": LaunchConfiguration("weights_path"),
                               "policy_type": LaunchConfiguration("policy_type"),
                               "fusion_mode": LaunchConfiguration("fusion_mode")}),
        node("encounter_monitor", {"duration_s": LaunchConfiguration("duration_s"), "scenario_name": scenario}),
    ])
