# The trade study for the coherent DQN (plain Q-learning with the shipped preset,
# config/train/coherent.yaml: 40,000 updates, about 5 minutes per trial on one core here),
# on a smaller grid than the table's (the two ends of each axis), 3 training seeds each: the
# spread over seeds is the run-to-run variation of DQN training.
name: rmin_smoothing_dqn
description: "Coherent DQN (shipped preset, 40,000 updates): r_min_m x C at the ends of the table study's axes, 3 training seeds each; 20,000 conflicts and 20,000 benign encounters per trial."
kind: train
base_config: config/train/coherent.yaml
overrides: {eval_encounters: 0, torch_threads: 1}
vary:
  model.r_min_m: [300, 700]
  model.smoothing_c_m: [50, 200]
seeds: [0, 1, 2]
eval: {encounters: 20000, seed: 12345, min_closing_mps: 5, post_cpa_s: 40}
resources: {num_cpus: 1, memory_mb: 4000}
retries: 1
timeout_s: 3600
