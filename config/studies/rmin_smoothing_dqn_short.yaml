# The same trade study for the coherent DQN (plain Q-learning, config/train/coherent.yaml),
# on a smaller grid (the two ends of each axis) and a fifth of the shipped training length
# (8,000 updates, target updated every 400: 20 target updates, enough to propagate the 15 periods of a conflict), 3 seeds each: the seeds are training seeds, so their spread is the
# run-to-run variation of DQN training.
name: rmin_smoothing_dqn_short
description: "Coherent DQN (8,000 updates): r_min_m x C at the ends of the table study's axes, 3 training seeds each; 20,000 conflicts and 20,000 benign encounters per trial."
kind: train
base_config: config/train/coherent.yaml
overrides: {total_updates: 8000, replay_initial_samples: 20000, epsilon_decay_samples: 100000, target_update_every: 400, eval_encounters: 0, torch_threads: 1}
vary:
  model.r_min_m: [300, 700]
  model.smoothing_c_m: [50, 200]
seeds: [0, 1, 2]
eval: {encounters: 20000, seed: 12345, min_closing_mps: 5, post_cpa_s: 40}
resources: {num_cpus: 1, memory_mb: 4000}
retries: 1
timeout_s: 3600
