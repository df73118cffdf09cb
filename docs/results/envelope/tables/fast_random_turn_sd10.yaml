# The first fast band (a study, docs/results/envelope: replaced by the manoeuvring belief of config/table/coherent_fast.yaml): the band for fast traffic: light aircraft and
# helicopters, intruder ground speed 20-80 m/s, climbing or descending at up to 10 m/s. The
# coherent model and costs of config/table/coherent.yaml. Closing at up to 100 m/s, 60 s of
# look-ahead needs 6 km: the state space reaches 6.5 km, on a grid warped by asinh (core
# 500 m): nodes 60 m apart at the ownship, 150 m at 1 km, 450 m at 3 km, 1 km at 6 km, so the
# near field stays as fine as the drone band's (150 m everywhere) where separation is decided.
# Intruder speed nodes 20, 30, 45, 60 and 80 m/s.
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
  n_xy: 51
  xy_extent_m: 6500.0
  xy_core_m: 500.0
  n_psi: 37
  n_v_own: 3
  v_int_nodes_mps: [20.0, 30.0, 45.0, 60.0, 80.0]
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
  intruder_speed_min_mps: 20.0
  intruder_speed_max_mps: 80.0
  intruder_vertical_rate_max_mps: 10.0
  range_max_m: 6500.0
