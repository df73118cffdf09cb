"""A faster aircraft from behind, noise-free, on the bearing's seam (exactly behind, where a
network's theta input wraps from +pi to -pi) and just off it: the closest approach (m) for
bearing offsets of -0.1, -0.03, 0, +0.03 and +0.1 rad at own / intruder 10 / 20, 12 / 20 and
15 / 30 m/s, from 80 s of closure. Offset 0 is theta = -pi (wrapped), the other side of the
seam from noise_free_behind.py's +pi: the same geometry, which a table answers the same way. A policy with a belief over the intruder's kind starts from
a track seen flying straight for 3 periods.
Run: .venv/bin/python docs/results/kind_belief/scripts/off_seam_behind.py POLICY ...
(acas-eval's syntax: files, A+B bands, or a kind folder)
"""
import sys
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.model import EncounterModel, wrap_angle
from acas_dqn_ros.core.rollouts import simulate
from acas_trainer.evaluate_cli import load_advisor

OFFSETS_RAD = (-0.1, -0.03, 0.0, 0.03, 0.1)


def main(paths: list[str]) -> None:
    print("closest approach (m) at bearing offsets " + " ".join(f"{d:+g}" for d in OFFSETS_RAD) + " rad from behind")
    for path in paths:
        advisor = load_advisor(Path(path))
        model = EncounterModel(advisor.model_config)
        cases = []
        for v_own, v_int in ((10, 20), (12, 20), (15, 30)):
            start_m = min(80.0 * (v_int - v_own), advisor.range_max_m) - 1.0
            starts = np.array([[start_m, wrap_angle(np.pi + d), 0.0, v_own, v_int] for d in OFFSETS_RAD])
            share = None
            if advisor.kind_belief is not None:
                share = advisor.kind_belief.after_periods(np.zeros((len(starts), 3)), starts[:, 4])
            run = simulate(advisor, model, starts, np.zeros((3, len(starts), 60)), initial_kind_share=share)
            cases.append(f"{v_own}/{v_int}: " + " ".join(f"{m:.0f}" for m in run.min_separation_m))
        print(f"{path}: " + "; ".join(cases))


if __name__ == "__main__":
    main(sys.argv[1:])
