name: climb_through
description: >
  A crossing intruder climbing at 3 m/s from 120 m below the ownship's altitude: it passes
  through the ownship's altitude at the horizontal closest approach. tau counts down to the
  vertical conflict, and the advisory resolves it horizontally.
seed: 12
duration_s: 120.0
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0, altitude_m: 150.0}
intruders:
  - {id: intruder_1, x_m: 600.0, y_m: -600.0, heading_deg: 90.0, speed_mps: 15.0, altitude_m: 30.0,
     vertical_rate_mps: 3.0}
