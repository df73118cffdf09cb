table: acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent.npz
seed: 0
hidden_sizes:
- 128
- 128
- 128
- 128
total_steps: 20000
batch_size: 2048
near_fraction: 0.5
near_range_m: 1500.0
learning_rate: 0.002
lr_final: 1.0e-05
torch_threads: 1
checkpoint_every_s: 60.0
log_every_steps: 500
eval_encounters: 20000
tau_zero_fraction: 0.3
