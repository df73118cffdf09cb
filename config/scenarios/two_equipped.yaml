name: two_equipped
description: Both aircraft run acas-dqn, each as its own ownship in its own namespace (/uav1, /uav2), each seeing the other as its intruder. Head-on, 30 m/s closing, 40 m straight-line miss at t = 60 s.
duration_s: 100
seed: 36           # noise streams (uav1 stream 0, uav2 stream 1, as the core's fly_scenario). Picked for the miss-folded network (docs/results/kinds_default/scripts/pick_two_equipped_seed.py; 39 for the network of both kinds before the fold, 12 for the mixed table's network before it, also 39 for the altitude-aware one before that) as the first seed from 0 where the unequipped pair comes within 300 m and the equipped pair keeps 500 m, one alert each, no reversal: a demonstration, not a statistic (acas-eval --intruders equipped gives those)
equipped_intruders: true
ownship: {id: uav1, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0}
intruders:
  - {id: uav2, x_m: 1800.0, y_m: 40.0, heading_deg: 180.0, speed_mps: 15.0}
