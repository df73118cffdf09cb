# paper: the shipped score table of the paper variant. Solves in about a minute on a 2-core CPU.
# x, y every 150 m over +-3000 m, relative heading every 10 deg, 3 speeds per aircraft.
seed: 0
policy_kind: memoryless   # the paper's MDP (no advisory memory)
gamma: 0.97
noise_quadrature: sigma
bank_points: 3
speed_points: 3
tolerance: 1.0e-5
max_sweeps: 2000
quantize: true
grid:
  n_xy: 41
  xy_extent_m: 3000.0
  n_psi: 37
  n_v_own: 3
  n_v_int: 3
model: {}
