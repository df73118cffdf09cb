name: manned_crossing
description: A light aircraft at 60 m/s crossing from the right at 90 deg, collision course at t = 40 s (2.4 km away at the start). Answered by the fast band (core.policy.BandedPolicy, the node's envelope_bands).
duration_s: 100
seed: 0            # noise streams; a demonstration, not a statistic (acas-eval --traffic manned gives those)
world: {intruder_speed_min_mps: 0.0, intruder_speed_max_mps: 80.0, intruder_vertical_rate_max_mps: 10.0}
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0}
intruders:
  - {id: light_aircraft, x_m: 600.0, y_m: -2400.0, heading_deg: 90.0, speed_mps: 60.0}
