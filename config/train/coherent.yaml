# coherent: the paper preset (config/train/paper.yaml) on the coherent model. The advisory in
# force and the encounter's last turn sense are part of the state (core/advisor.py: ten
# modes); the network outputs one value per next mode and issuing an advisory costs what it
# changes. Costs and model as config/table/coherent.yaml: an intruder believed to bank at
# random (sd 10 deg; each of the 16 successors draws its own intruder bank) and the pointed
# NMAC penalty. Altitude-aware as config/table/coherent.yaml: tau (s) is the sixth input, 30 % of
# the drawn states at tau 0, and a state's separation penalty weighs the share of the period spent
# vertically close (core/model.py sample_input_successors).
# The ownship's envelope is the default's (issue 26): 8-30 m/s; it answers drone traffic
# (intruders 10-20 m/s), and the default's band tables answer the rest beside it as beside the
# distilled network (acas-eval NETWORK+SLOW+FAST).
seed: 0
policy_kind: coherent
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
costs:
  reversal: 1.0
  alert_onset: 1.0
  strengthen: 0.01
  weaken: 0.005
  coc_reward: 0.03
model:
  tau_max_s: 40.0
  intruder_bank_noise_deg: 10.0
  nmac_penalty: 10.0
  own_speed_min_mps: 8.0
  own_speed_max_mps: 30.0
# The network's bits depend on torch's thread count (its sums are split by thread): fixed to
# one, so this command re-makes the shipped network bit for bit (tests/trainer/test_shipped_remake.py
# guards its first steps).
torch_threads: 1
