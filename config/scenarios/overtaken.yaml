name: overtaken
description: A drone at 20 m/s closing from directly behind an ownship at 10 m/s on the same course, 600 m back; straight flight would collide at t = 60 s.
duration_s: 120
seed: 0            # noise streams. The overtaking hole of issue 26: STRAIGHT while the faster drone closes, a turn late; it passes at 237 m (unequipped: 100 m)
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 10.0}
intruders:
  - {id: fast_drone, x_m: -600.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 20.0}
