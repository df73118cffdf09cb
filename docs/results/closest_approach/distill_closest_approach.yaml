# The shipped recipe (config/distill/coherent_kinds.yaml) with the closest-approach inputs
# (docs/results.md, "The closest-approach inputs as a network option"); nothing else changed.
table: runs/table_coherent
periodic_angles: true
closest_approach_inputs: true
seed: 1
hidden_sizes: [128, 128, 128, 128]
total_steps: 15000
batch_size: 2048
near_fraction: 0.5
near_range_m: 1500.0
learning_rate: 0.002
lr_final: 1.0e-5
seam_fraction: 0.0
decision_loss_weight: 1.0
decision_temperature_q: 0.03
torch_threads: 1
reversal_margin: 0.25
