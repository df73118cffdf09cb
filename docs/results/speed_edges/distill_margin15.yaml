# A study (issue 26, the network's gap from behind): the shipped recipe
# (config/distill/coherent.yaml, same seed, table and steps) with the speeds drawn 1.5 m/s
# beyond the envelope on each side (8.5-21.5 m/s; the table answers there as at its edge).
# Why: the shipped network's values are too high by 1.1 on average 150-500 m behind at own
# 10 / intruder 20 m/s, a corner of the speed box, against 0.1 at 13 / 17 m/s
# (docs/results/speed_edges/corner_errors.txt), and the fastest overtakes sit at that corner.
table: acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent.npz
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
torch_threads: 1
speed_margin_mps: 1.5
