"""Distill TOTAL steps from TABLE with THREADS torch threads (eval and checkpoints off) and print a
SHA-256 of the weights. usage: python distill_steps.py TABLE TOTAL THREADS (run outside the repository)"""
import hashlib, sys, torch, tempfile
from pathlib import Path
from acas_trainer.distill import DistillConfig, distill
out = Path(tempfile.mkdtemp())
cfg = DistillConfig(table=sys.argv[1], total_steps=int(sys.argv[2]), torch_threads=int(sys.argv[3]), eval_encounters=0, checkpoint_every_s=1e9)
w = distill(cfg, out / "run", progress=False)
sd = torch.load(w, map_location="cpu", weights_only=True)["state_dict"]
h = hashlib.sha256()
for k, t in sd.items(): h.update(t.numpy().tobytes())
print("weights", h.hexdigest()[:16], float(list(sd.values())[0].flatten()[0]))
