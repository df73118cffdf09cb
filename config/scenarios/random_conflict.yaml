name: random_conflict
description: One conflict drawn like the evaluator's conflict set (seeded), ownship at the origin heading east.
seed: 6            # pilot and speed noise streams; the first seed whose unequipped flight comes within 300 m
random_conflict: {seed: 4, t_cpa_s: [40.0, 80.0], miss_m: [0.0, 150.0]}
