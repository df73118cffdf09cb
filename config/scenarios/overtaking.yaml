name: overtaking
description: Ownship at 20 m/s overtaking a 10 m/s intruder 600 m ahead on the same course.
duration_s: 100
seed: 5            # noise streams. Picked as the first seed from 0 where unequipped flight comes within 300 m and the shipped policy keeps 500 m: a demonstration, not a statistic (acas-eval gives those)
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 20.0}
intruders:
  - {id: intruder_1, x_m: 600.0, y_m: 20.0, heading_deg: 0.0, speed_mps: 10.0}
