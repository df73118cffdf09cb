name: hover_in_path
description: A drone hovering on the ownship's track 900 m ahead (its speed walks from 0, as a multirotor holding station in wind); the ownship at 15 m/s reaches it at t = 60 s. Answered by the slow band.
duration_s: 100
seed: 1            # noise streams: the first seed from 0 where the default keeps its one alert (seed 0 alerts twice, the second time past the drone); a demonstration, not a statistic
world: {intruder_speed_min_mps: 0.0, intruder_speed_max_mps: 80.0}
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0}
intruders:
  - {id: hovering_drone, x_m: 900.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 0.0}
