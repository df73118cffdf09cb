# speed_walk study: config/table/coherent.yaml with the speed walk tapered at the envelope edges.
# turn sense are part of the state (core/advisor.py: ten modes), and issuing an advisory
# costs what it changes (reward units per 5 s period). Same grid as paper.yaml (the paper's
# memoryless table). The model is the paper's with two changes, chosen by the study
# config/studies/intruder_turns_table.yaml (docs/results.md, "Intruders that turn"): the
# intruder is believed to bank at random, sd 10 deg each period (3 more Gauss-Hermite points:
# 9 (ownship bank, intruder bank) pairs per state and advisory), and a second, pointed
# separation penalty of 10 centred on the NMAC distance (152.4 m, smoothing 30 m).
# Altitude-aware (issue 16, docs/design.md "Altitude"): tau, the time until the aircraft come
# within 30.48 m vertically, is a table axis as in ACAS Xu's horizontal logic. Layer tau = 0 is
# the co-altitude table above; the layer at tau = k * 5 s is one backup of the layer before
# with the separation penalty off; every second layer is stored (0, 10, ..., 40 s), and an
# intruder more than 40 s from vertical closeness is no threat.
# The overtaking hole (issue 26): the turning belief alone makes a slow threat from behind look
# likely to wander off (its random walk spreads over the minute it takes to close), so the
# policy held STRAIGHT. The table is a QMDP over the intruder's kind: with prior 0.3 it flies
# straight all the way, else it banks at random as above (two solves, values mixed), and its
# x-y grid is warped by asinh (core 500 m: nodes 62 m apart at the ownship, 150 m at 1 km, the
# same 41 x 41 nodes), so the close geometries where a trailing threat is decided are resolved
# (docs/results.md, "The overtaking hole fixed at its cause").
# The ownship's envelope (issue 26) is 8-30 m/s in the slow and fast bands; this band (the
# table and the shipped network distilled from it) stays 10-20 m/s and answers a faster or
# slower ownship as its edge: a table solved over 8-30 m/s flew no better (5 or 3 speed nodes,
# config/studies/own_speed_nodes.yaml) and the network distilled from it flew worse against
# turning drones (docs/results.md, "The ownship's envelope").
seed: 0
policy_kind: coherent
straight_intruder_share: 0.3
gamma: 0.97
noise_quadrature: sigma
bank_points: 3
speed_points: 3
intruder_bank_points: 3
tolerance: 1.0e-5
max_sweeps: 2000
quantize: true
grid:
  n_xy: 41
  xy_extent_m: 3000.0
  xy_core_m: 500.0
  n_psi: 37
  n_v_own: 3
  n_v_int: 3
  tau_step_s: 10.0
costs:
  reversal: 1.0        # a turn against the encounter's last turn sense
  alert_onset: 1.0     # any alert while COC is in force
  strengthen: 0.01     # to a stronger alert of the same sense
  weaken: 0.005        # to a weaker alert of the same sense
  coc_reward: 0.03     # issuing COC
model:
  tau_max_s: 40.0
  intruder_bank_noise_deg: 10.0
  nmac_penalty: 10.0
  speed_noise_edge_sds: 1.7320508075688772
