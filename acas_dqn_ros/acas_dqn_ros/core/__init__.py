"""ROS-free core of acas-dqn: encounter model, action table, Q-network, weights files,
policies, exports and the closed-loop evaluator. Importing it never imports rclpy."""

__version__ = "0.1.0"
