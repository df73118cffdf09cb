# The paper's trade study (its Fig. 1 reward shapes): the separation threshold r_min_m and
# the smoothing C of the separation penalty, for the coherent score table. The grid is the
# TableGridConfig default (31 x 31 positions, 25 headings, 3 x 3 speeds) rather than the
# shipped 41 x 41 x 37, and the pilot/speed noise expectation is *sampled* (5 bank and 3 speed
# points per seed) instead of Gauss-Hermite, so that the three seeds are three different
# solves and the spread over seeds shows how much of a difference is the solver's noise.
name: rmin_smoothing_table
description: "Coherent score table: separation threshold r_min_m x reward smoothing C (paper Fig. 1), 3 seeds each (sampled noise quadrature); 20,000 conflicts and 20,000 benign encounters per trial, the same for every trial."
kind: table
base_config: config/table/coherent.yaml
overrides: {grid.n_xy: 31, grid.n_psi: 25, noise_quadrature: sampled, bank_points: 5, speed_points: 3, threads: 1}
vary:
  model.r_min_m: [300, 500, 700]
  model.smoothing_c_m: [50, 100, 200]
seeds: [0, 1, 2]
eval: {encounters: 20000, seed: 12345, min_closing_mps: 5, post_cpa_s: 40}
resources: {num_cpus: 1, memory_mb: 3000}
retries: 1
timeout_s: 1800
