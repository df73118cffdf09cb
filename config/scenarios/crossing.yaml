name: crossing
description: 90 deg crossing from the right (paper Fig. 4 geometry), collision course at t = 60 s.
duration_s: 100
seed: 1            # noise streams. Picked as the first seed from 0 where unequipped flight comes within 300 m and the shipped policy keeps 500 m: a demonstration, not a statistic (acas-eval gives those)
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0}
intruders:
  - {id: intruder_1, x_m: 900.0, y_m: -900.0, heading_deg: 90.0, speed_mps: 15.0}
