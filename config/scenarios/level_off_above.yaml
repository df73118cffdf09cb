name: level_off_above
description: >
  A head-on intruder descending at 2 m/s from 150 m above that levels off 45 m above the
  ownship well before the horizontal closest approach: tau first says a vertical conflict is
  coming, then, once it is level 45 m above, that none is. Any alert ends when it levels off.
seed: 24
duration_s: 120.0
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0, altitude_m: 100.0}
intruders:
  - {id: intruder_1, x_m: 1800.0, y_m: 0.0, heading_deg: 180.0, speed_mps: 15.0, altitude_m: 250.0,
     vertical_rate_mps: -2.0, level_off_m: 145.0}
