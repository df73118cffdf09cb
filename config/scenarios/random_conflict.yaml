name: random_conflict
description: One conflict drawn like the evaluator's conflict set (seeded), ownship at the origin heading east.
seed: 6            # noise streams. Picked as the first seed from 0 where unequipped flight comes within 300 m and the shipped policy keeps 500 m: a demonstration, not a statistic (acas-eval gives those)
random_conflict: {seed: 4, t_cpa_s: [40.0, 80.0], miss_m: [0.0, 150.0]}
