# A study (issue 26, the overtaking hole): config/table/coherent.yaml with speed nodes every
# 2.5 m/s (10, 12.5, ..., 20) for both aircraft in place of 5 m/s. A slow overtake (closing 1-5
# m/s, where most of the default's NMACs are) reads its values on the 5 m/s grid by
# interpolating between nodes that close at 0 and at 5 m/s (or -5): a threat diluted by a pair
# that never meets. Everything else is the shipped table's.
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
  n_v_own: 5
  n_v_int: 5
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
