# coherent_kinds: the shipped default network (acas_dqn_coherent.pt since 2026-12-22, folded by
# the miss since 2026-12-25;
# docs/results.md, "The network of both kinds as the default"; config/distill/coherent.yaml made
# the one before). One network of the intruder's two kinds, distilled from the kind solve of
# config/table/coherent.yaml (acas-solve-table with straight_intruder_share 0.3 writes
# kind_straight/ and kind_turning/ beside its mixed table; ./setup.sh makes it in
# runs/table_coherent). The network's outputs are both kinds' values, mixed per intruder by the
# belief over its kind that the evaluator and the advisory node filter from its track
# (core.kind_belief); the weights file records the prior (0.3, the solve's share).
table: runs/table_coherent
# The bearing and the relative heading enter as periodic pairs (core.network): from directly
# behind (theta = +-180 deg) networks fed the raw angle decided differently on each side of
# the seam (docs/results.md, "A belief over the intruder's kind"), so the head-on seam draws of
# the coherent preset are not needed.
periodic_angles: true
# The miss fold (core.network, docs/results.md "The miss fold by a rule"): the network is fitted
# on the states whose straight-line miss is >= 0 and answers the rest through the left/right
# mirror, so the step of each turn's value directly behind (the mirror's fixed point) is the
# fold, not a ridge the fit rounds off. Seed 2: the pick of docs/results/miss_fold/rule.md
# among seeds 1-3 (the tuning sets), confirmed on a fresh draw (seed 6007).
mirror_fold: miss
seed: 2
hidden_sizes: [128, 128, 128, 128]
# 15,000 steps: each step looks up both kinds' tables and fits both kinds' decisions (62 ms
# here, one thread, against 28 ms of the coherent preset), and acas-make-default must stay
# within 20 minutes with the table solve before it.
total_steps: 15000
batch_size: 2048
near_fraction: 0.5
near_range_m: 1500.0
learning_rate: 0.002
lr_final: 1.0e-5
seam_fraction: 0.0
# The decision term of the faithful recipe (docs/results.md, "Distilling the decisions"):
# each kind's advisory distribution at temperature 0.03 fitted beside its values.
decision_loss_weight: 1.0
decision_temperature_q: 0.03
torch_threads: 1
# The decision rule's online reversal margin chosen with this network on the tuning sets (seed
# 999): recorded in its weights file, the margin every tool flies it with unless told otherwise.
# It takes the reversals against straight drones from 0.011 to 0.006 with no NMAC measurably
# added; the fit does not read it.
reversal_margin: 0.25
