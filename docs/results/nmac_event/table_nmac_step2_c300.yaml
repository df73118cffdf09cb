# A study (issue 26, the overtaking hole): config/table/coherent.yaml with the pointed NMAC
# penalty's smoothing 2.0 m (shipped 30 m) and the x-y grid's core 300 m (shipped 500 m: the
# same 41 x 41 nodes, closer together near the ownship). The step term alone (table_nmac_step2.yaml)
# is not represented on the shipped grid: its Q differs from its own model's Monte Carlo
# returns by up to 6 units near 150 m (hold_mc_step2.txt).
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
  nmac_smoothing_m: 2.0
