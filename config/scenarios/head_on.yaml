name: head_on
description: Head-on, 180 deg relative heading, 30 m/s closing, 40 m straight-line miss at t = 60 s.
duration_s: 100
seed: 2            # noise streams. Picked as the first seed from 0 where unequipped flight comes within 300 m and the shipped policy keeps 500 m: a demonstration, not a statistic (acas-eval gives those)
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0}
intruders:
  - {id: intruder_1, x_m: 1800.0, y_m: 40.0, heading_deg: 180.0, speed_mps: 15.0}
