# fine: as close to Ong and Kochenderfer's grid as this machine allows.
# x, y over +-3000 m at 51 points (120 m), 37 relative headings (10 deg), 5 speeds per
# aircraft: 2,405,925 states, 14,435,550 state-action values.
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
  n_xy: 51
  xy_extent_m: 3000.0
  n_psi: 37
  n_v_own: 5
  n_v_int: 5
model: {}
