# ROS parameters of the acas-dqn nodes, keyed by node name in any namespace (/**/NAME: the
# ros2 --params-file wildcard, so `namespace:=/uav1` keeps every setting). acas-sim and
# encounter.launch.py load this file; scenario, seeds and time come on top.
/**:
  ros__parameters:
    use_sim_time: true
    frame_id: map
    encounter_start_s: 10.0

/**/sim_clock:
  ros__parameters:
    use_sim_time: false
    time_scale: 20.0
    step_s: 0.1
    start_s: 10.0
    hold_real_s: 3.0          # real seconds held at the start once the graph is connected: every reader matches its writers (as acas-sim)

/**/advisory_node:
  ros__parameters:
    weights_path: ""          # empty: the shipped file of policy_type and policy_variant (weights/acas_dqn_coherent.pt, ...)
    policy_type: dqn          # dqn: the network; table: the score-table baseline
    policy_variant: coherent  # shipped file when weights_path is empty: coherent, or paper (memoryless)
    initial_mode: COC/none    # mode assumed in force at start (a restart mid-encounter can state another)
    fusion_mode: max_sum      # max_sum or max_min
    # coc_margin: online cost favouring COC; default by policy kind (coherent 0.0, memoryless 0.08)
    # reversal_margin: online cost against a reversal; default the one the weights file records (the shipped network: 0.25)
    advisory_period_s: 0.0    # 0: the policy's dt (5 s)
    max_state_age_s: 1.0      # oldest ownship state a cycle uses; intruder states up to this old are "used"
    coast_limit_s: 10.0       # intruder states up to this old are dead-reckoned ("coasting"); older: not used
    max_wait_s: 4.0           # sim seconds a cycle waits for the states stamped at its start (< dt: an advisory late in its period still acts exactly)
    intruder_timeout_s: 20.0  # a track unheard this long is forgotten (max_state_age_s <= coast_limit_s <= this)
    proximity_range_m: 5000.0 # a track inside this and proximity_vertical_m that cannot be used: degraded
    proximity_vertical_m: 300.0
    speed_tolerance_mps: 2.0
    max_future_s: 5.0         # sim clocks of separate processes lag by real milliseconds times time_scale
    executor: events          # events (rclpy C++ EventsExecutor) or single_threaded

/**/ownship_dynamics:
  ros__parameters:
    publish_rate_hz: 5.0      # plus one state at every period boundary
    follow_advisories: true

/**/intruder_sim:
  ros__parameters:
    publish_rate_hz: 5.0

/**/encounter_monitor:
  ros__parameters:
    los_threshold_m: 500.0
    nmac_threshold_m: 152.4
    marker_period_s: 0.5
