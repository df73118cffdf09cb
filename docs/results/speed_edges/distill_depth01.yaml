# A study (issue 26, the network's gap from behind): the shipped recipe
# (config/distill/coherent.yaml, same seed, table and steps) with its value regression weighted
# by the depth of the table's values: 1 + 0.1 x |mean value| (a state 300 m behind a slow
# overtake, values about -25, weighs 3.5 times a far one). Why: the shipped network fills that
# pit, its values too high by 1.1 at own 10 / intruder 20 m/s (corner_errors.txt).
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
value_depth_weight: 0.1
