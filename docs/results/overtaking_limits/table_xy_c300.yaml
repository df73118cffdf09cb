# A study (issue 26, the overtaking hole): config/table/coherent.yaml with 41 x 41 x-y
# nodes warped with a core of 300 m (shipped: 41 x 41, core 500 m, nodes 62 m apart at the
# ownship). Most overtaking NMACs start 150-300 m apart, two to five of the shipped nodes from
# the ownship: is the near grid what limits the table there?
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
  xy_core_m: 300.0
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
