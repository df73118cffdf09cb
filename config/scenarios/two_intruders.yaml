name: two_intruders
description: A head-on intruder and a crossing intruder from the left, both converging near t = 60 s.
duration_s: 100
seed: 2            # noise streams. Picked as the first seed from 0 where unequipped flight comes within 300 m and the shipped policy keeps 500 m: a demonstration, not a statistic (acas-eval gives those)
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0}
intruders:
  - {id: intruder_1, x_m: 1800.0, y_m: -60.0, heading_deg: 180.0, speed_mps: 15.0}
  - {id: intruder_2, x_m: 900.0, y_m: 960.0, heading_deg: -90.0, speed_mps: 16.0}
