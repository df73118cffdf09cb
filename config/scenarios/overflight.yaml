name: overflight
description: >
  A head-on intruder level 150 m above the ownship. The tracks cross horizontally, but the
  aircraft never come within 30 m vertically: the altitude-aware policy must not alert
  (a flat policy alerts exactly as for a co-altitude head-on).
seed: 21
duration_s: 120.0
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0, altitude_m: 100.0}
intruders:
  - {id: intruder_1, x_m: 1800.0, y_m: 0.0, heading_deg: 180.0, speed_mps: 15.0, altitude_m: 250.0}
