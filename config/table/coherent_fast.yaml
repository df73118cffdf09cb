# coherent_fast: the default's band for fast traffic (issue 26): light aircraft and
# helicopters, intruder ground speed 20-80 m/s, climbing or descending at up to 10 m/s. The
# coherent model and costs of config/table/coherent.yaml. Closing at up to 100 m/s, 60 s of
# look-ahead needs 6 km: the state space reaches 6.6 km (60 s at 30 + 80 m/s), on a grid warped
# by asinh (core 500 m): nodes 60 m apart at the ownship, 150 m at 1 km, 450 m at 3 km, 1 km at
# 6 km, so the near field stays as fine as the drone band's (150 m everywhere) where separation
# is decided. Intruder speed nodes 20, 30, 45, 60 and 80 m/s; the ownship's envelope 8-30 m/s
# on three nodes, 8, 15 and 30 m/s (issue 26).
# Belief: the evaluator's manoeuvring intruder (deliberate 15-deg turns starting with
# probability 0.1 a period, mean 3 periods, 2 deg of noise), a manned pilot's way of turning,
# in place of the drone band's random bank of sd 10 deg every period: against manned traffic it
# halves the NMAC risk ratio of that belief against a straight intruder and lowers it against
# random-turn and manoeuvring ones too (docs/results.md, "Every aircraft a drone meets").
# And, as the drone band (config/table/coherent.yaml), a QMDP over the intruder's kind: with
# prior 0.3 it holds its course all the way (its solve has 3 successors, not 9: a third of the
# time), else it manoeuvres as above.
seed: 0
policy_kind: coherent
straight_intruder_share: 0.3
gamma: 0.97
noise_quadrature: sigma
bank_points: 3
speed_points: 3
intruder_bank_points: 1   # one point per mixture component (turn left, straight, turn right): 9 successors
tolerance: 1.0e-5
max_sweeps: 2000
quantize: true
grid:
  n_xy: 51
  xy_extent_m: 6600.0
  xy_core_m: 500.0
  n_psi: 37
  v_own_nodes_mps: [8.0, 15.0, 30.0]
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
  intruder_bank_noise_deg: 2.0
  intruder_turn_start_prob: 0.1
  intruder_turn_bank_deg: 15.0
  intruder_turn_periods: 3.0
  nmac_penalty: 10.0
  own_speed_min_mps: 8.0
  own_speed_max_mps: 30.0
  intruder_speed_min_mps: 20.0
  intruder_speed_max_mps: 80.0
  intruder_vertical_rate_max_mps: 10.0
  range_max_m: 6600.0
