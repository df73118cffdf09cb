# paper: the shipped network of the paper variant (memoryless MDP). A small network and a short schedule that reach a good
# policy in minutes on a 2-core CPU. What differs from config/train/paper_table1.yaml and why is
# in README.md ("Presets").
seed: 0
total_updates: 40000
hidden_sizes: [64, 64, 64]
replay_initial_samples: 50000
replay_capacity: 400000
samples_per_update: 20
batch_size: 512
n_successors: 16
target_update_every: 1000
gamma: 0.97
epsilon_start: 1.0
epsilon_final: 0.1
epsilon_decay_samples: 500000
optimizer: adamax
learning_rate: 0.002
loss: mse
model: {}
# The network's bits depend on torch's thread count (its sums are split by thread): fixed to
# one, so this command re-makes the shipped network bit for bit (tests/trainer/test_shipped_remake.py
# guards its first steps).
torch_threads: 1
