name: no_altitude_intruder
description: >
  The overflight geometry, but the intruder is a track without altitude (a non-cooperative
  sensor): the node treats it as co-altitude, alerts as for a head-on, and names it in the
  advisory's co_altitude_assumed.
seed: 21
duration_s: 120.0
ownship: {id: ownship, x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 15.0, altitude_m: 100.0}
intruders:
  - {id: intruder_1, x_m: 1800.0, y_m: 0.0, heading_deg: 180.0, speed_mps: 15.0, altitude_m: 250.0,
     altitude_unknown: true}
