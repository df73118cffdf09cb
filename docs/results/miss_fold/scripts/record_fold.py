"""The rule's candidates (docs/results/miss_fold/rule.md) were distilled by the study script
docs/results/speed_walk/scripts/miss_fold.py (its draws folded exactly as acas-distill's
`mirror_fold: miss` folds them: the same first-steps checksum), which wrote weights files without
the fold's record. This writes a copy with it (architecture.mirror_fold and the distillation
config's mirror_fold; the tensors unchanged), which every tool then flies through the fold.
Run: .venv/bin/python docs/results/miss_fold/scripts/record_fold.py STUDY_WEIGHTS OUT_WEIGHTS
"""
import sys

import torch
from acas_dqn_ros.core.advisor import MIRROR_MODE


def main(source: str, out: str) -> None:
    payload = torch.load(source, map_location="cpu", weights_only=True)
    payload["architecture"]["mirror_fold"] = {"by": "miss", "output_mirror": [int(i) for i in MIRROR_MODE]}
    payload["train_config"]["distill"]["mirror_fold"] = "miss"
    torch.save(payload, out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
