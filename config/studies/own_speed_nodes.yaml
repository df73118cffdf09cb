# The ownship's envelope (issue 26): how many ownship speed nodes the drone band's score table
# needs over 8-30 m/s. A bank turns an aircraft at g tan(bank) / v: at 8 m/s a 20-deg bank turns
# 128 deg in a 5-s period, at 30 m/s 34 deg, so the values change faster with speed at the slow
# end. Each trial is the shipped drone band's table (config/table/coherent.yaml: both kinds of
# intruder, the warped x-y grid) over ownship speeds of 8-30 m/s (the shipped one: 10-20) on the
# own-speed nodes given, flown on drone traffic with the ownship at 8-30 m/s against the
# straight and the random-turn intruder; acas-eval on the shipped table with the same flags
# gives the table of 10-20 m/s answering a faster or slower ownship as its edge.
name: own_speed_nodes
description: "Drone band's score table over ownship 8-30 m/s: its ownship speed nodes; each table flown on 20,000 drone encounters per set with the ownship at 8-30 m/s."
kind: table
base_config: config/table/coherent.yaml
overrides: {threads: 1, model.own_speed_min_mps: 8.0, model.own_speed_max_mps: 30.0}
vary:
  grid.v_own_nodes_mps:
    - [8.0, 15.0, 30.0]
    - [8.0, 10.0, 15.0, 20.0, 30.0]
    - [8.0, 10.0, 12.5, 15.0, 17.5, 20.0, 25.0, 30.0]
seeds: [0]
eval: {encounters: 20000, seed: 12345, intruders: [straight, random_turn_10deg], traffic: drone, own_speed_mps: [8, 30]}
resources: {num_cpus: 1, memory_mb: 9000}
retries: 1
timeout_s: 3600
