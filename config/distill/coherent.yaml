# coherent: the shipped default network. The coherent score table (config/table/coherent.yaml,
# solved by acas-solve-table) compressed into a small ReLU network by regression of its values
# (one per next mode) on states drawn afresh every step, as the ACAS Xu networks were made.
table: acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent.npz
seed: 0
hidden_sizes: [128, 128, 128, 128]
total_steps: 20000
batch_size: 2048
near_fraction: 0.5
near_range_m: 1500.0
learning_rate: 0.002
lr_final: 1.0e-5
# The network's bits depend on torch's thread count (its sums are split by thread): fixed to
# one, so this command makes the same network bit for bit every run (on a CPU whose torch
# kernels are the same; one thread is also the one a busy machine slows least). The shipped
# acas_dqn_coherent.pt predates this and is not its output (docs/results.md, "The default
# re-made by its documented commands").
torch_threads: 1
