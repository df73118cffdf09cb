# A seconds-long study for trying acas-sweep (and CI): two points of r_min_m on a coarse table.
name: tiny
description: "Two separation thresholds on a coarse coherent table; a smoke test of the machinery, not a result."
kind: table
base_config: config/table/coherent.yaml
overrides: {grid.n_xy: 9, grid.n_psi: 9, grid.n_v_own: 2, grid.n_v_int: 2, max_sweeps: 60, tolerance: 1.0e-3}
vary:
  model.r_min_m: [300, 500]
seeds: [0]
eval: {encounters: 2000, seed: 12345}
resources: {num_cpus: 1, memory_mb: 1000}
retries: 1
timeout_s: 600
