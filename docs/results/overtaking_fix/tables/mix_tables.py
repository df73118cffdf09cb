"""The QMDP mixture of two solved tables on one grid, as acas-solve-table's
straight_intruder_share stores it: SHARE * Q(STRAIGHT) + (1 - SHARE) * Q(TURNING).
Run: .venv/bin/python docs/results/overtaking_fix/tables/mix_tables.py STRAIGHT.npz TURNING.npz SHARE OUT.npz
(the tables of sd0w.yaml and sd10w.yaml beside it: mix20w / mix30w / mix50w of the reports)"""
import sys

from acas_dqn_ros.core.table import load_table, save_table
from acas_trainer.table_solve import kind_mixture

straight_path, turning_path, share, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
straight, turning = load_table(straight_path), load_table(turning_path)
q = kind_mixture(straight, turning, share)
save_table(out, q, turning.grid_config, turning.model_config, quantize=True, outputs=turning.metadata["outputs"])
print(f"wrote {out}")
