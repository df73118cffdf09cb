# The benchmark of acas-sweep (README, "Trade studies"): eight equal trials, timed on a local
# Ray and one after another (--sequential) on the same machine.
name: bench
description: "Eight equal coarse-table trials (4 r_min_m x 2 seeds, sampled quadrature) for timing local Ray against sequential runs."
kind: table
base_config: config/table/coherent.yaml
overrides: {grid.n_xy: 21, grid.n_psi: 17, noise_quadrature: sampled, bank_points: 5, speed_points: 3, threads: 1}
vary:
  model.r_min_m: [300, 400, 500, 600]
seeds: [0, 1]
eval: {encounters: 5000, seed: 12345}
resources: {num_cpus: 1, memory_mb: 2000}
retries: 1
timeout_s: 1800
