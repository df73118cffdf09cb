name: turning_intruder
description: 90 deg crossing from the right, an intruder that turns on its own (deliberate 15-deg turns of either sense, one start in four periods on average, 3 periods long; 2 deg of bank noise), collision course at t = 60 s if it flew straight.
duration_s: 100
seed: 12           # noise streams. Picked as the first seed from 0 where unequipped flight comes within 300 m and the shipped policy keeps 500 m: a demonstration, not a statistic (acas-eval --intruders manoeuvre gives those)
intruder_model: {kind: manoeuvre, bank_noise_deg: 2.0, turn_start_prob: 0.25, turn_bank_deg: 15.0, turn_periods: 3.0}
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0}
intruders:
  - {id: intruder_1, x_m: 900.0, y_m: -900.0, heading_deg: 90.0, speed_mps: 15.0}
