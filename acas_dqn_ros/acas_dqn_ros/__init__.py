"""acas_dqn_ros: learned airborne collision avoidance nodes for ROS 2 Jazzy."""
