# coherent_slow: the default's band for slow traffic (issue 26): hovering and slow multirotors,
# paragliders and paramotors, intruder ground speed 0-10 m/s. The coherent model and costs of
# config/table/coherent.yaml, its grid (the closing speed is at most 30 m/s, as in the drone
# band), with intruder speed nodes 0, 5 and 10 m/s. The advisory node and the evaluator route an
# intruder slower than 10 m/s to this table (core.policy.BandedPolicy). The ownship's envelope
# is 8-30 m/s on speed nodes 8, 15 and 30 m/s (issue 26; the drone band keeps 10-20 m/s and
# answers a faster or slower ownship as its edge: config/table/coherent.yaml).
seed: 0
policy_kind: coherent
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
  n_psi: 37
  v_own_nodes_mps: [8.0, 15.0, 30.0]
  v_int_nodes_mps: [0.0, 5.0, 10.0]
  tau_step_s: 10.0
costs:
  reversal: 1.0
  alert_onset: 1.0
  strengthen: 0.01
  weaken: 0.005
  coc_reward: 0.03
model:
  tau_max_s: 40.0
  intruder_bank_noise_deg: 10.0
  nmac_penalty: 10.0
  own_speed_min_mps: 8.0
  own_speed_max_mps: 30.0
  intruder_speed_min_mps: 0.0
  intruder_speed_max_mps: 10.0
