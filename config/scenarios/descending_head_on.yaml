name: descending_head_on
description: >
  A head-on intruder descending at 2 m/s from 100 m above, reaching the ownship's altitude
  near the horizontal closest approach: a vertically converging conflict.
seed: 6
duration_s: 120.0
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0, altitude_m: 120.0}
intruders:
  - {id: intruder_1, x_m: 1500.0, y_m: 50.0, heading_deg: 180.0, speed_mps: 15.0, altitude_m: 220.0,
     vertical_rate_mps: -2.0}
