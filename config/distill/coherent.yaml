# coherent: the shipped default network until 2026-12-22 (now config/distill/coherent_kinds.yaml:
# one network of the intruder's two kinds). The coherent score table (config/table/coherent.yaml,
# solved by acas-solve-table) compressed into a small ReLU network by regression of its values
# (one per next mode) on states drawn afresh every step, as the ACAS Xu networks were made.
table: acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent.npz
# Seed 1 and a seam share of 0.1: exactly head-on (relative heading 180 deg) is where the
# network's psi input wraps from +pi to -pi, and networks distilled without extra samples
# there alert up to 130 m later than the table head-on, differently on each side of the seam.
# Seeds 0, 1 and 2 without it first alerted a 15 / 15 m/s head-on threat at 1,112-1,190 m
# (the table: 1,244 m); seed 1 with it at 1,258 / 1,186 m on the two sides, and flew level
# with the network shipped before on the evaluator's sets (docs/results.md, "Three seeds of
# the recipe, and the head-on seam").
seed: 1
hidden_sizes: [128, 128, 128, 128]
total_steps: 20000
batch_size: 2048
near_fraction: 0.5
near_range_m: 1500.0
learning_rate: 0.002
lr_final: 1.0e-5
seam_fraction: 0.1
seam_width_rad: 0.3
# The network's bits depend on torch's thread count (its sums are split by thread): fixed to
# one, so this command re-makes the shipped default bit for bit (on a CPU whose torch kernels
# are the same; one thread is also the one a busy machine slows least).
# tests/trainer/test_shipped_remake.py guards its first steps and this file.
torch_threads: 1
