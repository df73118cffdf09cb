# paper_table1: the paper variant with Table 1 of the paper exactly. About 67 ms per update on a 2-core CPU (8 h for
# 420,000 updates); use a GPU (device: auto picks CUDA when present) for full runs.
seed: 0
total_updates: 420000        # 28 target updates = 420k updates; the paper "loops until converged"
hidden_sizes: [128, 512, 512, 128, 128, 128]
replay_initial_samples: 200000
replay_capacity: 1500000
samples_per_update: 20
batch_size: 512
n_successors: 16
target_update_every: 15000
gamma: 0.97
epsilon_start: 1.0
epsilon_final: 0.1
epsilon_decay_samples: 7500000
optimizer: adamax
learning_rate: 0.002
loss: mse
checkpoint_every_s: 300
model: {}
